#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Bad input over the bus: absurd fields, unknown crop set and preset, bad enum, empty id, 10 MB
# strings, in a burst of 1000 requests: each bad one rejected with a reason, the good ones done,
# the server stays up and its memory stays bounded.
source "$(dirname "$0")/common.sh"
LOG_LEVEL=warn start_server s1 --workers 2
client --timeout 20 list >/dev/null || fail "server not up"
rss0=$(rss_kb "$server_pid")
"$PROBE" burst "$domain" 1000 20 >"$work/burst.json" || { cat "$work/burst.json"; fail "burst: not every request answered as expected"; }
cat "$work/burst.json" >&2
kill -0 "$server_pid" || fail "server died"
client list >/dev/null || fail "server does not answer after the burst"
rss1=$(rss_kb "$server_pid"); hwm=$(hwm_kb "$server_pid")
note "server RSS before ${rss0} kB, after ${rss1} kB, peak ${hwm} kB"
((hwm < 400000 * memory_scale)) || fail "server peak RSS ${hwm} kB is not bounded"
# a bad job file is refused by the client itself (exit 2), a rejected one by the server (exit 1)
echo '{"crop": {"straw_lenght_m": 0.1}}' >"$work/typo.json"
rc=0; client submit --file "$work/typo.json" 2>"$work/typo.err" || rc=$?
[[ $rc == 2 ]] && grep -q straw_lenght_m "$work/typo.err" || fail "typo not named (exit $rc)"
rc=0; client submit --file "$tiny" --set crop.straw_radius_m=-1 2>"$work/neg.err" || rc=$?
[[ $rc == 1 ]] && grep -q "crop.straw_radius_m" "$work/neg.err" || fail "negative radius not rejected by field (exit $rc)"
