#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Named crop sets: publish one, submit against it; an unknown name is rejected with a reason.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
client --timeout 20 crop-set "$WINNOW_SOURCE_DIR/examples/jobs/short-straw-set.json" || fail "crop-set"
client submit --file "$tiny" --crop-set short-straw --wait >/dev/null || fail "job on a named set"
rc=0; client submit --file "$tiny" --crop-set nope 2>"$work/err" || rc=$?
[[ $rc == 1 ]] && grep -q "crop_set_id" "$work/err" || fail "unknown set not rejected (exit $rc)"
client list --json >"$work/list.json"; grep -q "\"server_id\":\"s1\"" "$work/list.json" || fail "no server info: $(cat "$work/list.json")"
