#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A late joiner after the retention (issue 10, defect 8): s1 finishes a batch whose client stays
# alive (its transient-local requests stay on the bus), the retention (1 s) passes and s1 disposes
# the jobs' statuses and results. Then s2 joins and receives the requests: s1's done claims, kept
# while the requests live, tell it the jobs are finished, and it runs none. Then s1 restarts
# (SIGKILL: its claims go with it) and s3 joins: the restarted s1 said done again on the requests'
# re-delivery, so s3 runs none either. Before the fix s2 ran every job a second time.
source "$(dirname "$0")/common.sh"
echo '{"retention_s": 1}' >"$work/config.json"
start_server s1 --workers 1 -c "$work/config.json"
s1_pid=$server_pid
n=3
mkfifo "$work/in"
client --timeout 30 eval <"$work/in" >"$work/results.jsonl" 2>"$work/eval.err" &
evaluator=$!
servers+=("$evaluator")   # stopped on exit too
exec 3>"$work/in"   # keeps eval reading, so its requests stay on the bus
job_lines kept "$n" 0.1 >&3
for i in $(seq "$n"); do wait_state "kept-$i" done 60; done
sleep 2.5   # past the retention and s1's next dispose
state=$(client --timeout 2 status kept-1 --json 2>/dev/null | jq -r .state || true)
note "status of kept-1 after the retention: '${state}'"
check_none_ran() {
  local joiner=$1
  for i in $(seq "$n"); do wait_log "$work/$joiner/winnowd.log" "job kept-$i was finished by server s1" 1 20; done
  sleep 1.5   # past the joiner's discovery grace and one claim settle
  for i in $(seq "$n"); do
    [[ $(runs "kept-$i" s1 s2 s3) == 1 ]] || fail "job kept-$i started $(runs "kept-$i" s1 s2 s3) times"
    [[ $(archives "kept-$i" s1 s2 s3) == 1 ]] || fail "job kept-$i has $(archives "kept-$i" s1 s2 s3) archives"
  done
  local rows; rows=$(sqlite3 "$work/$joiner/journal.sqlite" "select count(*) from jobs")
  [[ $rows == 0 ]] || fail "$joiner journalled $rows job(s)"
}
start_server s2 --workers 1 -c "$work/config.json" 3>&-
check_none_ran s2
kill -KILL "$s1_pid"; wait "$s1_pid" 2>/dev/null || true
kill -TERM "$server_pid"; wait "$server_pid" 2>/dev/null || true   # s2 leaves: only s1 knows
start_server s1 --workers 1 -c "$work/config.json" 3>&-
wait_log "$work/s1/winnowd.log" "] active$" 2 20
sleep 1
start_server s3 --workers 1 -c "$work/config.json" 3>&-
check_none_ran s3
exec 3>&-
wait "$evaluator" || fail "eval exit $?: $(cat "$work/eval.err")"
[[ $(jq -r .state "$work/results.jsonl" | grep -c '^done$') == "$n" ]] || fail "eval: $(cat "$work/results.jsonl")"
note "late joiner after the retention ok: s2 and s3 ran none of the $n finished jobs"
