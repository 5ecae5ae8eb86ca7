#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# winnow-run's -o and --checkpoint on what is not a regular file. The output is written as a
# temporary renamed over its path, the checkpoint likewise and removed at the end: on a device or
# a FIFO that replaced it with a regular file, and as root `-o /dev/null` replaced /dev/null
# itself (found on this project's machine: /dev/null a 12 GB file). Checked on a FIFO (never on
# /dev/null: a regression would break the host): -o writes the lines through it and leaves it a
# FIFO, --checkpoint on it is refused (exit 2, naming the option) before the run, and -o into a
# folder that does not exist is a file error (exit 4), no temporary left.
set -euo pipefail
run=${WINNOW_RUN:?WINNOW_RUN is the winnow-run binary}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
export OMP_WAIT_POLICY=passive
cat >"$work/scenario.json" <<JSON
{"preset": "small",
 "settings": {"fill_method": "layers", "straw_area_density_kg_per_m2": 0.15, "grain_area_density_kg_per_m2": 0.3,
              "box_height_m": 0.12, "settle_s": 0.02, "agitation_s": 0.02, "agitation_ramp_periods": 0,
              "duration_s": 0.05, "threads": 1}}
JSON

mkfifo "$work/fifo"
timeout 60 cat "$work/fifo" >"$work/through-fifo" &  # bounded: a run that replaced the FIFO never opens it
reader=$!
"$run" -q "$work/scenario.json" -o "$work/fifo" || fail "-o on a FIFO: exit $?"
wait "$reader" || true
[[ -p $work/fifo ]] || fail "-o replaced the FIFO"
[[ ! -e $work/fifo.partial ]] || fail "-o left $work/fifo.partial"
jq -e 'select(.type == "result") | .steps > 0' "$work/through-fifo" >/dev/null ||
  fail "the lines written through the FIFO hold no result: $(head -c 300 "$work/through-fifo")"

rc=0
"$run" -q "$work/scenario.json" -o "$work/out.jsonl" --checkpoint "$work/fifo" 2>"$work/err" || rc=$?
((rc == 2)) || fail "--checkpoint on a FIFO: exit $rc, expected 2 (refused)"
grep -q -- "--checkpoint $work/fifo is refused: it exists and is not a regular file" "$work/err" ||
  fail "--checkpoint on a FIFO: $(cat "$work/err")"
[[ -p $work/fifo && ! -e $work/out.jsonl ]] || fail "--checkpoint on a FIFO: the FIFO changed or the run went on"

rc=0
"$run" -q "$work/scenario.json" -o "$work/no-such-folder/out.jsonl" 2>"$work/err" || rc=$?
((rc == 4)) || fail "-o into a missing folder: exit $rc, expected 4 (a file error)"
grep -q "cannot write" "$work/err" || fail "-o into a missing folder: $(cat "$work/err")"
echo "PASS: -o through a FIFO, --checkpoint on a FIFO refused, -o into a missing folder exit 4"
