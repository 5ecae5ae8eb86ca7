# SPDX-License-Identifier: MIT
# Shared helpers of the service tests (sourced). Environment from CMake: WINNOWD, WINNOW, PROBE,
# WINNOW_TEST_DOMAIN, WINNOW_TEST_DIR, WINNOW_SOURCE_DIR, CYCLONEDDS_URI (loopback).
set -euo pipefail
: "${WINNOWD:?}" "${WINNOW:?}" "${WINNOW_TEST_DOMAIN:?}" "${WINNOW_TEST_DIR:?}"
domain=$WINNOW_TEST_DOMAIN
work=$WINNOW_TEST_DIR
rm -rf "$work"
mkdir -p "$work"
tiny=$WINNOW_SOURCE_DIR/examples/jobs/tiny.json
servers=()

fail() { echo "FAIL: $*" >&2; for f in "$work"/*/winnowd.log; do [[ -f $f ]] && { echo "--- $f" >&2; tail -20 "$f" >&2; }; done; exit 1; }
note() { echo "# $*" >&2; }

# start_server NAME [extra winnowd args…] → sets server_pid; archive in $work/NAME
start_server() {
  local name=$1; shift
  mkdir -p "$work/$name"
  "$WINNOWD" --domain "${SERVER_DOMAIN:-$domain}" --server-id "$name" --archive-dir "$work/$name" \
    --log-level "${LOG_LEVEL:-info}" "$@" >"$work/$name.out" 2>&1 &
  server_pid=$!
  servers+=("$server_pid")
}
stop_all() {
  for p in "${servers[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${servers[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap stop_all EXIT

client() { "$WINNOW" --domain "${CLIENT_DOMAIN:-$domain}" "$@"; }

# wait_state ID STATE [timeout s]
wait_state() {
  local id=$1 want=$2 timeout=${3:-60} start=$SECONDS state=""
  while ((SECONDS - start < timeout)); do
    state=$(client --timeout 5 status "$id" --json 2>/dev/null | jq -r .state || true)
    [[ $state == "$want" ]] && return 0
    sleep 0.2
  done
  fail "job $id: state '$state' after ${timeout}s, expected $want"
}

rss_kb() { awk '/VmRSS/ {print $2}' "/proc/$1/status"; }
hwm_kb() { awk '/VmHWM/ {print $2}' "/proc/$1/status"; }
