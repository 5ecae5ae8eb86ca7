#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Cancel of a queued and of a running job; the running one stops within a second.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
a=$(client --timeout 20 submit "${long_job[@]}")
b=$(client submit "${long_job[@]}")
wait_state "$a" running 30
state=$(client status "$b" --json | jq -r .state)
[[ $state == queued ]] || fail "second job should be queued, is $state"
client cancel "$b" --reason "test: queued" >/dev/null || fail "cancel of queued job"
[[ $(client status "$b" --json | jq -r .state) == cancelled ]] || fail "queued job not cancelled"
sleep 1
t0=$(date +%s.%N)
client cancel "$a" >/dev/null || fail "cancel of running job"
t1=$(date +%s.%N)
latency=$(echo "$t1 - $t0" | bc)
note "running job cancelled in $latency s (client round trip, incl. DDS discovery)"
python3 -c "import sys; sys.exit(0 if $latency < 2.0 else 1)" || fail "cancel took $latency s"
grep -q "job $a cancelled after" "$work/s1/winnowd.log" || fail "server log has no cancel"
[[ ! -e $work/s1/$a.h5 ]] || fail "a cancelled job must not be archived"
# the server goes on: a new job completes
c=$(client submit --file "$tiny" --wait) || fail "job after cancels"
