#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Pictures of winnow results, written as PNG and SVG (matplotlib; archives read with h5py).

  plot_curves.py curves RUN.h5 [RUN.h5 ...] -o out/curves
      S(t) of each archived run (points) with its Weibull fit S = 1 - exp(-a t^b) (line) and its
      raw t_0.8 (marker).
  plot_curves.py seeds RUN.h5 [RUN.h5 ...] -o out/seeds
      several runs of one job with different seeds: each run thin, their mean and its 95 % interval
      (Student t over the runs: one run is one sample of a stochastic experiment) and the min-max
      envelope, on the time span that every run covers.
  plot_curves.py effects SWEEP.json --response S --at-s 1 -o out/effects
      a sweep's main-effects chart (the file `winnow sweep -o` writes): the mean response at each
      coded level (-1, 0 = centre, +1) of each factor. --response S --at-s T reads S at T seconds
      after release off each run's curve; any other name is a figure of the run's fit (t80_raw_s,
      a, b, t80_fit_s, ...). Runs without the response are named on stderr, never dropped silently.

Each command writes OUT.png and OUT.svg and prints what it drew as one JSON object on stdout
(the numbers behind the picture, for a script or a test to check). The archive layout is the one
of archive/include/winnow/archive/archive.hpp: /job/<id>/curve (n x 2: t [s], S [-]) and the
attributes of /job/<id>/fit.
"""

import argparse
import json
import math
import os
import sys

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt

    return plt


def _scalar(value):
    """An HDF5 attribute as a plain Python value (bytes → str, numpy scalars → float/bool)."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_run(path):
    """One archive: its job id, curve (t, S), fit attributes and seed."""
    import h5py

    with h5py.File(path, "r") as f:
        if "job" not in f or len(f["job"]) != 1:
            raise ValueError(f"{path}: not a winnow archive (expected one group under /job)")
        job_id = next(iter(f["job"]))
        job = f["job"][job_id]
        curve = np.asarray(job["curve"][()], dtype=float)
        if curve.ndim != 2 or curve.shape[1] != 2:
            raise ValueError(f"{path}: /job/{job_id}/curve has shape {curve.shape}, expected (n, 2)")
        fit = {k: _scalar(v) for k, v in job["fit"].attrs.items()} if "fit" in job else {}
        # An archive written before the times carried their unit names them t80_raw, t80_fit, ...
        for older in ("t50_fit", "t80_fit", "t90_fit", "t50_raw", "t80_raw", "t90_raw"):
            if older in fit:
                fit.setdefault(older + "_s", fit.pop(older))
        if "converged" in fit:
            fit["converged"] = bool(fit["converged"])  # an HDF5 boolean, or 0/1 in an older archive
        seed = _scalar(job.attrs["seed"]) if "seed" in job.attrs else None
    return {"path": str(path), "job_id": job_id, "t_s": curve[:, 0], "S": curve[:, 1], "fit": fit, "seed": seed}


def weibull(a, b, t):
    """The separation model of the paper: S(t) = 1 - exp(-a t^b) (analysis/src/curve_fit.cpp)."""
    return 1.0 - np.exp(-a * np.power(np.maximum(t, 0.0), b))


def _finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def save(fig, out):
    folder = os.path.dirname(out)
    if folder:
        os.makedirs(folder, exist_ok=True)
    written = []
    for ext in ("png", "svg"):
        name = f"{out}.{ext}"
        fig.savefig(name, dpi=150, bbox_inches="tight")
        written.append(name)
    return written


