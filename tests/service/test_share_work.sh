#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Two servers on one domain share a burst of jobs (README "Several servers on one domain"): each
# job runs exactly once (one run in the two logs, one journal row done, one archive in all) and
# both servers run some of them.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
start_server s2 --workers 1
wait_peers s1 s2
n=6
job_lines share "$n" 0.1 >"$work/jobs.jsonl"
client --timeout 30 eval <"$work/jobs.jsonl" >"$work/results.jsonl" || fail "eval: $(cat "$work/results.jsonl")"
[[ $(jq -r .state "$work/results.jsonl" | grep -c '^done$') == "$n" ]] || fail "not every job done: $(cat "$work/results.jsonl")"
for i in $(seq "$n"); do
  id=share-$i
  r=$(runs "$id" s1 s2); [[ $r == 1 ]] || fail "job $id started $r times"
  a=$(archives "$id" s1 s2); [[ $a == 1 ]] || fail "job $id has $a archives"
  done_rows=0
  for s in s1 s2; do
    done_rows=$((done_rows + $(sqlite3 "$work/$s/journal.sqlite" "select count(*) from jobs where job_id='$id' and state='done'")))
  done
  [[ $done_rows == 1 ]] || fail "job $id is done in $done_rows journals"
  ran_on=$( [[ -f $work/s1/$id.h5 ]] && echo s1 || echo s2 )
  said=$(client --timeout 5 status "$id" --json | jq -r .server_id)
  [[ $said == "$ran_on" ]] || fail "job $id ran on $ran_on but its status says $said"
done
n1=$(ls "$work/s1"/*.h5 2>/dev/null | wc -l); n2=$(ls "$work/s2"/*.h5 2>/dev/null | wc -l)
((n1 > 0 && n2 > 0)) || fail "the load was not shared: s1 ran $n1, s2 ran $n2"
((n1 + n2 == n)) || fail "$((n1 + n2)) archives for $n jobs"
note "share ok: s1 ran $n1, s2 ran $n2 of $n jobs, each once"
