#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Several servers on one archive folder (issue 10, defects 5 and 8, the file layout):
#  0. at start a server removes the temporary folder of a writer that is gone (its lock is free)
#     and keeps a live writer's (its lock is held, here by a python process) and a fresh temporary of an
#     older build (".<id>.h5.tmp", ownerless);
#  1. a second server with the default journal and log on the same folder refuses to start and
#     names the journal and its holder (before: it started on the first one's journal);
#  2. a second server with its own journal and log on the folder starts while the first is inside
#     an archive write (the LD_PRELOAD shim stalls that write 5 s) and leaves its temporary alone:
#     the job is done with a readable archive (before: the second server's start deleted the
#     first's ".<id>.h5.tmp", and the job failed at the link);
#  3. SIGKILL inside the archive write: after a restart the job runs again, is done once, has one
#     archive, and no temporary is left.
source "$(dirname "$0")/common.sh"
: "${FAULT_SHIM:?}"
shared=$work/shared
log=$shared/winnowd.log
mkdir -p "$shared/.winnowd-dead01" "$shared/.winnowd-live01"
echo "pid 1, server gone" >"$shared/.winnowd-dead01/lock"
echo x >"$shared/.winnowd-dead01/old.h5.tmp"
echo "a live writer" >"$shared/.winnowd-live01/lock"
echo y >"$shared/.winnowd-live01/live.h5.tmp"
# a live writer: one process holding the folder's flock (flock(2), as winnowd's), no children
python3 -c 'import fcntl, sys, time; f = open(sys.argv[1]); fcntl.flock(f, fcntl.LOCK_EX); open(sys.argv[2], "w"); time.sleep(60)' \
  "$shared/.winnowd-live01/lock" "$work/holding" >/dev/null 2>&1 &
holder=$!
until [[ -f $work/holding ]]; do sleep 0.05; done
echo z >"$shared/.legacy.h5.tmp"
mark=$work/stalled
# start_s1 [shim]: s1 on the shared folder; with "shim", its first archive write sleeps 5 s
start_s1() {
  rm -f "$mark"
  if [[ ${1:-} == shim ]]; then
    LD_PRELOAD=$FAULT_SHIM WINNOW_FAULT_PATH='*.h5.tmp' WINNOW_FAULT_STALL_MS=5000 WINNOW_FAULT_STALL_MARK=$mark \
      "$WINNOWD" --domain "$domain" --server-id s1 --archive-dir "$shared" --workers 1 >>"$work/s1.out" 2>&1 &
  else
    "$WINNOWD" --domain "$domain" --server-id s1 --archive-dir "$shared" --workers 1 >>"$work/s1.out" 2>&1 &
  fi
  s1=$!
  servers+=("$s1")
}
wait_mark() {
  local start=$SECONDS
  until [[ -f $mark ]]; do ((SECONDS - start < 30)) || fail "s1 never reached its archive write"; sleep 0.1; done
}
start_s1 shim
wait_log "$log" "] active" 1 20
[[ ! -e $shared/.winnowd-dead01 ]] || fail "the folder of a writer that is gone was kept"
[[ -f $shared/.winnowd-live01/live.h5.tmp ]] || fail "s1's start removed a live writer's temporary"
[[ -f $shared/.legacy.h5.tmp ]] || fail "s1's start removed a fresh temporary of an older build"

# 1. the default journal and log of the folder are s1's
set +e
"$WINNOWD" --domain 149 --server-id s2 --archive-dir "$shared" --workers 1 >"$work/s2-refused.out" 2>&1
rc=$?
set -e
((rc != 0)) || fail "a second server on the same journal started"
grep -q "the journal $shared/journal.sqlite is in use by pid $s1, server s1" "$work/s2-refused.out" ||
  fail "the refusal does not name the journal and its holder: $(cat "$work/s2-refused.out")"
note "refused: $(tail -1 "$work/s2-refused.out" | cut -c1-160)…"

# 2. its own journal and log, started while s1 writes an archive
client --timeout 20 submit --id sh-1 --file "$tiny" >/dev/null || fail "submit sh-1"
wait_mark
printf '{"journal_path": "%s", "log_file": "%s"}\n' "$work/s2/journal.sqlite" "$work/s2/winnowd.log" >"$work/s2.json"
"$WINNOWD" -c "$work/s2.json" --domain 149 --server-id s2 --archive-dir "$shared" --workers 1 >"$work/s2.out" 2>&1 &
servers+=("$!")
wait_log "$work/s2/winnowd.log" "] active" 1 20
wait_state sh-1 done 30
"$PROBE" archive-json "$shared/sh-1.h5" | jq -e '.job_id == "sh-1"' >/dev/null || fail "sh-1's archive does not read back"
kill "$holder" 2>/dev/null || true
wait "$holder" 2>/dev/null || true

# 3. SIGKILL inside the archive write
kill -TERM "$s1"; wait "$s1" 2>/dev/null || true
start_s1 shim
wait_log "$log" "] active" 2 20
client --timeout 60 submit --id sh-2 --file "$tiny" --wait >"$work/sh-2.txt" 2>&1 &
submitter=$!
wait_mark
kill -KILL "$s1"; wait "$s1" 2>/dev/null || true
note "killed s1 inside the archive write of sh-2"
start_s1
wait "$submitter" || fail "sh-2's client got no result: $(cat "$work/sh-2.txt")"
[[ $(runs sh-2 shared) == 2 ]] || fail "sh-2 ran $(runs sh-2 shared) times, expected 2"
[[ $(ls "$shared" | grep -c '^sh-2') == 1 ]] || fail "sh-2 has $(ls "$shared" | grep -c '^sh-2') files, expected one archive"
left=$(find "$shared" -name '*.tmp' ! -name '.legacy.h5.tmp')
[[ -z $left ]] || fail "temporaries left: $left"
[[ $(sqlite3 "$shared/journal.sqlite" "select state||' '||attempt from jobs where job_id='sh-2'") == "done 2" ]] ||
  fail "journal: sh-2 is '$(sqlite3 "$shared/journal.sqlite" "select state||' '||attempt from jobs where job_id='sh-2'")'"
