#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One request, one verdict, when the servers hear each other late. Both servers drop a share of
# the packets they send (Cyclone's Internal/Test/XmitLossiness, per mille), so a bid reaches the
# other server only after a retransmission: 100 ms (a heartbeat) or more, often more than
# claim_settle_s (0.3 s). Every request is one that both servers reject (settings.dt_s = -1),
# each bids with rejecting_load, and the election must elect one of them to say so. Before the
# servers waited for each other's bid (WorkSharing::elect, word_wait), a server whose peer's bid
# was late decided alone, and both rejected the same request (the bus fuzzer on CI, stop 21: the
# "answered by two servers" check); with these defaults 3 of 5 runs failed then (15–46 of the
# 120 requests rejected by both). $WINNOW_LOSSY_PERMILLE (default 400), $WINNOW_LOSSY_JOBS
# (default 40) and $WINNOW_LOSSY_ROUNDS (default 3) choose the run.
source "$(dirname "$0")/common.sh"
permille=${WINNOW_LOSSY_PERMILLE:-400}
jobs=${WINNOW_LOSSY_JOBS:-40}
client_uri=$CYCLONEDDS_URI
lossy="<CycloneDDS><Domain Id=\"any\"><Internal><Test><XmitLossiness>$permille</XmitLossiness></Test></Internal></Domain></CycloneDDS>"
declare -A pid
for s in s1 s2; do
  CYCLONEDDS_URI="$client_uri,$lossy" start_server "$s" --workers 1; pid[$s]=$server_pid
done
wait_peers s1 s2
rounds=${WINNOW_LOSSY_ROUNDS:-3}
twice=0
for ((r = 1; r <= rounds; r++)); do
  job_lines "lossy-$r" "$jobs" | jq -c '.settings.dt_s = -1' >"$work/lines-$r.jsonl"
  client --timeout 120 eval --parallel 0 <"$work/lines-$r.jsonl" >"$work/results-$r.jsonl" || true
  answered=$(jq -s 'length' "$work/results-$r.jsonl")
  ((answered == jobs)) || fail "round $r: eval answered $answered of $jobs lines"
done
sleep 2  # a second verdict, by the other server, would be in its log within this
for ((r = 1; r <= rounds; r++)); do
  for ((i = 1; i <= jobs; i++)); do
    n=$(cat "$work/s1/winnowd.log" "$work/s2/winnowd.log" | grep -c "rejected job 'lossy-$r-$i'" || true)
    ((n == 1)) || { note "lossy-$r-$i rejected by $n servers"; twice=$((twice + 1)); }
  done
done
for s in s1 s2; do kill -0 "${pid[$s]}" 2>/dev/null || fail "server $s died"; done
((twice == 0)) || fail "$twice of $((rounds * jobs)) requests were not rejected by exactly one server"
echo "lossy election: $((rounds * jobs)) requests, one verdict each"
