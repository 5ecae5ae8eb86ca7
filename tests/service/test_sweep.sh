#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# winnow sweep (design → jobs → table) and winnow analyse (sensitivity of the sweep).
source "$(dirname "$0")/common.sh"
start_server s1 --workers 2
client --timeout 20 sweep "$WINNOW_SOURCE_DIR/examples/jobs/sweep-tiny.json" -o "$work/sweep.json" >"$work/table.txt" || fail "sweep exited $?"
cat "$work/table.txt" >&2
[[ $(jq '.runs | length' "$work/sweep.json") == 5 ]] || fail "expected 5 runs (2^2 + 1 centre)"
client analyse "$work/sweep.json" --response a >"$work/analysis.txt" || fail "analyse exited $?"
cat "$work/analysis.txt" >&2
grep -q straw_length_m "$work/analysis.txt" || fail "analysis names no factor"
