# SPDX-License-Identifier: MIT
# Shared helpers of the service tests (sourced). Environment from CMake: WINNOWD, WINNOW, PROBE,
# WINNOW_TEST_DOMAIN, WINNOW_TEST_DIR, WINNOW_SOURCE_DIR, CYCLONEDDS_URI (loopback), and
# WINNOW_TEST_SECURITY=1 for the security tests (below).
set -euo pipefail
: "${WINNOWD:?}" "${WINNOW:?}" "${WINNOW_TEST_DOMAIN:?}" "${WINNOW_TEST_DIR:?}"
domain=$WINNOW_TEST_DOMAIN
work=$WINNOW_TEST_DIR
rm -rf "$work"
mkdir -p "$work"
tiny=$WINNOW_SOURCE_DIR/examples/jobs/tiny.json
# A job that runs for a minute or more of wall time, for tests that need one running or queued
# while they look (cancel, drain, kill): the tiny job with 60 s of agitation before the grain is
# released (2.4e6 steps). Not a long duration_s: the run ends once stop_fraction of the grain has
# passed, about 3.4 s after the release (some 6 s of wall time) however long duration_s is, and a
# test that queried a few times more on a slow machine found its "long" job done (CI, stop 20).
long_job=(--file "$tiny" --set settings.agitation_s=60)
servers=()
plain_uri=$CYCLONEDDS_URI   # the loopback configuration, without DDS Security

# DDS Security (README "Security"), with WINNOW_TEST_SECURITY=1: a test PKI in $work/pki made by
# deploy/security/make-identities.sh (servers s1…s3, clients alice and bob); every server starts
# with its identity and owner_from_identity, every client() runs as $CLIENT_IDENTITY (alice).
secure=${WINNOW_TEST_SECURITY:-0}
pki=$work/pki
if [[ $secure == 1 ]]; then
  "$WINNOW_SOURCE_DIR/deploy/security/make-identities.sh" -o "$pki" --server s1 --server s2 --server s3 \
    --client alice --client bob >/dev/null
  echo '{"owner_from_identity": true}' >"$pki/winnowd-test.json"
fi
# identity_uri ROLE NAME: CYCLONEDDS_URI as it is now (a short lease appended, say) plus the
# identity's Security fragment (ROLE: servers or clients)
identity_uri() { echo "$CYCLONEDDS_URI,file://$pki/$1/$2/security.xml"; }