def plot_curves(runs, out, title):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    drawn = []
    for i, run in enumerate(runs):
        colour = f"C{i % 10}"
        label = run["job_id"] if run["seed"] is None else f"{run['job_id']} (seed {run['seed']})"
        ax.plot(run["t_s"], run["S"], ".", ms=3, color=colour, label=label)
        fit = run["fit"]
        entry = {"job_id": run["job_id"], "points": int(len(run["t_s"])), "fit_drawn": False}
        if fit.get("converged") and _finite(fit.get("a")) and _finite(fit.get("b")):
            t = np.linspace(0.0, float(run["t_s"][-1]), 200)
            ax.plot(t, weibull(fit["a"], fit["b"], t), "-", lw=1.2, color=colour)
            entry["fit_drawn"] = True
        t80 = fit.get("t80_raw_s")
        if _finite(t80):
            ax.plot([t80], [0.8], "x", color=colour, ms=7)
            entry["t80_raw_s"] = t80
        drawn.append(entry)
    ax.axhline(0.8, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel("time after release t [s]")
    ax.set_ylabel("separated grain fraction S [-]")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title or "separation curves (points), Weibull fits (lines), raw t_0.8 (x)")
    ax.legend(fontsize=7, loc="lower right")
    files = save(fig, out)
    plt.close(fig)
    return {"command": "curves", "runs": drawn, "files": files}


def student_t_975(df):
    """t_{0.975, df}: scipy when installed, else the table (the intervals of studies/)."""
    try:
        from scipy import stats

        return float(stats.t.ppf(0.975, df))
    except ImportError:
        table = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228}
        return table.get(df, 1.96 + 2.5 / df)


def plot_seeds(runs, out, title):
    if len(runs) < 2:
        raise ValueError("seeds: give at least 2 runs (an interval needs two samples)")
    plt = _pyplot()
    end = min(float(r["t_s"][-1]) for r in runs)  # the span every run covers
    grid = np.linspace(0.0, end, 300)
    table = np.array([np.interp(grid, r["t_s"], r["S"]) for r in runs])
    n = len(runs)
    mean = table.mean(axis=0)
    half = student_t_975(n - 1) * table.std(axis=0, ddof=1) / math.sqrt(n)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for row in table:
        ax.plot(grid, row, "-", lw=0.6, color="0.6")
    ax.fill_between(grid, table.min(axis=0), table.max(axis=0), color="C0", alpha=0.12, label="min-max over the runs")
    ax.fill_between(grid, np.clip(mean - half, 0, 1), np.clip(mean + half, 0, 1), color="C0", alpha=0.35,
                    label="mean ± 95 % interval")
    ax.plot(grid, mean, "-", color="C0", lw=1.8, label=f"mean of {n} runs")
    ax.axhline(0.8, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel("time after release t [s]")
    ax.set_ylabel("separated grain fraction S [-]")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title or f"{n} seeds, to t = {end:.3g} s (where the shortest run ends)")
    ax.legend(fontsize=7, loc="lower right")
    files = save(fig, out)
    plt.close(fig)
    pick = [int(round(k)) for k in np.linspace(0, len(grid) - 1, 11)]
    return {"command": "seeds", "runs": n, "end_s": end,
            "t_s": [float(grid[k]) for k in pick], "mean": [float(mean[k]) for k in pick],
            "half_width_95": [float(half[k]) for k in pick],
            "min": [float(table[:, k].min()) for k in pick], "max": [float(table[:, k].max()) for k in pick],
            "files": files}


def run_response(run, response, at_s):
    """(value, why_missing) of one sweep run."""
    if run.get("state") != "done":
        return None, f"state {run.get('state')}"
    if response == "S":
        curve = run.get("curve") or {}
        t, s = curve.get("t_s") or [], curve.get("S") or curve.get("fraction") or []  # "fraction": a sweep file before 0.1
        if not t or len(t) != len(s):
            return None, "no curve"
        if at_s > t[-1]:
            return None, f"its curve ends at {t[-1]:.3g} s, before {at_s:g} s"
        return float(np.interp(at_s, t, s)), None
    value = (run.get("fit") or {}).get(response)
    if not _finite(value):
        return None, f"its fit has no {response}"
    return float(value), None


