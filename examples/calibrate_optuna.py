#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Calibrate crop properties to a measured separation curve with Optuna, over `winnow eval`.

The Optuna counterpart of calibrate.py (same objective: the RMSE between the measured S(t) and the
simulated curve at the measured times). Optuna's ask–tell interface asks for --parallel trials at
once; they go to one long-lived `winnow eval --parallel N` as N lines, run as N jobs side by side
(on as many servers and workers as the domain has), and come back in the order they were sent.
Each field is searched on a log scale between --range bounds (default: the preset's value ÷ 3 to
× 3); a set the server rejects scores 1.0, the worst RMSE a fraction can have.

  examples/calibrate_optuna.py examples/measured/synthetic-small.csv \
      --fit straw_bending_modulus_pa grain_straw_friction --range grain_straw_friction 0.2 0.9 \
      --preset small --trials 20 --parallel 2

Needs a running winnowd on the same domain and Debian's python3-optuna. Prints one line per trial
and the best set as JSON at the end (the same lines as calibrate.py).
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

import optuna

sys.path.insert(0, str(Path(__file__).resolve().parent))
from calibrate import Evaluator, add_server_arguments, read_curve, rmse_of  # noqa: E402  (the shared loop pieces)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("measured", help="CSV t,S of the measured curve")
    p.add_argument("--fit", nargs="+", default=["straw_bending_modulus_pa", "grain_straw_friction"],
                   help="crop fields to vary")
    p.add_argument("--range", nargs=3, action="append", default=[], metavar=("FIELD", "LOW", "HIGH"),
                   help="search bounds of one field (repeatable; default the preset's value / 3 .. x 3)")
    add_server_arguments(p)
    p.add_argument("--trials", type=int, default=30)
    p.add_argument("--parallel", type=int, default=1, help="trials in flight at once (eval --parallel)")
    p.add_argument("--seed", type=int, default=1, help="the sampler's seed (the same seed asks the same trials)")
    args = p.parse_args()
    if args.parallel < 1 or args.trials < 1:
        p.error(f"--parallel {args.parallel} and --trials {args.trials}: both must be at least 1")

    t_meas, s_meas = read_curve(args.measured)
    preset = json.loads(subprocess.check_output([args.winnow_run, "--print-preset", args.preset], text=True))["crop"]
    bounds = {name: (preset[name] / 3.0, preset[name] * 3.0) for name in args.fit if name in preset}
    for name, low, high in args.range:
        if name not in args.fit:
            p.error(f"--range {name}: not one of the --fit fields {args.fit}")
        bounds[name] = (float(low), float(high))
    for name in args.fit:
        if name not in bounds:
            p.error(f"--fit {name}: not a crop field of preset '{args.preset}' (give --range {name} LOW HIGH)")
        low, high = bounds[name]
        if not 0 < low < high:
            p.error(f"--range {name} {low} {high}: expected 0 < LOW < HIGH (the search is on a log scale)")

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=args.seed))
    evaluate = Evaluator(args.winnow, args.preset, args.settings, args.domain, args.parallel * args.seeds)
    done = 0
    try:
        while done < args.trials:
            batch = [study.ask() for _ in range(min(args.parallel, args.trials - done))]
            crops = [{name: trial.suggest_float(name, *bounds[name], log=True) for name in args.fit} for trial in batch]
            for crop in crops:
                evaluate.send_set(crop, args.seeds)
            for trial, crop in zip(batch, crops):
                answers = evaluate.receive_set(args.seeds)
                rmse = rmse_of(answers, crop, t_meas, s_meas)
                t80 = (answers[0].get("fit") or {}).get("t80_raw_s")
                trial.set_user_attr("t80_raw_s", t80)
                study.tell(trial, rmse)
                done += 1
                print(json.dumps({"eval": done, "rmse": rmse, "t80_raw_s": t80, "crop": crop}), flush=True)
    finally:
        evaluate.close()
    best = study.best_trial
    print(json.dumps({"best_rmse": best.value, "best_crop": best.params, "t80_raw_s": best.user_attrs.get("t80_raw_s")}))


if __name__ == "__main__":
    main()
