#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Each variant of the convergence study against its reference, over every stored seed of each:
the difference of the seed means (variant − reference) of S(1 s), S(2 s), t_0.5, t_0.8 and the
straws passed, with the 95 % Welch interval (unequal variances, Welch–Satterthwaite degrees of
freedom) and its two-sided p. The runs are those convergence.py keeps (one JSON lines file per
seed); t_0.5 and t_0.8 count only the seeds that reached the level.

  studies/compare_to_reference.py dt_x1_2 segments_4 E_5e7 E_2_5e8 fill_layers
"""
import argparse
import math
import sys
from pathlib import Path

from scipy import stats

sys.path.insert(0, str(Path(__file__).resolve().parent))
import convergence  # noqa: E402  (read_run: the figures of one run)

FIGURES = ["S1", "S2", "t50", "t80", "straws_passed"]


def runs(folder):
    return [convergence.read_run(p) for p in sorted(folder.glob("seed*.jsonl"))]


def welch(a, b):
    """(mean b − mean a, half width of its 95 % interval, two-sided p)."""
    ma, mb = sum(a) / len(a), sum(b) / len(b)
    va = sum((x - ma) ** 2 for x in a) / (len(a) - 1)
    vb = sum((x - mb) ** 2 for x in b) / (len(b) - 1)
    se = math.sqrt(va / len(a) + vb / len(b))
    df = se ** 4 / ((va / len(a)) ** 2 / (len(a) - 1) + (vb / len(b)) ** 2 / (len(b) - 1))
    return mb - ma, stats.t.ppf(0.975, df) * se, 2 * stats.t.sf(abs(mb - ma) / se, df)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("variants", nargs="+", help="folders under --results (slugs: dt_x1_2, segments_4 ...)")
    ap.add_argument("--results", default=str(convergence.ROOT / "studies/results/convergence"))
    ap.add_argument("--reference", default="reference")
    args = ap.parse_args()
    root = Path(args.results)
    ref = runs(root / args.reference)
    print(f"against {args.reference} ({len(ref)} seeds)\n")
    print("| variant (seeds) | ΔS(1 s) | ΔS(2 s) | Δt_0.5 [s] | Δt_0.8 [s] | Δ straws passed |")
    print("|---|---|---|---|---|---|")
    for name in args.variants:
        var = runs(root / name)
        cells = [f"{name} ({len(var)})"]
        for key in FIGURES:
            a = [r[key] for r in ref if r[key] is not None]
            b = [r[key] for r in var if r[key] is not None]
            if len(a) < 2 or len(b) < 2:
                cells.append("n/a (under 2 seeds)")
                continue
            d, h, p = welch(a, b)
            cells.append(f"{d:+.3g} ± {h:.2g} (p {p:.2f})")
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
