#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Presets that do not surprise (issue 12, defect 2): a job takes its crop set's preset unless it
# names one; a job that names none (nor its crop set) must give every field, as winnow-run reads
# a file without a preset; on acceptance the client prints the preset, the bodies, the simulated
# time and the server's estimate of the wall time, and the estimate of a job this server has run
# before is its measured rate.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
client --timeout 20 crop-set "$WINNOW_SOURCE_DIR/examples/jobs/short-straw-set.json" || fail "crop-set"

# 1. The crop set's preset (small) is the job's: its settings too (small: 1 + 0.4 + 4 s of
#    settling cap, agitation and separation; the default's would be 2 + 2 + 10 s).
client --timeout 20 submit --crop-set short-straw 2>"$work/set.err" >"$work/set.id" || fail "submit on the crop set: $(cat "$work/set.err")"
cat "$work/set.err" >&2
# queued or running: the client reads the job's newest status, and an idle worker may have
# started it before the client's reader matched (the plan is in both).
grep -Eq "(queued|running) on s1: preset small, " "$work/set.err" || fail "the acceptance does not say preset small"
simulated=$(grep -o "), [0-9.e+]* s simulated" "$work/set.err" | grep -o "[0-9.e+]* s" | head -1)
/usr/bin/python3 -c "import sys; t = float(sys.argv[1].split()[0]); assert 5.4 <= t < 6.5, t" "$simulated" \
  || fail "simulated $simulated: not the small preset's 5.4 s plus the taps"
client --timeout 20 cancel "$(cat "$work/set.id")" >/dev/null || fail "cancel"

# 2. No preset anywhere and not every field: rejected, saying how to fix it.
rc=0; client --timeout 20 submit --set settings.duration_s=1 2>"$work/none.err" >/dev/null || rc=$?
cat "$work/none.err" >&2
[[ $rc == 1 ]] || fail "a preset-less partial job was not rejected (exit $rc)"
grep -q "preset: none named, so every field is required" "$work/none.err" || fail "the rejection does not say why"
grep -q "name a preset (default, small)" "$work/none.err" || fail "the rejection does not say how to fix it"

# 3. No preset but every field (the shipped experiment file, as winnow-run reads it): accepted.
client --timeout 20 submit --file "$WINNOW_SOURCE_DIR/examples/experiments/small.json" 2>"$work/full.err" >"$work/full.id" \
  || fail "the full small.json was refused: $(cat "$work/full.err")"
grep -q "no preset (every field given)" "$work/full.err" || fail "the full file's acceptance: $(cat "$work/full.err")"
client --timeout 20 cancel "$(cat "$work/full.id")" >/dev/null || fail "cancel"

# 4. The estimate: the same tiny job twice. The second's estimate comes from the first's measured
#    rate, so it must be within 2x of the second's wall time either way (the estimate counts the
#    settling cap's steps, the bed may come to rest sooner; a shared CI machine's load varies).
for k in 1 2; do
  client --timeout 30 submit --file "$tiny" --wait --json 2>"$work/tiny$k.err" >"$work/tiny$k.json" || fail "tiny job $k"
done
grep -q "the default before a job has finished here" "$work/tiny1.err" || fail "the first estimate: $(cat "$work/tiny1.err")"
grep -q "this server's last 1 job(s)" "$work/tiny2.err" || fail "the second estimate is not the measured rate: $(cat "$work/tiny2.err")"
/usr/bin/python3 - "$work/tiny2.err" "$work/tiny2.json" <<'PY' || fail "the estimate is off"
import json, re, sys
note = open(sys.argv[1]).read(); result = json.loads(open(sys.argv[2]).read().splitlines()[-1])  # after the id line
m = re.search(r"about (\d+) (s|min) here", note)
assert m, note
estimate = float(m.group(1)) * (60 if m.group(2) == "min" else 1)
wall = result["wall_s"]
print(f"estimate {estimate} s, wall {wall:.1f} s")
assert 0.5 * wall - 1 <= estimate <= 2 * wall + 1, (estimate, wall)  # +-1 s: the estimate is rounded to whole seconds
PY
