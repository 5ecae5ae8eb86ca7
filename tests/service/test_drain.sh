#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Draining (issue 10, defect 6). (1) A cancel during draining: with one job running and one
# queued, SIGTERM (drain_timeout_s 30), then both are cancelled: each gets its final status,
# the server exits 0 at once (it does not wait out the drain), the journal says cancelled, and a
# restart runs neither. (2) A second SIGTERM during draining interrupts the running job at once:
# exit 0 long before drain_timeout_s, the job queued in the journal, and run again (attempt 2)
# to done after a restart. (A cancel and the drain's interrupt microseconds apart, where the
# shutdown overwrote the cancel before, is job_ledger_test's: no timing from outside is that fine.)
source "$(dirname "$0")/common.sh"
echo '{"drain_timeout_s": 30.0, "share_work": false}' >"$work/config.json"
# (2) runs its job to the end after the restart: 10 s of agitation before the release (4e5 steps,
# some 20 s of wall time here), long enough to be running through both SIGTERMs.
ten_s=(--file "$tiny" --set settings.agitation_s=10)
start_server s1 --workers 1 --config "$work/config.json"
a=$(client --timeout 20 submit --id drain-running "${long_job[@]}")
b=$(client submit --id drain-queued "${long_job[@]}")
wait_state "$a" running 30
[[ $(client status "$b" --json | jq -r .state) == queued ]] || fail "$b should be queued"
kill -TERM "$server_pid"
wait_log "$work/s1/winnowd.log" "draining" 1 10
t0=$SECONDS
client cancel "$b" --reason "during the drain" >/dev/null || fail "cancel of the queued job during the drain"
client cancel "$a" --reason "during the drain" >/dev/null || fail "cancel of the running job during the drain"
rc=0; wait "$server_pid" || rc=$?
((rc == 0)) || fail "winnowd exited $rc"
((SECONDS - t0 <= 10)) || fail "the drain took $((SECONDS - t0)) s after both cancels"
for id in "$a" "$b"; do
  row=$(sqlite3 "$work/s1/journal.sqlite" "select state||': '||reason from jobs where job_id='$id'")
  [[ $row == "cancelled: cancelled: during the drain" ]] || fail "journal: $id '$row'"
done
start_server s1 --workers 1 --config "$work/config.json"
client --timeout 20 list >/dev/null || fail "no server after the restart"
sleep 2
[[ $(grep -c "running job $a (" "$work/s1/winnowd.log") == 1 ]] || fail "the restart ran the cancelled $a"
[[ $(grep -c "running job $b (" "$work/s1/winnowd.log" || true) == 0 ]] || fail "the restart ran the cancelled $b"
note "cancel during the drain: both cancelled, exit 0, not run again"
# (2) a second SIGTERM
c=$(client submit --id drain-twice "${ten_s[@]}")
wait_state "$c" running 30
kill -TERM "$server_pid"
wait_log "$work/s1/winnowd.log" "draining" 2 10
sleep 1
t0=$(date +%s.%N)
kill -TERM "$server_pid"
rc=0; wait "$server_pid" || rc=$?
t1=$(date +%s.%N)
((rc == 0)) || fail "winnowd exited $rc after a second SIGTERM"
python3 -c "import sys; d = $t1 - $t0; print(f'# second SIGTERM → exit {d:.2f} s', file=sys.stderr); sys.exit(0 if d < 3 else 1)" ||
  fail "the second SIGTERM did not interrupt the drain at once"
row=$(sqlite3 "$work/s1/journal.sqlite" "select state||' '||attempt from jobs where job_id='$c'")
[[ $row == "queued 1" ]] || fail "journal after the second SIGTERM: '$row', expected 'queued 1'"
start_server s1 --workers 1 --config "$work/config.json"
wait_state "$c" done 90
[[ $(client status "$c" --json | jq -r .attempt) == 2 ]] || fail "the interrupted job did not run again as attempt 2"