fail() { echo "FAIL: $*" >&2; for f in "$work"/*/winnowd.log; do [[ -f $f ]] && { echo "--- $f" >&2; tail -20 "$f" >&2; }; done; exit 1; }
note() { echo "# $*" >&2; }

# start_server NAME [extra winnowd args…] → sets server_pid; archive in $work/NAME
start_server() {
  local name=$1; shift
  mkdir -p "$work/$name"
  local secure_args=() uri=$CYCLONEDDS_URI
  [[ $secure == 1 ]] && { secure_args=(--config "$pki/winnowd-test.json"); uri=$(identity_uri servers "$name"); }
  local args=("${secure_args[@]}" "$@")
  [[ ${WINNOW_TEST_TIME_SCALE:-1} != 1 ]] && scale_server_config "$name" args
  CYCLONEDDS_URI=$uri "$WINNOWD" --domain "${SERVER_DOMAIN:-$domain}" --server-id "$name" --archive-dir "$work/$name" \
    --log-level "${LOG_LEVEL:-info}" "${args[@]}" >"$work/$name.out" 2>&1 &
  server_pid=$!
  servers+=("$server_pid")
}
stop_all() {
  for p in "${servers[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${servers[@]}"; do wait "$p" 2>/dev/null || true; done
}
# A sanitizer's report in a server (or a client whose output went to a file) fails the test: a
# server that reports a race under the tsan preset may go on serving, and its stderr is only in
# $work/NAME.out. Run after the servers have stopped (their last reports are written at exit);
# ends every background process the test left.
sanitizer_reports() {
  local rc=$? found p
  stop_all
  # Whatever else the test left in the background (a `client … eval &` of a test that failed
  # early): its children first (a function run with & is a subshell), so no process outlives it.
  for p in $(jobs -p); do
    pkill -TERM -P "$p" 2>/dev/null || true
    kill -TERM "$p" 2>/dev/null || true
  done
  found=$(grep -rl -e 'WARNING: ThreadSanitizer' "$work" --include='*.out' --include='*.err' --include='*.txt' 2>/dev/null || true)
  if [[ -n $found ]]; then
    for f in $found; do echo "--- ThreadSanitizer report in $f" >&2; sed -n '/WARNING: ThreadSanitizer/,/^SUMMARY/p' "$f" | head -60 >&2; done
    echo "FAIL: ThreadSanitizer reports in $(echo "$found" | wc -l) file(s)" >&2
    exit 1
  fi
  exit "$rc"
}
trap sanitizer_reports EXIT

# The factor on the waits below, on `client --timeout` and `--settle`, on the servers'
# claim_settle_s and on the short lease (tests/service/CMakeLists.txt: 1, or 8 under the tsan
# preset, whose processes run 5–15× slower: an election decided after 0.3 s before a slower
# server's bid arrives starts a job on both). scaled N → N × the factor, rounded up.
time_scale=${WINNOW_TEST_TIME_SCALE:-1}
scaled() { awk -v t="$1" -v k="$time_scale" 'BEGIN { v = t * k; printf "%d\n", (v == int(v)) ? v : int(v) + 1 }'; }
# The factor on the tests' memory bounds: 1, or 5 under the tsan preset (TSan's documentation:
# "memory usage may increase by 5-10x"; the bus fuzzer's server peaked at 636 MB there, 166 MB here).
memory_scale=${WINNOW_TEST_MEMORY_SCALE:-1}

client() {
  local args=() a prev=""
  for a in "$@"; do
    [[ ($prev == --timeout || $prev == --settle) && $time_scale != 1 ]] && a=$(scaled "$a")
    args+=("$a")
    prev=$a
  done
  local settle=()
  [[ $time_scale != 1 && " ${args[*]} " != *" --settle "* ]] && settle=(--settle "$(scaled 0.5)")
  if [[ $secure == 1 ]]; then
    local who=${CLIENT_IDENTITY:-alice}
    CYCLONEDDS_URI=$(identity_uri clients "$who") "$WINNOW" --identity "${CLIENT_AS:-$who}" --domain "${CLIENT_DOMAIN:-$domain}" "${settle[@]}" "${args[@]}"
  else
    "$WINNOW" --domain "${CLIENT_DOMAIN:-$domain}" "${settle[@]}" "${args[@]}"
  fi
}

# scale_server_config NAME ARRAY: under a time scale, the server's claim_settle_s (the last
# -c/--config file's, which winnowd reads, else the default 0.3 s) × the scale, in a copy of that
# file; ARRAY (winnowd's extra arguments, by name) gets the copy's -c.
scale_server_config() {
  local name=$1 i at=-1 scaled_file="$work/$name.scaled.json"
  local -n server_args=$2
  for ((i = 0; i < ${#server_args[@]}; i++)); do
    [[ ${server_args[i]} == -c || ${server_args[i]} == --config ]] && at=$((i + 1))
  done
  if ((at >= 0)); then
    # A file that is not a JSON object is the test's own input (a bad configuration): passed as it is.
    jq -e --argjson k "$time_scale" '.claim_settle_s = ((.claim_settle_s // 0.3) * $k)' "${server_args[at]}" \
      >"$scaled_file" 2>/dev/null || return 0
    server_args[at]=$scaled_file
  else
    jq -n --argjson k "$time_scale" '{claim_settle_s: (0.3 * $k)}' >"$scaled_file"
    server_args+=(--config "$scaled_file")
  fi
}
# assert_unauthenticated_sees_nothing [seconds]: a participant without DDS Security matches none
# of the servers' readers and writers (service_probe unauthenticated)
assert_unauthenticated_sees_nothing() {
  local out
  out=$(CYCLONEDDS_URI=$plain_uri "$PROBE" unauthenticated "$domain" "${1:-3}") ||
    fail "an unauthenticated participant matched the service: $out"
  note "unauthenticated participant: $out"
}

# wait_state ID STATE [timeout s]
wait_state() {
  local id=$1 want=$2 timeout start=$SECONDS state=""
  timeout=$(scaled "${3:-60}")
  while ((SECONDS - start < timeout)); do
    state=$(client --timeout 5 status "$id" --json 2>/dev/null | jq -r .state || true)
    [[ $state == "$want" ]] && return 0
    sleep 0.2
  done
  fail "job $id: state '$state' after ${timeout}s, expected $want"
}

rss_kb() { awk '/VmRSS/ {print $2}' "/proc/$1/status"; }
hwm_kb() { awk '/VmHWM/ {print $2}' "/proc/$1/status"; }

# Work-sharing tests: a 2 s participant lease (× the time scale), so a killed server's claims lapse in about 2 s
# (README "Several servers on one domain"). Appended to the loopback configuration.
short_lease() {
  export CYCLONEDDS_URI="${CYCLONEDDS_URI:+$CYCLONEDDS_URI,}<CycloneDDS><Domain Id=\"any\"><Discovery><LeaseDuration>$(scaled 2)s</LeaseDuration></Discovery></Domain></CycloneDDS>"
}
# wait_log FILE PATTERN COUNT [timeout s]: until grep -c PATTERN FILE ≥ COUNT
wait_log() {
  local file=$1 pattern=$2 want=$3 timeout start=$SECONDS
  timeout=$(scaled "${4:-30}")
  while ((SECONDS - start < timeout)); do
    local n
    n=$(grep -c -- "$pattern" "$file" 2>/dev/null) || true
    ((${n:-0} >= want)) && return 0
    sleep 0.1
  done
  fail "$file: fewer than $want lines matching '$pattern' after ${timeout}s"
}
# wait_peers A B…: until every named server's log says it sees each of the others
wait_peers() {
  local a b
  for a in "$@"; do for b in "$@"; do
    [[ $a == "$b" ]] || wait_log "$work/$a/winnowd.log" "sees server $b" 1 20
  done; done
}
# job_lines PREFIX N [duration s]: N eval lines, job ids PREFIX-1…PREFIX-N, the tiny experiment
job_lines() {
  python3 - "$tiny" "$1" "$2" "${3:-0.3}" <<'PY'
import json, sys
tiny, prefix, n, duration = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
doc = json.load(open(tiny))
for i in range(1, n + 1):
    line = dict(doc, job_id=f"{prefix}-{i}")
    line["settings"] = dict(doc["settings"], duration_s=duration)
    print(json.dumps(line))
PY
}
# runs ID SERVER…: how many times the servers' logs say the job started
runs() {
  local id=$1 total=0 n; shift
  for s in "$@"; do n=$(grep -c "running job $id (" "$work/$s/winnowd.log" || true); total=$((total + n)); done
  echo "$total"
}
# archives ID SERVER…: how many archives of the job the servers hold
archives() {
  local id=$1; shift
  local total=0 s
  for s in "$@"; do [[ -f $work/$s/$id.h5 ]] && total=$((total + 1)); done
  echo "$total"
}
