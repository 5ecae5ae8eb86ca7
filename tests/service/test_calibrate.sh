#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# examples/calibrate.py, the scipy ask–tell loop over a long-lived `winnow eval`, runs a few
# Nelder–Mead iterations against a real server: every evaluation is answered while eval's stdin
# stays open (it deadlocked when eval did not stream), and it ends with the best set.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
# Debian's python (install-deps puts python3-scipy there), not whatever python3 is first on PATH.
py=/usr/bin/python3
$py -c "import scipy" 2>/dev/null || fail "python3-scipy missing for $py (scripts/install-deps.sh installs it)"
# Short, separating runs: a thin straw layer and 0.6 s of separation.
echo '{"settle_s": 0.05, "agitation_s": 0.05, "agitation_ramp_periods": 0, "fill_method": "layers", "duration_s": 0.6, "straw_area_density_kg_per_m2": 0.1, "grain_area_density_kg_per_m2": 0.1}' >"$work/settings.json"
cd "$WINNOW_SOURCE_DIR"
timeout 240 $py examples/calibrate.py examples/measured/synthetic-small.csv --fit grain_straw_friction --preset small \
  --settings "$work/settings.json" --winnow "$WINNOW" --winnow-run "$WINNOW_RUN" --domain "$domain" --max-evals 4 \
  >"$work/calibrate.out" 2>"$work/calibrate.err" || fail "calibrate.py failed: $(tail -5 "$work/calibrate.err")"
$py - "$work/calibrate.out" <<'PY' || fail "calibrate output: $(cat "$work/calibrate.out")"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
evals = [l for l in lines if "eval" in l]
best = lines[-1]
assert len(evals) >= 3, f"only {len(evals)} evaluations"
assert all(0.0 <= e["rmse"] <= 1.0 for e in evals), evals
assert "best_rmse" in best and best["best_rmse"] == min(e["rmse"] for e in evals), best
print(f"calibrate: {len(evals)} evaluations, best RMSE {best['best_rmse']:.4f} at {best['best_crop']}")
PY
echo "PASS"
