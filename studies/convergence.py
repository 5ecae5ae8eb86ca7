#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Convergence study of the separation curve (issue 9): does the answer move when a numerical or
model choice that should not matter is changed?

For each variant of studies/convergence.json (time step, straw segments, contact modulus, side
walls or periodic sides, box size, fill method ...) and each seed, runs winnow-run and reads
S(1 s), S(2 s), t_0.5 and t_0.8 off the raw curve. Prints, per variant, the seed mean and the 95 %
interval x̄ ± t_{0.975,n-1} s/√n (Student t over the seeds: the experiment is stochastic, one run
is one sample), and the straws that passed the grating. Writes studies/results/<name>/ (one JSON
lines file per run, reused when present: delete it to rerun), results.md and curves.png. Each run
checkpoints every 300 s of wall time (--checkpoint-interval; seedN.ckpt beside its output), so a study stopped part-way
goes on where it stopped when it is started again with the same arguments.

  studies/convergence.py                # every variant, 5 seeds (hours on 2 cores)
  studies/convergence.py --short        # the short set of the JSON file (3 seeds)
  studies/convergence.py -j 2 --only "dt x1/2" --only reference
"""
import argparse
import copy
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def t_quantile_975(df):
    try:
        from scipy.stats import t
        return float(t.ppf(0.975, df))
    except ImportError:  # table (A&S 26.10) for the seed counts a study uses
        table = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}
        return table.get(df, 1.96)


def interval(values):
    """(n, mean, half width of the 95 % interval) of the finite values."""
    xs = [v for v in values if v is not None and math.isfinite(v)]
    n = len(xs)
    if n == 0:
        return 0, float("nan"), float("nan")
    mean = sum(xs) / n
    if n < 2:
        return n, mean, float("nan")
    s = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1))
    return n, mean, t_quantile_975(n - 1) * s / math.sqrt(n)


def crossing(t, s, level):
    for i in range(len(s)):
        if s[i] >= level:
            if i == 0:
                return t[0]
            return t[i - 1] + (level - s[i - 1]) * (t[i] - t[i - 1]) / (s[i] - s[i - 1])
    return None


def at(t, s, time, stopped):
    if not t or time > t[-1]:
        # A run that stopped at stop_fraction stays there; one whose duration ended has no value.
        return s[-1] if t and stopped else None
    for i in range(1, len(t)):
        if t[i] >= time:
            return s[i - 1] + (time - t[i - 1]) * (s[i] - s[i - 1]) / (t[i] - t[i - 1])
    return s[-1]


def read_run(path):
    t, s, result, straws = [], [], None, 0
    for line in path.read_text().splitlines():
        rec = json.loads(line)
        if rec["type"] == "sample":
            t.append(rec["t_s"]); s.append(rec["S"])
        elif rec["type"] == "straw_passed":
            straws += 1
        elif rec["type"] == "result":
            result = rec
    stopped = bool(result and result.get("reached_stop_fraction"))
    return {"t": t, "S": s, "result": result, "straws_passed": straws,
            "S1": at(t, s, 1.0, stopped), "S2": at(t, s, 2.0, stopped), "t50": crossing(t, s, 0.5), "t80": crossing(t, s, 0.8)}


def scenario(base, variant, seed, dt_s=None):
    doc = copy.deepcopy(base)
    doc.setdefault("crop", {}).update(variant.get("crop", {}))
    doc.setdefault("settings", {}).update(variant.get("settings", {}))
    doc["settings"]["seed"] = seed
    if dt_s is not None:
        doc["settings"]["dt_s"] = dt_s
    return doc


def run_one(runner, doc, out, checkpoint_interval_s=300):
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        return out
    spec = out.with_suffix(".scenario.json")
    spec.write_text(json.dumps(doc, indent=1))
    env = dict(os.environ, OMP_WAIT_POLICY="passive")
    part = out.with_suffix(".part")  # renamed when complete, so a run cut short is never read as done
    # An interrupted run goes on from its checkpoint (the same bits as an uninterrupted one).
    ckpt = out.with_suffix(".ckpt")
    resume = ["--resume", str(ckpt)] if ckpt.exists() else []
    subprocess.run(["nice", "-n", "10", str(runner), str(spec), "-q", "-o", str(part), "--checkpoint", str(ckpt),
                    "--checkpoint-interval", str(checkpoint_interval_s)] + resume,
                   check=True, env=env)
    part.replace(out)
    return out


def slug(name):
    return "".join(c if c.isalnum() else "_" for c in name)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--study", default=str(ROOT / "studies/convergence.json"))
    ap.add_argument("--runner", default=str(ROOT / "build/release/runner/winnow-run"))
    ap.add_argument("--results", default=None, help="folder for the runs (default studies/results/<study name>)")
    ap.add_argument("--short", action="store_true", help="the study's short set (CI-sized seeds and variants)")
    ap.add_argument("--only", action="append", default=[], help="run only this variant (repeatable)")
    ap.add_argument("--seeds", type=int, nargs="*", help="override the seeds")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="runs at once (each one thread)")
    ap.add_argument("--checkpoint-interval", type=float, default=300, help="wall seconds between a run's checkpoints")
    args = ap.parse_args()

    study = json.loads(Path(args.study).read_text())
    base = json.loads((ROOT / study["base"]).read_text())
    variants = study["variants"]
    seeds = study["seeds"]
    if args.short:
        seeds = study["short"]["seeds"]
        variants = [v for v in variants if v["name"] in study["short"]["variants"]]
    if args.only:
        variants = [v for v in variants if v["name"] in args.only]
    if args.seeds:
        seeds = args.seeds
    results = Path(args.results) if args.results else ROOT / "studies/results" / Path(args.study).stem

    # The dt variants scale the time step the reference run chose for the same seed.
    reference = next(v for v in study["variants"] if v["name"] == "reference")
    need_dt = any("dt_factor" in v for v in variants)

    def job(variant, seed):
        dt = None
        if "dt_factor" in variant:
            ref = read_run(run_one(args.runner, scenario(base, reference, seed),
                                   results / slug("reference") / f"seed{seed}.jsonl", args.checkpoint_interval))
            dt = variant["dt_factor"] * ref["result"]["dt_s"]
        return run_one(args.runner, scenario(base, variant, seed, dt), results / slug(variant["name"]) / f"seed{seed}.jsonl", args.checkpoint_interval)

    order = sorted(((v, s) for v in variants for s in seeds), key=lambda vs: "dt_factor" in vs[0])
    if need_dt:  # the references first, so a dt run never waits on one being written
        with ThreadPoolExecutor(args.jobs) as pool:
            list(pool.map(lambda s: job(reference, s), seeds))
    with ThreadPoolExecutor(args.jobs) as pool:
        list(pool.map(lambda vs: job(*vs), order))

    rows = []
    curves = {}
    for v in variants:
        runs = [read_run(results / slug(v["name"]) / f"seed{s}.jsonl") for s in seeds]
        curves[v["name"]] = runs
        row = {"variant": v["name"], "seeds": len(runs)}
        for key in ("S1", "S2", "t50", "t80", "straws_passed"):
            row[key] = interval([r[key] for r in runs])
        row["dt_s"] = runs[0]["result"]["dt_s"]
        # steps / steps_per_s: the whole run's wall time at its (last process's) rate, so resumed runs count in full
        row["wall_s"] = sum(r["result"]["steps"] / r["result"]["steps_per_s"] for r in runs) / len(runs)
        rows.append(row)

    def cell(x, digits=3):
        n, mean, hw = x
        if n == 0:
            return "–"
        text = f"{mean:.{digits}g}" + (f" ± {hw:.2g}" if math.isfinite(hw) else "")
        return text + (f" ({n}/{len(seeds)})" if n < len(seeds) else "")

    lines = [f"seeds {seeds}; mean ± 95 % interval over the seeds (Student t); "
             "(k/n): only k of the n seeds reached that level", "",
             "| variant | S(1 s) | S(2 s) | t_0.5 [s] | t_0.8 [s] | straws passed | dt [µs] | wall per run [s] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['variant']} | {cell(r['S1'])} | {cell(r['S2'])} | {cell(r['t50'])} | {cell(r['t80'])} | "
                     f"{cell(r['straws_passed'], 2)} | {r['dt_s'] * 1e6:.3g} | {r['wall_s']:.0f} |")
    text = "\n".join(lines) + "\n"
    results.mkdir(parents=True, exist_ok=True)
    (results / "results.md").write_text(text)
    print(text)

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for name, runs in curves.items():
            n = min(len(r["t"]) for r in runs)
            t = runs[0]["t"][:n]
            mean = [sum(r["S"][i] for r in runs) / len(runs) for i in range(n)]
            ax.plot(t, mean, label=name)
        ax.set_xlabel("t after release [s]")
        ax.set_ylabel("separated fraction S (seed mean)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(results / "curves.png", dpi=120)
    except ImportError:
        print("matplotlib missing (apt-get install python3-matplotlib): no figure", file=sys.stderr)


if __name__ == "__main__":
    main()
