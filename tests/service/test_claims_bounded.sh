#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Claims stay bounded (issue 10, defect 8): two servers share N jobs, so each job has one winner
# (owner, then done) and one losing bidder. Once the client is gone (its requests with it) and the
# retention has passed, no server keeps a claim instance of those jobs on the bus: a late
# transient-local reader sees none alive. Before the fix every losing bid stayed (N instances).
source "$(dirname "$0")/common.sh"
echo '{"retention_s": 1}' >"$work/config.json"
start_server s1 --workers 1 -c "$work/config.json"
start_server s2 --workers 1 -c "$work/config.json"
wait_peers s1 s2
n=10
job_lines bounded "$n" 0.1 >"$work/jobs.jsonl"
client --timeout 30 eval <"$work/jobs.jsonl" >"$work/results.jsonl" || fail "eval: $(cat "$work/results.jsonl")"
[[ $(jq -r .state "$work/results.jsonl" | grep -c '^done$') == "$n" ]] || fail "not every job done: $(cat "$work/results.jsonl")"
for i in $(seq "$n"); do
  [[ $(runs "bounded-$i" s1 s2) == 1 ]] || fail "job bounded-$i started $(runs "bounded-$i" s1 s2) times"
done
# While the servers live, their claims are in their writers' histories: retention 1 s, then the
# dispose runs on the servers' next loop turn (≤ 1 s); a reader listening 2 s hears every instance.
sleep 2.5
"$PROBE" claims "$domain" 2 >"$work/claims.json" || fail "probe claims: exit $?"
note "claims after $n jobs: $(cat "$work/claims.json")"
alive=$(jq .alive "$work/claims.json")
# Bound: no request is live and every job is past its retention, so nothing needs a claim. The
# instances a reader heard of at all are no bound (disposed ones are announced as such).
[[ $alive == 0 ]] || fail "$alive claim instance(s) alive after $n finished jobs (expected 0): $(cat "$work/claims.json")"
# The servers still work after their claims went: one more job runs once.
job_lines after 1 0.1 | client --timeout 30 eval >"$work/after.jsonl" || fail "eval after: $(cat "$work/after.jsonl")"
[[ $(jq -r .state "$work/after.jsonl") == done ]] || fail "the job after: $(cat "$work/after.jsonl")"
[[ $(runs after-1 s1 s2) == 1 ]] || fail "job after-1 started $(runs after-1 s1 s2) times"
note "claims bounded: 0 of the $n jobs' claims alive after the retention"
