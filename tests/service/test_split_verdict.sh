#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One request, one final state, when servers' verdicts differ (issue 10, found by the bus fuzzer:
# one request was "rejected" by s2 and "done" by s1). A server that would reject a request bids
# for it with rejecting_load (server/include/winnow/server/claim_book.hpp): any server that can
# run it wins the election; won, the rejection is the job's, and its done claim ends the
# election everywhere, so a server that finds the request valid later does not run it.
source "$(dirname "$0")/common.sh"
short_lease
declare -A pid

# 1. s1 stores a crop set whose writer then leaves the bus (the client exits); s2 starts after, so
#    it never hears of the set. A request naming it: s1 bids to run it, s2 (after crop_set_wait_s)
#    to reject it; s1 wins, and s2 publishes nothing of its own.
start_server s1 --workers 1; pid[s1]=$server_pid
client --timeout 20 crop-set "$WINNOW_SOURCE_DIR/examples/jobs/short-straw-set.json" >/dev/null || fail "crop-set"
wait_log "$work/s1/winnowd.log" "crop set 'short-straw' stored" 1 10
start_server s2 --workers 1; pid[s2]=$server_pid
wait_peers s1 s2
client --timeout 20 submit --file "$tiny" --crop-set short-straw --id split-1 >/dev/null || true
wait_state split-1 done 90
wait_log "$work/s2/winnowd.log" "job split-1: not rejected here" 1 10
! grep -q "rejected job 'split-1'" "$work/s2/winnowd.log" || fail "s2 rejected split-1, which s1 ran: $(grep -m1 "rejected job 'split-1'" "$work/s2/winnowd.log")"
for s in s1 s2; do kill -0 "${pid[$s]}" 2>/dev/null || fail "server $s died"; done
kill -TERM "${pid[s1]}" "${pid[s2]}"; wait "${pid[s1]}" "${pid[s2]}" || true

# 2. The valid verdict comes late: s3 gives up on a missing crop set at once (crop_set_wait_s 0)
#    and is elected to reject; s4 waits 20 s, and the set arrives 2 s later. Before the fix s3's
#    rejection (decided alone after claim_settle_s) was followed by s4's bid and run: rejected,
#    then done. Now s4 sees s3's done claim and does not run it.
echo '{"crop_set_wait_s": 0}' >"$work/impatient.json"
echo '{"crop_set_wait_s": 20}' >"$work/patient.json"
start_server s3 --workers 1 --config "$work/impatient.json"; pid[s3]=$server_pid
start_server s4 --workers 1 --config "$work/patient.json"; pid[s4]=$server_pid
wait_peers s3 s4
client --timeout 20 submit --file "$tiny" --crop-set late-set --id split-2 >/dev/null 2>&1 || true
wait_state split-2 rejected 20
jq '.set_id = "late-set"' "$WINNOW_SOURCE_DIR/examples/jobs/short-straw-set.json" >"$work/late-set.json"
client --timeout 20 crop-set "$work/late-set.json" >/dev/null || fail "crop-set late-set"
wait_log "$work/s4/winnowd.log" "crop set 'late-set' stored" 1 10
wait_log "$work/s4/winnowd.log" "job split-2 was finished by server s3; not running it" 1 10
sleep 2  # a bid and run of s4 would show within this (claim_settle_s 0.3 s, the tiny job starts at once)
state=$(client --timeout 5 status split-2 --json | jq -r .state)
[[ $state == rejected ]] || fail "split-2: final state '$state' after the rejection (two verdicts)"
(( $(runs split-2 s3 s4) == 0 )) || fail "split-2 ran after it was rejected"

# 3. Both reject (an unknown field value): one server is elected to say so, the other is silent.
jq '.settings.dt_s = -1' "$tiny" >"$work/bad.json"
client --timeout 20 submit --file "$work/bad.json" --id split-3 >/dev/null 2>&1 || true
wait_state split-3 rejected 20
wait_log "$work/s3/winnowd.log" "job split-3: not rejected here\|rejected job 'split-3'" 1 10
wait_log "$work/s4/winnowd.log" "job split-3: not rejected here\|rejected job 'split-3'" 1 10
n=$(cat "$work/s3/winnowd.log" "$work/s4/winnowd.log" | grep -c "rejected job 'split-3'" || true)
((n == 1)) || fail "split-3 rejected by $n servers, expected 1"
for s in s3 s4; do kill -0 "${pid[$s]}" 2>/dev/null || fail "server $s died"; done
echo "split verdict: ok"
