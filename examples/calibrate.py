#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Calibrate crop properties to a measured separation curve through `winnow eval` (DESIGN §3.5).

scipy's Nelder–Mead varies the chosen crop fields (in log space, so moduli and lengths stay
positive); each evaluation is one JSON line to a long-lived `winnow eval` subprocess and one
result line back. The objective is the RMSE between the measured S(t) and the simulated curve
interpolated at the measured times (the simulated curve is held at its last value beyond its end).

  examples/calibrate.py examples/measured/synthetic-small.csv \
      --fit straw_bending_modulus_pa grain_straw_friction --preset small --max-evals 20

Needs a running winnowd on the same domain (scripts/run-main.sh shows how to start one) and
Debian's python3-scipy. Prints one line per evaluation and the best set as JSON at the end.
"""
import argparse
import csv
import json
import math
import subprocess
import sys

import numpy as np
from scipy.optimize import minimize


def read_curve(path):
    t, s = [], []
    with open(path, newline="") as f:
        for row in csv.reader(f):
            if not row or row[0].startswith("#"):
                continue
            try:
                t.append(float(row[0]))
                s.append(float(row[1]))
            except ValueError:
                continue  # the header
    return np.array(t), np.array(s)


def curve_at(r, crop, t_meas):
    """One eval answer's curve at the measured times (held at its last value beyond its end), or
    None for a set the server rejected or a job that failed."""
    if "error" in r or r.get("state") != "done":
        print(f"rejected {crop}: {r.get('error') or r.get('reason') or r.get('state')}", file=sys.stderr)
        return None
    return np.interp(t_meas, np.array(r["curve"]["t_s"]), np.array(r["curve"]["S"]))


def rmse_of(answers, crop, t_meas, s_meas):
    """RMSE of the mean of the answers' curves (one per seed) against the measured one; 1.0 (the
    worst RMSE a fraction can have) when any of them was rejected or failed, so the optimiser
    moves away from the set."""
    curves = [curve_at(r, crop, t_meas) for r in (answers if isinstance(answers, list) else [answers])]
    if any(c is None for c in curves):
        return 1.0
    return float(np.sqrt(np.mean((np.mean(curves, axis=0) - s_meas) ** 2)))


def add_server_arguments(p):
    """The options every calibration loop shares: which jobs, and where `winnow eval` finds a server."""
    p.add_argument("--preset", default="small")
    p.add_argument("--settings", help="JSON file of experiment settings for every evaluation")
    p.add_argument("--winnow", default="build/release/client/winnow")
    p.add_argument("--winnow-run", default="build/release/runner/winnow-run", help="reads the preset's values")
    p.add_argument("--domain", type=int, default=0)
    p.add_argument("--seeds", type=int, default=1,
                   help="seeds per evaluation (1, 2, …): the objective is the RMSE of their mean curve. A DEM "
                        "curve of a few dozen kernels is a rugged function of the crop (a 0.2 %% change of a "
                        "friction can move the RMSE by 0.1); its seed mean is smoother")


class Evaluator:
    """One `winnow eval` process; each call writes a crop set and reads its result line."""

    def __init__(self, winnow, preset, settings_file, domain, parallel=1):
        cmd = [winnow, "--domain", str(domain), "eval", "--preset", preset, "--parallel", str(parallel)]
        if settings_file:
            cmd += ["--settings", settings_file]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)

    def send(self, crop):
        """Submits one crop set; eval answers in the order they were sent."""
        self.proc.stdin.write(json.dumps(crop) + "\n")
        self.proc.stdin.flush()

    def receive(self):
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("winnow eval ended; is a winnowd running on this domain?")
        return json.loads(line)

    def send_set(self, crop, seeds=1):
        """Submits `crop` as one job, or as one job per seed 1…seeds (whole job documents)."""
        if seeds == 1:
            return self.send(crop)
        for seed in range(1, seeds + 1):
            self.send({"crop": crop, "settings": {"seed": seed}})

    def receive_set(self, seeds=1):
        return [self.receive() for _ in range(seeds)]

    def __call__(self, crop, seeds=1):
        self.send_set(crop, seeds)
        return self.receive_set(seeds)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("measured", help="CSV t,S of the measured curve")
    p.add_argument("--fit", nargs="+", default=["straw_bending_modulus_pa", "grain_straw_friction"],
                   help="crop fields to vary")
    p.add_argument("--start", nargs="*", type=float, help="start values (default: the preset's)")
    add_server_arguments(p)
    p.add_argument("--max-evals", type=int, default=30)
    args = p.parse_args()

    t_meas, s_meas = read_curve(args.measured)
    preset = json.loads(subprocess.check_output(
        [args.winnow_run, "--print-preset", args.preset], text=True))["crop"]
    start = args.start or [preset[name] for name in args.fit]
    evaluate = Evaluator(args.winnow, args.preset, args.settings, args.domain, args.seeds)
    history = []

    def objective(x):
        crop = {name: float(math.exp(v)) for name, v in zip(args.fit, x)}
        answers = evaluate(crop, args.seeds)
        rmse = rmse_of(answers, crop, t_meas, s_meas)
        t80 = (answers[0].get("fit") or {}).get("t80_raw_s")  # seed 1's fit object (README "The fit object")
        history.append((rmse, crop, t80))
        print(json.dumps({"eval": len(history), "rmse": rmse, "t80_raw_s": t80, "crop": crop}))
        return rmse

    try:
        minimize(objective, np.log(start), method="Nelder-Mead",
                 options={"maxfev": args.max_evals, "xatol": 1e-3, "fatol": 1e-4})
    finally:
        evaluate.close()
    best = min(history, key=lambda h: h[0])
    print(json.dumps({"best_rmse": best[0], "best_crop": best[1], "t80_raw_s": best[2]}))


if __name__ == "__main__":
    main()
