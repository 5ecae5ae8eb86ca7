#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Work stealing (issue 11; README "Several servers on one domain", rule 10): a burst of 12
# jobs of a few seconds each lands on two busy servers with one worker each; a third server joins
# after the first jobs started. Queued jobs move to it: it runs some of them, and every job still
# runs exactly once (one start in all logs, one archive, one done row in all journals, one done
# claim on the bus, its status said by the server that archived it); a moved job's row on the
# server it left is handed_over. Before the offers the third server stood by and ran none.
# WINNOW_STEAL_THIRD=late (default) | now | none and WINNOW_STEAL_JOBS (12) serve the README's
# measurement (jobs per server and wall time with 2 and 3 servers).
source "$(dirname "$0")/common.sh"
third=${WINNOW_STEAL_THIRD:-late}
n=${WINNOW_STEAL_JOBS:-12}
names=(s1 s2)
start_server s1 --workers 1 --threads-per-job 1
start_server s2 --workers 1 --threads-per-job 1
if [[ $third == now ]]; then start_server s3 --workers 1 --threads-per-job 1; names+=(s3); fi
wait_peers "${names[@]}"
# duration 1.5 s simulated: about 3–5 s of wall time per job here (two loaded cores), so the burst queues.
job_lines steal "$n" 1.5 >"$work/jobs.jsonl"
t0=$(date +%s.%N)
# Not through client(): a function's `&` is a subshell, whose pid is not the client's, and the
# exit trap's SIGTERM would leave the client running past a failed test.
"$WINNOW" --domain "$domain" --timeout "$(scaled 120)" eval <"$work/jobs.jsonl" >"$work/results.jsonl" 2>"$work/eval.err" &
evaluator=$!
servers+=("$evaluator")   # stopped on exit too
if [[ $third == late ]]; then
  wait_log "$work/s1/winnowd.log" "running job steal-" 1 60
  wait_log "$work/s2/winnowd.log" "running job steal-" 1 60
  start_server s3 --workers 1 --threads-per-job 1
  names+=(s3)
fi
wait "$evaluator" || fail "eval exit $?: $(cat "$work/eval.err")"
t1=$(date +%s.%N)
[[ $(jq -r .state "$work/results.jsonl" | grep -c '^done$') == "$n" ]] || fail "not every job done: $(cat "$work/results.jsonl")"
declare -A ran
for s in "${names[@]}"; do ran[$s]=0; done
for i in $(seq "$n"); do
  id=steal-$i
  r=$(runs "$id" "${names[@]}"); [[ $r == 1 ]] || fail "job $id started $r times"
  a=$(archives "$id" "${names[@]}"); [[ $a == 1 ]] || fail "job $id has $a archives"
  done_rows=0 ran_on=""
  for s in "${names[@]}"; do
    d=$(sqlite3 "$work/$s/journal.sqlite" "select count(*) from jobs where job_id='$id' and state='done'")
    done_rows=$((done_rows + d))
    [[ -f $work/$s/$id.h5 ]] && ran_on=$s
  done
  [[ $done_rows == 1 ]] || fail "job $id is done in $done_rows journals"
  ran[$ran_on]=$((ran[$ran_on] + 1))
  said=$(client --timeout 5 status "$id" --json | jq -r .server_id)
  [[ $said == "$ran_on" ]] || fail "job $id ran on $ran_on but its status says $said"
  # Every other journal that holds the job left it: handed_over, never queued or running.
  for s in "${names[@]}"; do
    [[ $s == "$ran_on" ]] && continue
    st=$(sqlite3 "$work/$s/journal.sqlite" "select state from jobs where job_id='$id'")
    [[ -z $st || $st == handed_over ]] || fail "job $id ran on $ran_on but $s's journal says '$st'"
  done
done
# One done claim per job: instances are keyed by (job, server), so a second finisher shows as one more.
"$PROBE" claims "$domain" 2 >"$work/claims.json" || fail "probe claims: exit $?"
done_claims=$(jq '.alive_by_state.done // 0' "$work/claims.json")
[[ $done_claims == "$n" ]] || fail "$done_claims done claims for $n jobs: $(cat "$work/claims.json")"
moved=$(cat "$work"/s*/winnowd.log | grep -c "accepted job steal-.*moved from server" || true)
summary="jobs per server:"
for s in "${names[@]}"; do summary+=" $s ${ran[$s]}"; done
wall=$(python3 -c "print(f'{$t1 - $t0:.1f}')")
note "work stealing ($third third server): $summary; $moved moved; wall time of the burst $wall s"
if [[ $third != none ]]; then
  ((ran[s3] > 0)) || fail "the third server ran none of the $n jobs ($summary)"
fi
