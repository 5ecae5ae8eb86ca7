#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A damaged journal.sqlite at start (issue 10, defect 4): garbage, then a truncated copy. The
# server checks it (PRAGMA quick_check), moves it aside (its log names the new path, and the file
# is there, byte for byte), rebuilds the jobs the archive folder holds as done, and starts: a
# finished job is not run again when its request arrives again, its status is done, and a new
# job runs. Before, the server exited at start ("file is not a database"). Then the journal is
# damaged while the server runs (its file, -wal and -shm overwritten under SQLite): the next
# lookup finds it, the server moves it aside and writes a new one (the jobs it holds, the
# archive's done jobs, its crop sets); no request is rejected for it, a finished job's status
# stays done, a running job finishes into the new journal, and a restart runs nothing again.
# Before, every later request was rejected ("journal: file is not a database") until a restart,
# and a finished job's re-sent request turned its done status into rejected.
source "$(dirname "$0")/common.sh"
s=s1
log=$work/$s/winnowd.log
journal=$work/$s/journal.sqlite
start_server "$s" --workers 1
for i in 1 2; do client --timeout 20 submit --id "cj-$i" --file "$tiny" --wait >/dev/null || fail "cj-$i"; done
kill -TERM "$server_pid"; wait "$server_pid" 2>/dev/null || true
# damage KIND: the journal made garbage or truncated; the server must set it aside and rebuild
damage() {
  local kind=$1 k=$2
  case $kind in
    garbage) head -c 20000 /dev/urandom >"$journal" ;;
    truncated) truncate -s 5000 "$journal" ;;  # the header promises more pages than are there
  esac
  rm -f "$journal-wal" "$journal-shm"
  cp "$journal" "$work/damaged-$kind"
  start_server "$s" --workers 1
  wait_log "$log" "moved aside to" "$k" 20
  local aside
  aside=$(grep "moved aside to" "$log" | tail -1 | sed -E 's/.*moved aside to ([^;]*);.*/\1/')
  [[ -f $aside ]] || fail "$kind: the log names $aside, which is not there"
  cmp -s "$aside" "$work/damaged-$kind" || fail "$kind: $aside is not the damaged journal"
  wait_log "$log" "] active" "$((k + 1))" 20
  kill -0 "$server_pid" || fail "$kind: the server did not start"
  note "$kind journal moved aside to $aside"
}
check_rebuilt() {
  local kind=$1 n=$2 i
  rows=$(sqlite3 "$journal" "select count(*) from jobs where state='done'")
  [[ $rows == "$n" ]] || fail "$kind: the rebuilt journal has $rows done jobs, expected $n"
  for i in $(seq "$n"); do
    wait_state "cj-$i" done 20
    client --timeout 20 submit --id "cj-$i" --file "$tiny" >/dev/null 2>&1 || true
  done
  sleep 1
  for i in $(seq "$n"); do [[ $(runs "cj-$i" "$s") == 1 ]] || fail "$kind: cj-$i ran again"; done
}
damage garbage 1
check_rebuilt garbage 2
client --timeout 20 submit --id cj-3 --file "$tiny" --wait >/dev/null || fail "a new job after the rebuild"
kill -TERM "$server_pid"; wait "$server_pid" 2>/dev/null || true
damage truncated 2
check_rebuilt truncated 3

client --timeout 20 submit --id cj-4 --file "$tiny" --wait >/dev/null || fail "cj-4 before the damage"
client --timeout 20 submit --id cj-5 --file "$tiny" >/dev/null || fail "cj-5"
wait_state cj-5 running 30
/usr/bin/python3 - "$journal" <<'PY'
import os, sys
for suffix in ("", "-wal", "-shm"):
    path = sys.argv[1] + suffix
    if os.path.exists(path):
        with open(path, "r+b") as f:
            f.write(os.urandom(os.path.getsize(path)))
PY
client --timeout 20 submit --id cj-6 --file "$tiny" --wait >/dev/null || fail "cj-6 after the damage: $(client --timeout 5 status cj-6 2>&1)"
client --timeout 20 submit --id cj-4 --file "$tiny" >/dev/null 2>&1 || true
wait_state cj-5 done 60
wait_log "$log" "journal renewed while serving: 1 queued or running job(s)" 1 10
aside=$(grep "found damaged while in use" "$log" | tail -1 | sed -E 's/.*moved aside to ([^;]*);.*/\1/')
[[ -f $aside ]] || fail "damaged while serving: the log names $aside, which is not there"
sleep 1
[[ $(client --timeout 5 status cj-4 --json | jq -r .state) == done ]] || fail "cj-4's status changed after the damage"
! grep -q "rejected job" "$log" || fail "a request was rejected: $(grep -m1 "rejected job" "$log")"
rows=$(sqlite3 "$journal" "select count(*) from jobs where state='done'")
[[ $rows == 6 ]] || fail "the renewed journal has $rows done jobs, expected 6 (cj-1..6)"
kill -TERM "$server_pid"; wait "$server_pid" 2>/dev/null || true
start_server "$s" --workers 1
wait_log "$log" "] active" 4 20
for i in 4 5 6; do client --timeout 20 submit --id "cj-$i" --file "$tiny" >/dev/null 2>&1 || true; done
sleep 2
for i in 1 2 3 4 5 6; do [[ $(runs "cj-$i" "$s") == 1 ]] || fail "cj-$i ran $(runs "cj-$i" "$s") times"; done
note "damaged while serving: moved aside to $aside, the new journal holds all 6 jobs"
