#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A third server joins after two servers finished a batch whose client is still running, so the
# batch's transient-local requests reach the newcomer too: the others' done claims tell it the
# jobs are finished, and it runs, journals and publishes none of them.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
start_server s2 --workers 1
wait_peers s1 s2
n=4
mkfifo "$work/in"
client --timeout 30 eval <"$work/in" >"$work/results.jsonl" 2>"$work/eval.err" &
evaluator=$!
servers+=("$evaluator")   # stopped on exit too
exec 3>"$work/in"   # keeps eval reading, so its requests stay on the bus
job_lines late "$n" 0.1 >&3
for i in $(seq "$n"); do wait_state "late-$i" done 60; done
start_server s3 --workers 1 3>&-   # it must not hold the pipe open
for i in $(seq "$n"); do wait_log "$work/s3/winnowd.log" "job late-$i was finished by server" 1 20; done
sleep 1.5   # past s3's discovery grace and one claim settle
for i in $(seq "$n"); do
  id=late-$i
  [[ $(runs "$id" s1 s2 s3) == 1 ]] || fail "job $id started $(runs "$id" s1 s2 s3) times"
  [[ $(archives "$id" s1 s2 s3) == 1 ]] || fail "job $id has $(archives "$id" s1 s2 s3) archives"
  said=$(client --timeout 5 status "$id" --json | jq -r .server_id)
  [[ $said != s3 ]] || fail "s3 published the status of $id"
done
rows=$(sqlite3 "$work/s3/journal.sqlite" "select count(*) from jobs")
[[ $rows == 0 ]] || fail "s3 journalled $rows job(s)"
exec 3>&-
wait "$evaluator" || fail "eval exit $?: $(cat "$work/eval.err")"
[[ $(jq -r .state "$work/results.jsonl" | grep -c '^done$') == "$n" ]] || fail "eval: $(cat "$work/results.jsonl")"
note "late joiner ok: s3 saw the $n finished jobs and ran none"
