#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A job that kills its server is not retried forever (issue 10, defect 3): the server is
# SIGKILLed while the job runs and restarted, max_attempts times (the default configuration's);
# each restart counts the dead run in the journal, and after the last the job ends failed with
# the reason instead of running again (before, it ran again after every restart, for ever).
source "$(dirname "$0")/common.sh"
max_attempts=$("$WINNOWD" --print-default-config | jq -r .max_attempts)
[[ $max_attempts =~ ^[0-9]+$ ]] || fail "the default configuration has no max_attempts"
id=max-attempts-1
start_server s1 --workers 1
client --timeout 20 submit --id "$id" "${long_job[@]}" >/dev/null || fail "submit"
# wait_run K: until the job runs its K-th attempt (status running, attempt K)
wait_run() {
  local start=$SECONDS st
  while ((SECONDS - start < 40)); do
    st=$(client --timeout 5 status "$id" --json 2>/dev/null | jq -r '"\(.state) \(.attempt)"' || true)
    [[ $st == "running $1" ]] && return 0
    sleep 0.2
  done
  fail "job $id: '$st' after 40 s, expected running attempt $1"
}
for k in $(seq "$max_attempts"); do
  wait_run "$k"
  kill -KILL "$server_pid"; wait "$server_pid" 2>/dev/null || true
  note "killed the server during attempt $k of $id"
  start_server s1 --workers 1
done
wait_state "$id" failed 30
reason=$(client status "$id" --json | jq -r .reason)
note "reason: $reason"
[[ $reason == *"died during $max_attempts of the job's $max_attempts run(s)"*"not run again (max_attempts = $max_attempts)"* ]] ||
  fail "the reason does not say why: $reason"
row=$(sqlite3 "$work/s1/journal.sqlite" "select state||' '||attempt||' '||crashes from jobs where job_id='$id'")
[[ $row == "failed $max_attempts $max_attempts" ]] || fail "journal row '$row', expected 'failed $max_attempts $max_attempts'"
runs=$(grep -c "running job $id (" "$work/s1/winnowd.log")
[[ $runs == "$max_attempts" ]] || fail "the job started $runs times, expected $max_attempts"
sleep 2
[[ $(grep -c "running job $id (" "$work/s1/winnowd.log") == "$max_attempts" ]] || fail "the failed job started again"
