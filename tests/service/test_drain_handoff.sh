#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A draining server hands its queued jobs to the others at once (issue 11; README "Several
# servers on one domain", rule 10). Two servers with one worker each: A runs a long job (the tiny
# job with 3× its straw, 1.4e5 steps of 3× the cost), B a shorter one (1 s simulated, 4e4 steps),
# and short jobs (0.2 s, 1e4 steps) queue on both: what B has to run after the SIGTERM is well
# under what A has left. SIGTERM to
# A (drain_timeout_s 300: its drain lasts until its long job ends): B accepts every job queued on
# A within 3 s,
# while B's own worker is still busy (so this is the drain's offer, not an idle server's), and
# finishes them before A's long job is done, i.e. well before A's drain ends. Then hand-long is
# cancelled and A exits 0; its journal says handed_over for each moved job; every job runs once
# (hand-long is not taken over: its cancel is final). Before
# the offers A kept its queued jobs until it exited, and B took them over only then.
source "$(dirname "$0")/common.sh"
echo '{"drain_timeout_s": 300.0}' >"$work/config.json"
declare -A pid
start_server s1 --workers 1 --threads-per-job 1 -c "$work/config.json"; pid[s1]=$server_pid
start_server s2 --workers 1 --threads-per-job 1 -c "$work/config.json"; pid[s2]=$server_pid
wait_peers s1 s2
# The tiny job ends at 3.4 s simulated however long its duration (its grain is through); three
# times its straw makes each step about 3× dearer, and the bed slower to pass.
client --timeout 20 submit --id hand-long --file "$tiny" --set settings.duration_s=8 \
  --set settings.straw_area_density_kg_per_m2=0.6 >/dev/null
wait_state hand-long running 30
client --timeout 20 submit --id hand-mid --file "$tiny" --set settings.duration_s=1 >/dev/null
wait_state hand-mid running 30
ran_on() { client --timeout 5 status "$1" --json | jq -r .server_id; }
a=$(ran_on hand-long); b=$(ran_on hand-mid)
[[ $a != "$b" ]] || fail "both long jobs on $a (the second should go to the idle server)"
n=4
job_lines hand "$n" 0.2 >"$work/jobs.jsonl"
# Not through client(): a function's `&` is a subshell, whose pid is not the client's, and the
# exit trap's SIGTERM would leave the client running past a failed test.
"$WINNOW" --domain "$domain" --timeout "$(scaled 120)" eval <"$work/jobs.jsonl" >"$work/results.jsonl" 2>"$work/eval.err" &
evaluator=$!
servers+=("$evaluator")
for i in $(seq "$n"); do wait_state "hand-$i" queued 30; done
queued_on_a=()
for i in $(seq "$n"); do [[ $(ran_on "hand-$i") == "$a" ]] && queued_on_a+=("hand-$i"); done
((${#queued_on_a[@]} >= 1)) || fail "no short job queued on $a (the hash split them all to $b)"
[[ $(client status hand-mid --json | jq -r .state) == running ]] || fail "hand-mid finished before the drain (too fast for this test)"
kill -TERM "${pid[$a]}"
wait_log "$work/$a/winnowd.log" "draining" 1 10
t_term=$SECONDS
for id in "${queued_on_a[@]}"; do wait_log "$work/$b/winnowd.log" "accepted job $id " 1 3; done
note "drain of $a: ${queued_on_a[*]} accepted by $b within $((SECONDS - t_term)) s"
[[ $(client status hand-mid --json | jq -r .state) == running ]] || fail "$b's worker was idle when it took the jobs (not the drain's hand-over)"
# Until every moved job is done; hand-long done first means the drain would have been as quick.
left=("${queued_on_a[@]}")
while ((${#left[@]} > 0)); do
  ((SECONDS - t_term < $(scaled 300))) || fail "moved jobs ${left[*]} not done after 300 s"
  [[ $(client --timeout 5 status hand-long --json | jq -r .state) == running ]] ||
    fail "hand-long finished before the moved jobs ${left[*]}: the hand-over did not beat the drain"
  still=()
  for id in "${left[@]}"; do [[ $(client --timeout 5 status "$id" --json | jq -r .state) == done ]] || still+=("$id"); done
  left=("${still[@]}")
  sleep 0.5
done
note "the moved jobs finished on $b $((SECONDS - t_term)) s after the SIGTERM, while $a still ran hand-long"
# hand-long would keep A draining for minutes more: cancelled, A's drain ends and it exits 0.
client cancel hand-long --reason "the test is over" >/dev/null || fail "cancel of hand-long"
rc=0; wait "${pid[$a]}" || rc=$?
((rc == 0)) || fail "$a exited $rc"
wait "$evaluator" || fail "eval exit $?: $(cat "$work/eval.err")"
[[ $(jq -r .state "$work/results.jsonl" | grep -c '^done$') == "$n" ]] || fail "eval: $(cat "$work/results.jsonl")"
for id in "${queued_on_a[@]}"; do
  st=$(sqlite3 "$work/$a/journal.sqlite" "select state from jobs where job_id='$id'")
  [[ $st == handed_over ]] || fail "$a's journal says $id is '$st', expected handed_over"
  [[ -f $work/$b/$id.h5 ]] || fail "$id not archived by $b"
done
for id in hand-long hand-mid $(seq -f "hand-%g" "$n"); do
  r=$(runs "$id" s1 s2); [[ $r == 1 ]] || fail "job $id started $r times"
done
for id in hand-mid $(seq -f "hand-%g" "$n"); do
  x=$(archives "$id" s1 s2); [[ $x == 1 ]] || fail "job $id has $x archives"
done
note "drain hand-over ok: $a handed ${#queued_on_a[@]} queued job(s) to $b at once and finished its own"
