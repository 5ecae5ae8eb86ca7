#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A full or failing disk under the journal (issue 10, defect 4), made by the LD_PRELOAD shim
# (fault_shim.c) on "*/journal.sqlite*" (the database, its -wal and its lock), with ENOSPC (this
# test) or EIO (test_fault_journal_eio.sh, which sets FAULT_ERRNO). Two jobs are accepted (one running, one queued), then the journal fails:
#  - the running one finishes (its done cannot be journalled) and the queued one starts (its
#    attempt cannot be journalled; before, start_attempt threw on the worker → std::terminate,
#    and the server died) — both end done with their archives;
#  - a request that arrives meanwhile cannot be committed, so it is answered rejected, naming why;
#  - once the journal can be written again, the next job is done and journalled;
#  - after a restart, the two jobs whose done was never journalled are done from their archives
#    and do not run again.
source "$(dirname "$0")/common.sh"
: "${FAULT_SHIM:?}"
for errno in ${FAULT_ERRNO:-ENOSPC}; do
  s=$errno
  switch=$work/$s-fault; rm -f "$switch"
  LD_PRELOAD=$FAULT_SHIM WINNOW_FAULT_PATH='*/journal.sqlite*' WINNOW_FAULT_ERRNO=$errno WINNOW_FAULT_SWITCH=$switch \
    start_server "$s" --workers 1
  pid=$server_pid
  a=$s-a b=$s-b c=$s-c d=$s-d
  client --timeout 20 submit --id "$a" --file "$tiny" --set settings.duration_s=1.5 >/dev/null || fail "submit $a"
  client --timeout 20 submit --id "$b" --file "$tiny" >/dev/null || fail "submit $b"
  wait_state "$a" running 30
  wait_state "$b" queued 10
  touch "$switch"
  note "$errno on the journal from now"
  client --timeout 20 submit --id "$c" --file "$tiny" >/dev/null 2>&1 || true  # answered rejected (exit ≠ 0)
  wait_state "$c" rejected 20
  reason=$(client --timeout 5 status "$c" --json | jq -r .reason)
  [[ $reason == "server cannot record the job"* ]] || fail "$c rejected with '$reason'"
  wait_state "$a" done 60
  wait_state "$b" done 60
  kill -0 "$pid" || fail "the server died with the journal failing ($errno)"
  grep -q "journal: cannot record the start of job $b" "$work/$s/winnowd.log" || fail "no log line for the unjournalled start of $b"
  rm -f "$switch"
  note "journal writable again"
  client --timeout 20 submit --id "$d" --file "$tiny" --wait >/dev/null || fail "$d after the fault"
  [[ $(sqlite3 "$work/$s/journal.sqlite" "select state from jobs where job_id='$d'") == done ]] || fail "$d not journalled done"
  kill -TERM "$pid"; wait "$pid" 2>/dev/null || true
  start_server "$s" --workers 1
  pid=$server_pid
  wait_log "$work/$s/winnowd.log" "active" 2 20
  for id in "$a" "$b" "$d"; do
    wait_state "$id" done 20
    [[ $(runs "$id" "$s") == 1 ]] || fail "$id ran $(runs "$id" "$s") times"
    [[ $(sqlite3 "$work/$s/journal.sqlite" "select state from jobs where job_id='$id'") == done ]] || fail "$id not done in the journal after the restart"
    "$PROBE" archive-json "$work/$s/$id.h5" >/dev/null || fail "archive of $id unreadable"
  done
  kill -TERM "$pid"; wait "$pid" 2>/dev/null || true
  note "$errno on the journal: every job done once, $c rejected"
done
