#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A client killed mid-watch leaves the server unaffected.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
id=$(client --timeout 20 submit --file "$tiny" --set settings.duration_s=1.0)
client watch "$id" --plain >/dev/null 2>&1 &
watcher=$!
wait_state "$id" running 30
sleep 0.5
kill -KILL "$watcher"; wait "$watcher" 2>/dev/null || true
wait_state "$id" done 120
kill -0 "$server_pid" || fail "server died"
client submit --file "$tiny" --wait >/dev/null || fail "server does not take new jobs"