def plot_effects(sweep, response, at_s, out, title):
    factors = sweep.get("factors") or [f["name"] for f in sweep["design"]["factors"]]
    label = f"S at {at_s:g} s" if response == "S" else response
    rows, missing = [], []
    for run in sweep["runs"]:
        value, why = run_response(run, response, at_s)
        if value is None:
            missing.append({"run": run.get("index"), "job_id": run.get("job_id"), "why": why})
        else:
            rows.append((run["coded"], value))
    for m in missing:
        print(f"plot_curves.py: run {m['run']} ({m['job_id']}) has no {label}: {m['why']}", file=sys.stderr)
    if len(rows) < 2:
        raise ValueError(f"effects: only {len(rows)} runs have {label}")
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(factors), figsize=(2.4 * len(factors) + 1.0, 3.4), sharey=True, squeeze=False)
    effects = []
    grand = float(np.mean([v for _, v in rows]))
    for j, name in enumerate(factors):
        ax = axes[0][j]
        levels = sorted({coded[j] for coded, _ in rows})
        means = [float(np.mean([v for coded, v in rows if coded[j] == lv])) for lv in levels]
        ax.plot(levels, means, "o-", color="C0")
        for coded, v in rows:
            ax.plot([coded[j]], [v], ".", color="0.6", ms=4)
        ax.axhline(grand, color="0.6", lw=0.6, ls=":")
        ax.set_xticks(levels)
        ax.set_xlabel(f"{name}\n(coded level)", fontsize=8)
        lo = [v for coded, v in rows if coded[j] == -1]
        hi = [v for coded, v in rows if coded[j] == 1]
        # The main effect: mean at +1 minus mean at -1 (what `winnow analyse` calls the effect).
        effect = float(np.mean(hi) - np.mean(lo)) if lo and hi else None
        effects.append({"factor": name, "levels": levels, "means": means, "effect": effect})
    axes[0][0].set_ylabel(label)
    fig.suptitle(title or f"main effects on {label} ({len(rows)} of {len(sweep['runs'])} runs)", fontsize=10)
    files = save(fig, out)
    plt.close(fig)
    return {"command": "effects", "response": label, "runs": len(rows), "missing": missing,
            "grand_mean": grand, "effects": effects, "files": files}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0], epilog=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    for name in ("curves", "seeds"):
        s = sub.add_parser(name)
        s.add_argument("archives", nargs="+", help="archive files <job id>.h5 (winnowd's archive folder)")
    e = sub.add_parser("effects")
    e.add_argument("sweep", help="the sweep file of `winnow sweep -o`")
    e.add_argument("--response", default="S", help="S (with --at-s) or a fit figure: t80_raw_s, a, b, ... (default S)")
    e.add_argument("--at-s", type=float, default=1.0, help="for --response S: seconds after release (default 1)")
    for s in sub.choices.values():
        s.add_argument("-o", "--output", required=True, help="file name without extension: writes OUT.png and OUT.svg")
        s.add_argument("--title", default=None)
    args = p.parse_args(argv)
    try:
        if args.command == "effects":
            with open(args.sweep, encoding="utf-8") as f:
                sweep = json.load(f)
            if not isinstance(sweep, dict) or not isinstance(sweep.get("runs"), list):
                raise ValueError(f"{args.sweep}: not a sweep file (write one with `winnow sweep -o`)")
            if args.response == "S" and not (math.isfinite(args.at_s) and args.at_s >= 0):
                raise ValueError(f"--at-s {args.at_s}: expected seconds >= 0")
            summary = plot_effects(sweep, args.response, args.at_s, args.output, args.title)
        else:
            runs = [read_run(a) for a in args.archives]
            plot = plot_curves if args.command == "curves" else plot_seeds
            summary = plot(runs, args.output, args.title)
    except (OSError, ValueError, KeyError) as err:
        print(f"plot_curves.py: {err}", file=sys.stderr)
        return 2
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
