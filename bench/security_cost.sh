#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The cost of DDS Security (README "Security"): for each mode — plain (no security), SIGN and
# ENCRYPT (deploy/security/make-identities.sh --protection) — one winnowd on loopback and REPS
# runs of `service_probe rtt` (a fresh process each: its discovery time, participant creation →
# the server's request reader and status writer matched, then COUNT request → rejected-status
# round trips), and REPS timed `winnow submit` of the tiny job (process start → `queued` printed).
#   bench/security_cost.sh BUILD_DIR [DOMAIN=189] [REPS=5] [COUNT=200]
set -euo pipefail
build=$(cd "${1:?build dir, e.g. build/release}" && pwd)
domain=${2:-189} reps=${3:-5} count=${4:-200}
src=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'kill $server 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$work"' EXIT
loopback=file://$src/deploy/cyclonedds-loopback.xml
export OMP_WAIT_POLICY=passive
for mode in plain SIGN ENCRYPT; do
  server_uri=$loopback client_uri=$loopback identity="" config=()
  if [[ $mode != plain ]]; then
    pki=$work/pki-$mode
    "$src/deploy/security/make-identities.sh" -o "$pki" --protection "$mode" --server s1 --client alice >/dev/null
    echo '{"owner_from_identity": true}' >"$pki/owner.json"
    server_uri=$loopback,file://$pki/servers/s1/security.xml client_uri=$loopback,file://$pki/clients/alice/security.xml
    identity=alice config=(--config "$pki/owner.json")
  fi
  rm -rf "$work/archive"
  CYCLONEDDS_URI=$server_uri "$build/server/winnowd" --domain "$domain" --server-id s1 --workers 1 \
    --archive-dir "$work/archive" "${config[@]}" >"$work/server.out" 2>&1 &
  server=$!
  sleep 2
  for ((i = 0; i < reps; i++)); do
    CYCLONEDDS_URI=$client_uri WINNOW_IDENTITY=$identity "$build/tests/service/service_probe" rtt "$domain" "$count"
  done >"$work/rtt-$mode.jsonl"
  for ((i = 0; i < reps; i++)); do
    start=$(date +%s.%N)
    CYCLONEDDS_URI=$client_uri WINNOW_IDENTITY=$identity "$build/client/winnow" --domain "$domain" submit \
      --file "$src/examples/jobs/tiny.json" --set settings.duration_s=0.05 >/dev/null 2>&1
    echo "$(date +%s.%N) - $start" | bc
  done >"$work/submit-$mode.txt"
  kill -TERM "$server"; wait "$server" || true
  python3 - "$mode" "$work/rtt-$mode.jsonl" "$work/submit-$mode.txt" <<'PY'
import json, statistics as st, sys
mode, rtt, sub = sys.argv[1], [json.loads(l) for l in open(sys.argv[2])], [float(l) for l in open(sys.argv[3])]
def ms(xs): return f"{st.mean(xs):7.2f} ± {st.stdev(xs):5.2f}" if len(xs) > 1 else f"{xs[0]:7.2f}"
print(f"{mode:8s} discovery {ms([r['discovery_s'] * 1e3 for r in rtt])} ms | round trip mean of means {ms([r['rtt_ms_mean'] for r in rtt])} ms,"
      f" medians {ms([r['rtt_ms_median'] for r in rtt])} ms | winnow submit {ms([s * 1e3 for s in sub])} ms  (n = {len(rtt)} × {rtt[0]['count']})")
PY
done
