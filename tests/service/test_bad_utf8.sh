#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# No sample stops a server (issue 10, defect 1). Two servers share a domain; the issue's
# reproduction (an owner that is not UTF-8) is rejected naming `owner` and both stay up (before,
# both exited with nlohmann's type_error.316: the owner, then the standby after its takeover).
# Then invalid UTF-8 in every string field of every topic a server reads (service_probe utf8):
# each bad request rejected naming its field, the rest logged and dropped, and a good job done.
source "$(dirname "$0")/common.sh"
short_lease
declare -A pid
start_server s1 --workers 1; pid[s1]=$server_pid
start_server s2 --workers 1; pid[s2]=$server_pid
wait_peers s1 s2
rc=0; client --timeout 20 submit --owner $'\xe9' --file "$tiny" >"$work/owner.out" 2>"$work/owner.err" || rc=$?
cat "$work/owner.err" >&2
[[ $rc == 1 ]] || fail "an owner that is not UTF-8: client exit $rc, expected 1 (rejected)"
grep -q 'rejected: owner = "\\xE9": not valid UTF-8' "$work/owner.err" || fail "the rejection does not name owner and its value"
sleep 3  # longer than the 2 s lease: a dead owner would have been taken over, and the standby died too
for s in s1 s2; do kill -0 "${pid[$s]}" 2>/dev/null || fail "server $s died on the owner"; done
"$PROBE" utf8 "$domain" >"$work/utf8.json" || { cat "$work/utf8.json" >&2; fail "probe utf8: not every sample answered as expected"; }
jq -c '{bad_samples_sent, requests_expected, as_expected}' "$work/utf8.json" >&2
for s in s1 s2; do
  kill -0 "${pid[$s]}" 2>/dev/null || fail "server $s died during the probe"
  # every bad sample was refused by the UTF-8 check at the edge, none by an exception deeper in
  n=$(grep -c "not valid UTF-8" "$work/$s/winnowd.log" || true)
  note "$s logged $n samples that are not UTF-8"
  # 4 crop sets + 8 requests (the 9th, its id, fails the id rule) + 2 cancels + 1 server id + 2 claims
  ((n >= 17)) || fail "$s logged only $n UTF-8 problems (≥ 17 bad samples reach each server)"
  ! grep -q "dropped, the server goes on" "$work/$s/winnowd.log" || fail "$s: a sample reached an exception: $(grep -m1 'dropped, the server goes on' "$work/$s/winnowd.log")"
done
client list >/dev/null || fail "the servers do not answer after the probe"
