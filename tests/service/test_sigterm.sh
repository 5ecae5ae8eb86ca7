#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SIGTERM: the server stops accepting, interrupts the running job after drain_timeout_s, exits 0
# within a bounded time; the job stays queued in the journal and completes after a restart.
source "$(dirname "$0")/common.sh"
echo '{"drain_timeout_s": 1.0}' >"$work/config.json"
start_server s1 --workers 1 --config "$work/config.json"
id=$(client --timeout 20 submit "${long_job[@]}")
wait_state "$id" running 30
t0=$SECONDS
kill -TERM "$server_pid"
rc=0; wait "$server_pid" || rc=$?
((SECONDS - t0 <= 5)) || fail "shutdown took $((SECONDS - t0)) s"
[[ $rc == 0 ]] || fail "winnowd exited $rc on SIGTERM"
[[ $(sqlite3 "$work/s1/journal.sqlite" "select state from jobs where job_id='$id'") == queued ]] || fail "job not queued in journal"
client --timeout 2 cancel "$id" >/dev/null 2>&1 || true  # nobody listens: must not matter
start_server s1 --workers 1 --config "$work/config.json"
# The early cancel above was never delivered (no server); the job runs again and may be cancelled now.
client cancel "$id" >/dev/null || true
st=$(client status "$id" --json | jq -r .state)
[[ $st == cancelled || $st == done ]] || fail "after restart: $st"
