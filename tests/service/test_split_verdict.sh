#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One request, one final state, when two servers know different crop sets (issue 10, found by the
# bus fuzzer: one request was "rejected" by s2 and "done" by s1). s1 stores a crop set whose
# writer then leaves the bus (the client exits); s2 starts after, so it never hears of the set.
# A request naming the set: s1 finds it valid and bids; s2, after crop_set_wait_s, would reject it
# (unknown crop set) — before the fix it published that rejection beside s1's done. Now s2 sees
# s1's bid and stays silent: the job ends done, and s2 publishes no verdict of its own.
source "$(dirname "$0")/common.sh"
short_lease
declare -A pid
start_server s1 --workers 1; pid[s1]=$server_pid
client --timeout 20 crop-set "$WINNOW_SOURCE_DIR/examples/jobs/short-straw-set.json" >/dev/null || fail "crop-set"
wait_log "$work/s1/winnowd.log" "crop set 'short-straw' stored" 1 10
start_server s2 --workers 1; pid[s2]=$server_pid
wait_peers s1 s2
client --timeout 20 submit --file "$tiny" --crop-set short-straw --id split-1 >/dev/null || true
wait_state split-1 done 90
sleep 3  # past s2's crop_set_wait_s (2 s) after the request
! grep -q "rejected job 'split-1'" "$work/s2/winnowd.log" || fail "s2 rejected split-1, which s1 ran: $(grep -m1 "rejected job 'split-1'" "$work/s2/winnowd.log")"
wait_log "$work/s2/winnowd.log" "job split-1: not rejected here" 1 10
for s in s1 s2; do kill -0 "${pid[$s]}" 2>/dev/null || fail "server $s died"; done
