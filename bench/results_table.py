#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Markdown tables from winnow-bench --json files and side-by-side.sh logs (for bench/RESULTS.md).

usage: results_table.py [--anchors LOG ...] JSON [JSON ...]
"""
import json, re, sys

def si(v):
    return f"{v / 1e6:.2f} M" if v >= 1e6 else f"{v / 1e3:.0f} k"

def anchors(paths):
    rows = []
    for path in paths:
        before = None
        for line in open(path):
            m = re.search(r"== anchor (.*?)\s+\[before: .*load average: ([0-9.]+), ([0-9.]+), ([0-9.]+)\]", line)
            if m:
                name, before = m.group(1), m.group(2)
                continue
            m = re.match(r"liggghts N=(\d+) threads=(\d+) steps=\d+ wall_s=([0-9.]+) particle_steps_per_s_per_core=([0-9.e+]+) mean_z_m=([0-9.]+)", line)
            if m:
                rows.append(dict(code="LIGGGHTS 3.8", n=m.group(1), t=m.group(2), wall=float(m.group(3)),
                                 per_core=float(m.group(4)), z=m.group(5), load=before, log=path))
            m = re.match(r"RESULT code=yade-fibres .*threads=(\d+) steps=(\d+) wall=([0-9.]+) .*element_steps_per_s=([0-9.e+]+)", line)
            if m:
                rows.append(dict(code="Yade fibres", n="7000 el.", t=m.group(1), wall=float(m.group(3)),
                                 per_core=float(m.group(4)) / int(m.group(1)), z="-", load=before, log=path))
            m = re.match(r"\s+\[cpu: user_s=([0-9.]+) sys_s=([0-9.]+) wall_s=([0-9.]+)\]", line)
            if m and rows:
                rows[-1]["cpu"] = float(m.group(1)) + float(m.group(2))
    print("| code | N | workers | wall s (timed) | particle-steps/s/core | mean z m | load (1 min) | process CPU s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['code']} | {r['n']} | {r['t']} | {r['wall']:.2f} | {si(r['per_core'])} | {r['z']} | {r['load']} | {r.get('cpu', float('nan')):.1f} |")

def cases(paths):
    print("| wl | case | thr | bodies | elements | steps | wall s | body-steps/s/core | element-steps/s/core | body-steps/CPU-s | mean z m | Δz vs LIGGGHTS mm | mem B/body | peak RSS B/body | load (1/5/15 min) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for path in paths:
        d = json.load(open(path))
        for c in d["cases"]:
            if "error" in c:
                print(f"| {c['workload']} | {c['case']} | {c['threads']} | FAILED: {c['error']} |")
                continue
            dz = f"{1e3 * c['mean_dz_vs_liggghts_m']:+.3f} (max {1e3 * c['max_abs_dz_vs_liggghts_m']:.3f})" if "mean_dz_vs_liggghts_m" in c else "-"
            print(f"| {c['workload']} | {c['case']} | {c['threads']} | {c['bodies']} | {c['elements']} | {c['timed_steps']} | "
                  f"{c['wall_s']:.1f} | {si(c['body_steps_per_s_per_core'])} | {si(c['element_steps_per_s_per_core'])} | "
                  f"{si(c['body_steps_per_cpu_s'])} | {c['mean_z_m']:.5f} | {dz} | {c['memory_bytes_per_body']:.0f} | "
                  f"{c['peak_rss_bytes_per_body']:.0f} | {c['load_average']} |")

if __name__ == "__main__":
    args = sys.argv[1:]
    logs = []
    while args and args[0] == "--anchors":
        logs.append(args[1])
        args = args[2:]
    if logs:
        anchors(logs)
        print()
    if args:
        cases(args)
