#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Where the straw that fell through the grating left the box: the distance of each passed
straw's centre of mass (its `straw_passed` line, box frame) to the nearest side wall, against
what straws leaving anywhere on the floor alike would give (the share of the floor within w of a
side, 1 − (Lx − 2w)(Ly − 2w)/(Lx Ly)). With periodic sides the positions are wrapped into the box
first and "the side" is only the edge of the periodic cell: the control, where no wall is.

Each run is a winnow-run JSON lines file; its box (settings.box_length_x_m, box_length_y_m,
lateral) is read from the scenario convergence.py keeps beside it (seedN.scenario.json), or given
with --box (metres, x and y) and --periodic for files without one (examples/curves/).

  studies/straw_at_walls.py studies/results/convergence/reference-6ce6074
  studies/straw_at_walls.py --box 0.3 0.3 examples/curves/default-seed1-2026-12-25.jsonl
"""
import argparse
import json
import statistics
import sys
from pathlib import Path

BANDS_M = [0.005, 0.01, 0.02, 0.05]


def box_of(run, given, periodic):
    scenario = run.with_name(run.stem + ".scenario.json")
    if scenario.exists():
        s = json.loads(scenario.read_text()).get("settings", {})
        if "box_length_x_m" in s and "box_length_y_m" in s:
            return s["box_length_x_m"], s["box_length_y_m"], s.get("lateral", "walls") == "periodic"
    if given is None:
        sys.exit(f"straw_at_walls.py: {run} has no {scenario.name} beside it: give --box LX LY")
    return given[0], given[1], periodic


def distances(run, lx, ly, periodic):
    out = []
    for line in run.read_text().splitlines():
        d = json.loads(line)
        if d.get("type") != "straw_passed":
            continue
        x, y = d["position_m"][0], d["position_m"][1]
        if periodic:
            x, y = x % lx, y % ly
        out.append(min(x, lx - x, y, ly - y))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="JSON lines files, or folders of seed*.jsonl (taken together)")
    ap.add_argument("--box", nargs=2, type=float, metavar=("LX", "LY"), help="box footprint [m] of runs without a scenario")
    ap.add_argument("--periodic", action="store_true", help="those runs had periodic sides")
    args = ap.parse_args()
    files = []
    for r in map(Path, args.runs):
        files += sorted(r.glob("seed*.jsonl")) if r.is_dir() else [r]
    d, boxes = [], set()
    for f in files:
        lx, ly, periodic = box_of(f, args.box, args.periodic)
        boxes.add((lx, ly, periodic))
        d += distances(f, lx, ly, periodic)
    if len(boxes) != 1:
        sys.exit(f"straw_at_walls.py: the runs are of {len(boxes)} boxes: give one box's runs at a time")
    (lx, ly, periodic), = boxes
    kind = "periodic sides (no wall: the cell's edge)" if periodic else "side walls"
    print(f"{len(files)} runs, box {lx} × {ly} m, {kind}: {len(d)} straws passed")
    if not d:
        return
    print(f"median distance to the nearest side {1000 * statistics.median(d):.1f} mm")
    print("| within | of the straws passed | of the floor |")
    print("|---:|---:|---:|")
    for w in BANDS_M:
        share = sum(1 for x in d if x < w) / len(d)
        floor = 1 - (lx - 2 * w) * (ly - 2 * w) / (lx * ly)
        print(f"| {1000 * w:g} mm | {share:.2f} | {floor:.2f} |")


if __name__ == "__main__":
    main()
