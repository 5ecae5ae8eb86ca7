#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# winnow sweep (design → jobs → table) and winnow analyse (sensitivity of the sweep), on a sweep
# that separates: examples/jobs/sweep-quick.json, 2² + 1 centre of the quick small box (2 s).
source "$(dirname "$0")/common.sh"
start_server s1 --workers 2
client --timeout 20 sweep "$WINNOW_SOURCE_DIR/examples/jobs/sweep-quick.json" -o "$work/sweep.json" >"$work/table.txt" || fail "sweep exited $?"
cat "$work/table.txt" >&2
[[ $(jq '.runs | length' "$work/sweep.json") == 5 ]] || fail "expected 5 runs (2^2 + 1 centre)"
# Every run separates: done, its Weibull fit converged (a flat curve's is "no separation").
python3 - "$work/sweep.json" <<'PY' || fail "a run of the sweep did not separate"
import json, sys
runs = json.load(open(sys.argv[1]))["runs"]
for r in runs:
    assert r["state"] == "done", r
    assert r["fit"]["converged"] is True and r["fit"]["a"] > 0, (r["index"], r["fit"])
print("sweep: every run converged; a =", [round(r["fit"]["a"], 3) for r in runs])
PY
# S at 1 s: every run has it (the sweep file keeps each run's curve), and so does a (all converged).
client analyse "$work/sweep.json" --response S --at-s 1 >"$work/analysis.txt" 2>"$work/analysis.err" || fail "analyse S exited $?: $(cat "$work/analysis.err")"
cat "$work/analysis.txt" "$work/analysis.err" >&2
grep -q "sensitivity of S at 1 s over 5 of 5 runs" "$work/analysis.txt" || fail "S at 1 s: not every run analysed"
grep -q straw_length_m "$work/analysis.txt" || fail "analysis names no factor"
# 5 runs cannot hold 4 terms with 2 residual df: said, not hidden.
grep -q "5 runs cannot support the 4 terms asked for" "$work/analysis.err" || fail "the design's limit is not said"
client analyse "$work/sweep.json" --response a --json >"$work/a.json" 2>/dev/null || fail "analyse a exited $?"
[[ $(jq .runs "$work/a.json") == 5 ]] || fail "a: not every run analysed"
# t80_raw_s: the runs without it (a curve that stays below 0.8 in 2 s) are exactly the ones named,
# and analyse refuses (exit 1) if there are any; none are dropped silently.
rc=0; client analyse "$work/sweep.json" --response t80_raw_s --json >"$work/t80.json" 2>"$work/t80.err" || rc=$?
python3 - "$work/sweep.json" "$work/t80.json" "$rc" <<'PY' || fail "t80_raw_s: missing runs not named: $(cat "$work/t80.err")"
import json, sys
runs = json.load(open(sys.argv[1]))["runs"]; out = json.load(open(sys.argv[2])); rc = int(sys.argv[3])
lacking = sorted(r["job_id"] for r in runs if r["fit"]["t80_raw_s"] is None)
named = sorted(m["job_id"] for m in out["missing"])
assert named == lacking, (named, lacking)
assert rc == (1 if lacking else 0), rc
print("t80_raw_s: runs without it", lacking, "named; exit", rc)
PY
# The pictures (examples/plot_curves.py, issue 12): the sweep's archives as curves and as a seed
# band, and its main-effects chart. The chart's effects (numpy group means, mean at +1 minus mean
# at -1) must equal the effects `winnow analyse` fits by least squares (Eigen): in a 2² design
# with a centre point the two estimates are the same number (orthogonal columns), so they agree
# to rounding (1e-9 of the response's range).
plot="/usr/bin/python3 $WINNOW_SOURCE_DIR/examples/plot_curves.py"
shopt -s nullglob; archived=("$work"/s1/*.h5); shopt -u nullglob
[[ ${#archived[@]} == 5 ]] || fail "expected 5 archives in $work/s1, found ${#archived[@]}"
$plot curves "${archived[@]}" -o "$work/plots/curves" >"$work/plots-curves.json" || fail "plot_curves.py curves exited $?"
$plot seeds "${archived[@]}" -o "$work/plots/seeds" >"$work/plots-seeds.json" || fail "plot_curves.py seeds exited $?"
$plot effects "$work/sweep.json" --response S --at-s 1 -o "$work/plots/effects" >"$work/plots-effects.json" || fail "plot_curves.py effects exited $?"
client analyse "$work/sweep.json" --response S --at-s 1 --main-effects-only --json >"$work/main-effects.json" 2>/dev/null || fail "analyse --main-effects-only exited $?"
/usr/bin/python3 - "$work" <<'PY' || fail "the pictures or their numbers are wrong"
import json, sys, xml.etree.ElementTree as ET
work = sys.argv[1]
for name in ("curves", "seeds", "effects"):
    assert open(f"{work}/plots/{name}.png", "rb").read(8) == b"\x89PNG\r\n\x1a\n", name
    assert ET.parse(f"{work}/plots/{name}.svg").getroot().tag.endswith("svg"), name
curves = json.load(open(f"{work}/plots-curves.json"))
assert len(curves["runs"]) == 5 and all(r["fit_drawn"] for r in curves["runs"]), curves  # every fit converged (above)
seeds = json.load(open(f"{work}/plots-seeds.json"))
for lo, m, hi in zip(seeds["min"], seeds["mean"], seeds["max"]):
    assert lo - 1e-12 <= m <= hi + 1e-12, seeds
eff = json.load(open(f"{work}/plots-effects.json")); ana = json.load(open(f"{work}/main-effects.json"))
assert eff["runs"] == ana["runs"] == 5, (eff["runs"], ana["runs"])
fitted = {e["factor"]: e["effect"] for e in ana["ranking"]}
for e in eff["effects"]:
    assert abs(e["effect"] - fitted[e["factor"]]) <= 1e-9, (e, fitted)
print("plots: 3 pictures; main effects", {e["factor"]: round(e["effect"], 4) for e in eff["effects"]}, "= analyse's")
PY
