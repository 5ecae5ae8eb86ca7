#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SIGKILL the server that runs a job (README "Several servers on one domain"): the other server
# takes over the killed one's running job and its queued, never started one, and completes both;
# every job has exactly one archive (with WINNOW_TEST_SECURITY=1, service_security_takeover: the
# same with both servers and the client on DDS Security). Then the killed server restarts: its journal holds both jobs
# unfinished, but the other server's done claims say they are finished, so it does not rerun them.
source "$(dirname "$0")/common.sh"
short_lease
declare -A pid
start_server s1 --workers 1; pid[s1]=$server_pid
start_server s2 --workers 1; pid[s2]=$server_pid
wait_peers s1 s2
# Secured (service_security_takeover): the servers are on DDS Security, not the plain bus.
[[ $secure == 1 ]] && assert_unauthenticated_sees_nothing 1
n=4
job_lines takeover "$n" 0.4 >"$work/jobs.jsonl"
# eval keeps its requests on the bus until every result is in (the client stays alive).
client --timeout 30 eval <"$work/jobs.jsonl" >"$work/results.jsonl" 2>"$work/eval.err" &
evaluator=$!
servers+=("$evaluator")   # stopped on exit too
wait_log "$work/s1/winnowd.log" "running job takeover-" 1 30
wait_log "$work/s2/winnowd.log" "running job takeover-" 1 30
# the victim: the server that owns more jobs (with one worker it has one running, one not started)
owned() { grep -c "accepted job takeover-" "$work/$1/winnowd.log" || true; }
if (($(owned s1) >= $(owned s2))); then victim=s1 survivor=s2; else victim=s2 survivor=s1; fi
running=$(grep -o "running job takeover-[0-9]*" "$work/$victim/winnowd.log" | tail -1 | awk '{print $3}')
kill -KILL "${pid[$victim]}"; wait "${pid[$victim]}" 2>/dev/null || true
killed_at=$(date '+%Y-%m-%d %H:%M:%S.%N')
# its unfinished jobs: the running one and at least one never started
victim_jobs=()
for id in $(grep -o "accepted job takeover-[0-9]*" "$work/$victim/winnowd.log" | awk '{print $3}'); do
  grep -q "job $id done" "$work/$victim/winnowd.log" || victim_jobs+=("$id")
done
((${#victim_jobs[@]} >= 2)) || fail "$victim had ${#victim_jobs[@]} unfinished job(s) when killed, expected ≥ 2 (too fast for this test?)"
grep -q "job $running done" "$work/$victim/winnowd.log" && fail "job $running finished before the kill (too fast for this test)"
note "killed $victim while it ran $running and owned ${victim_jobs[*]}"
wait "$evaluator" || fail "eval exit $?: $(cat "$work/eval.err")"
[[ $(jq -r .state "$work/results.jsonl" | grep -c '^done$') == "$n" ]] || fail "not every job done: $(cat "$work/results.jsonl")"
log=$work/$survivor/winnowd.log
for id in "${victim_jobs[@]}"; do
  grep -q "accepted job $id .*taken over from server $victim" "$log" || fail "$survivor did not take over $id"
  [[ -f $work/$survivor/$id.h5 ]] || fail "$id not archived by $survivor"
done
for i in $(seq "$n"); do
  a=$(archives "takeover-$i" s1 s2); [[ $a == 1 ]] || fail "job takeover-$i has $a archives"
done
[[ $(runs "$running" s1 s2) == 2 ]] || fail "job $running: expected 2 starts (killed + taken over)"
for id in "${victim_jobs[@]}"; do
  [[ $id == "$running" ]] || [[ $(runs "$id" s1 s2) == 1 ]] || fail "job $id (never started on $victim) started $(runs "$id" s1 s2) times"
done
# Takeover time: from the kill to the survivor's owner claim, and to its start of the killed job.
# (Under load both servers may win round 1 before the other's bid arrives; the claim book settles
# it and the loser hands over, so the survivor's log can hold an earlier 'accepted' line too.)
t_claim=$(grep "accepted job $running .*taken over from" "$log" | tail -1 | sed 's/^\[\([^]]*\)\].*/\1/')
t_run=$(grep "running job $running (" "$log" | tail -1 | sed 's/^\[\([^]]*\)\].*/\1/')
python3 - "$killed_at" "$t_claim" "$t_run" <<'PY' >&2
import sys, datetime
f = lambda s: datetime.datetime.strptime(s[:26], "%Y-%m-%d %H:%M:%S.%f")
k, c, r = (f(s) for s in sys.argv[1:])
print(f"# takeover after SIGKILL: kill → owner claim {(c - k).total_seconds():.2f} s, kill → running {(r - k).total_seconds():.2f} s")
PY
# The victim restarts with the same id and archive: it does not run what was finished meanwhile.
start_server "$victim" --workers 1
for id in "${victim_jobs[@]}"; do
  wait_log "$work/$victim/winnowd.log" "job $id was finished by server $survivor" 1 20
done
sleep 1
for id in "${victim_jobs[@]}"; do
  state=$(sqlite3 "$work/$victim/journal.sqlite" "select state from jobs where job_id='$id'")
  [[ $state == handed_over ]] || fail "$victim's journal says $id is '$state', expected handed_over"
  [[ ! -f $work/$victim/$id.h5 ]] || fail "$victim archived $id after its restart"
done
[[ $(runs "$running" s1 s2) == 2 ]] || fail "the restarted $victim ran $running again"
note "takeover ok: $survivor completed ${victim_jobs[*]} of the killed $victim; the restarted $victim ran nothing"
