#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Side-by-side table of the cross-check runs (run.sh's output folder).

    python3 compare.py RESULTS_DIR [> table.md]

Reads RESULTS_DIR/yade/n{STRAWS}_s{SEED}.csv (+ .json, .straw.csv) and
RESULTS_DIR/winnow/n{STRAWS}_s{SEED}.jsonl, and writes a markdown table: per code and straw
density the seed mean of S(1 s), S(2 s) and t_0.5 with a 95 % interval (Student t over the seeds:
mean +- t_{0.975, n-1} s / sqrt(n)), the straws that passed the grating (per run), the bed height
at release, and the winnow/Yade ratio of the means with the targets of issue 9 (means within
25 %, same ordering over the densities, winnow's straw passage within Yade's seed range).
t_0.5 is read off the raw curve (first sample with S >= 0.5, linear between samples); a run
that never reaches 0.5 counts as > its duration and makes the interval open.
Where RESULTS_DIR/winnow-restitution/ exists (run.sh with MODEL=restitution), a second table sets
the dissipation models side by side per density: Yade and winnow with local damping, winnow with
its default restitution model, and the ratio restitution / local of winnow's seed means. Where
RESULTS_DIR/winnow-round-bars/ exists (run.sh with BARS=round), a third sets Yade beside winnow
with square and with round bars, and the ratio winnow round / Yade.
"""
import csv
import glob
import json
import math
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402  (the scene's dissipation parameters, for the labels)

# Student t quantile t_{0.975, dof}, dof = 1..10 (the seeds are few)
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228}


def at(curve, t):
    """S at time t (linear between samples; the last value past the end)."""
    for (t0, s0), (t1, s1) in zip(curve, curve[1:]):
        if t0 <= t <= t1:
            return s0 + (s1 - s0) * (t - t0) / (t1 - t0) if t1 > t0 else s1
    return curve[-1][1]


def crossing(curve, level):
    for (t0, s0), (t1, s1) in zip(curve, curve[1:]):
        if s1 >= level > s0:
            return t0 + (t1 - t0) * (level - s0) / (s1 - s0)
    return None


def read_yade(path):
    with open(path) as f:
        curve = [(float(r['t_s']), float(r['S'])) for r in csv.DictReader(f)]
    base = path[:-4]
    info = json.load(open(base + '.json')) if os.path.exists(base + '.json') else {}
    passed = 0
    if os.path.exists(base + '.straw.csv'):
        with open(base + '.straw.csv') as f:
            passed = sum(1 for _ in csv.DictReader(f))
    return curve, passed, info.get('bed_height_m'), info


def read_winnow(path):
    curve, passed, info = [], 0, {}
    for line in open(path):
        d = json.loads(line)
        if d['type'] == 'sample':
            curve.append((d['t_s'], d['S']))
        elif d['type'] == 'straw_passed':
            passed += 1
        elif d['type'] == 'result':
            info = d
    return curve, passed, info.get('bed_height_m'), info


def runs(folder, code):
    """{(straws, seed): run} of one code's folder (yade, winnow or winnow-restitution)."""
    out = {}
    pattern = os.path.join(folder, code, 'n*_s*.csv' if code == 'yade' else 'n*_s*.jsonl')
    for path in sorted(glob.glob(pattern)):
        m = re.search(r'n(\d+)_s(\d+)\.(csv|jsonl)$', path)
        if not m or path.endswith('.straw.csv'):
            continue
        try:
            out[(int(m.group(1)), int(m.group(2)))] = (read_yade if code == 'yade' else read_winnow)(path)
        except (OSError, ValueError, KeyError) as e:
            print('compare.py: skipped %s (%s)' % (path, e), file=sys.stderr)
    return out


def stats(values):
    """(mean, half-width of the 95 % interval, n); None values (never reached) -> mean None."""
    n = len(values)
    if n == 0 or any(v is None for v in values):
        return None, None, n
    mean = statistics.mean(values)
    half = T975.get(n - 1, 1.96) * statistics.stdev(values) / math.sqrt(n) if n > 1 else float('nan')
    return mean, half, n


def fmt(mean, half, digits=3):
    if mean is None:
        return 'n/r'
    return ('%.*f ± %.*f' % (digits, mean, digits, half)) if half == half else '%.*f' % (digits, mean)


def summarize(rs):
    """S(1 s), S(2 s), t_0.5 as stats(), and the straws passed per run, of one code's runs."""
    return (stats([at(c, 1.0) for c, _, _, _ in rs]), stats([at(c, 2.0) for c, _, _, _ in rs]),
            stats([crossing(c, 0.5) for c, _, _, _ in rs]), [p for _, p, _, _ in rs])


def side_by_side(data, densities, label, heading, ratio):
    """Runs of several folders (label: folder -> row label) per density, and the ratio of two of
    them (ratio: (numerator folder, denominator folder, column heading)) of the seed means."""
    print('| straws | code, %s | seeds | S(1 s) | S(2 s) | t_0.5 [s] | straws passed (per seed) |' % heading)
    print('|---:|---|---:|---|---|---|---|')
    ratios = []
    for n in densities:
        got = {}
        for code in label:
            rs = [v for (nn, _), v in sorted(data.get(code, {}).items()) if nn == n]
            if rs:
                got[code] = summarize(rs)
                s1, s2, t5, passed = got[code]
                print('| %d | %s | %d | %s | %s | %s | %s |' % (
                    n, label[code], len(rs), fmt(*s1[:2]), fmt(*s2[:2]), fmt(*t5[:2], digits=2),
                    ', '.join(str(p) for p in passed)))
        top, bottom, _ = ratio
        if top in got and bottom in got:
            parts = []
            for k, name in enumerate(('S(1 s)', 'S(2 s)', 't_0.5')):
                e, l = got[top][k][0], got[bottom][k][0]
                parts.append('%s %s' % (name, '%.2f' % (e / l) if e and l else 'n/a'))
            ratios.append('| %d | %s |' % (n, ' · '.join(parts)))
    print()
    print('Seed means ± 95 % interval (Student t over the seeds).')
    print()
    print('| straws | %s (seed means) |' % ratio[2])
    print('|---:|---|')
    print('\n'.join(ratios))


def main():
    if len(sys.argv) != 2:
        sys.exit('usage: compare.py RESULTS_DIR')
    folder = sys.argv[1]
    data = {code: runs(folder, code) for code in ('yade', 'winnow', 'winnow-restitution', 'winnow-round-bars')}
    densities = sorted({n for code in data for (n, _) in data[code]})
    rows, summary = [], {}
    for n in densities:
        for code in ('yade', 'winnow'):
            rs = [v for (nn, _), v in sorted(data[code].items()) if nn == n]
            if not rs:
                continue
            s1, s2, t5, passed = summarize(rs)
            beds = [b for _, _, b, _ in rs if b is not None]
            summary[(code, n)] = (s1, s2, t5, passed)
            rows.append('| %d | %s | %d | %s | %s | %s | %s | %s |' % (
                n, code, len(rs), fmt(*s1[:2]), fmt(*s2[:2]), fmt(*t5[:2], digits=2),
                ', '.join(str(p) for p in passed), '%.1f' % (1000 * statistics.mean(beds)) if beds else '–'))
    print('| straws | code | seeds | S(1 s) | S(2 s) | t_0.5 [s] | straws passed (per seed) | bed height [mm] |')
    print('|---:|---|---:|---|---|---|---|---:|')
    print('\n'.join(rows))
    print()
    print('Seed means ± 95 % interval (Student t over the seeds). n/r: a seed did not reach S = 0.5.')
    print()
    # targets
    lines = []
    for n in densities:
        if ('yade', n) not in summary or ('winnow', n) not in summary:
            continue
        y, w = summary[('yade', n)], summary[('winnow', n)]
        parts = []
        for name, k in (('S(1 s)', 0), ('S(2 s)', 1), ('t_0.5', 2)):
            if y[k][0] and w[k][0]:
                r = w[k][0] / y[k][0]
                parts.append('%s %.2f%s' % (name, r, '' if abs(r - 1) <= 0.25 else ' (outside 25 %)'))
            else:
                parts.append('%s n/a' % name)
        lo, hi = min(y[3]), max(y[3])
        inside = all(lo <= p <= hi for p in w[3])
        parts.append('straw passed: winnow %s vs Yade range [%d, %d]%s' % (
            w[3], lo, hi, '' if inside else ' (outside)'))
        lines.append('| %d | %s |' % (n, ' · '.join(parts)))
    if lines:
        print('| straws | winnow / Yade (seed means) |')
        print('|---:|---|')
        print('\n'.join(lines))
        print()
        for k, name in ((0, 'S(1 s)'), (1, 'S(2 s)'), (2, 't_0.5')):
            order = {}
            for code in ('yade', 'winnow'):
                vals = [(summary[(code, n)][k][0], n) for n in densities if (code, n) in summary]
                order[code] = [n for v, n in sorted(vals, key=lambda x: (x[0] is None, x[0]))]
            print('Ordering of %s over straw counts (ascending): Yade %s, winnow %s: %s' % (
                name, order['yade'], order['winnow'], 'same' if order['yade'] == order['winnow'] else 'DIFFERENT'))
    if data['winnow-restitution']:
        print()
        print('**Dissipation models** (the winnow side under `MODEL=restitution`: no local damping, the')
        print("default crop's restitutions %s, straw damping ratio %g):" % (
            ', '.join('%s %g' % (k.replace('_', '–'), v) for k, v in scene.RESTITUTION.items()),
            scene.STRAW_DAMPING_RATIO))
        print()
        local = 'local λ = %g' % scene.LAMBDA
        side_by_side(data, densities, {'yade': 'Yade, ' + local, 'winnow': 'winnow, ' + local,
                                       'winnow-restitution': 'winnow, restitution (default)'},
                     'dissipation', ('winnow-restitution', 'winnow', 'winnow restitution / winnow local'))
    if data['winnow-round-bars']:
        print()
        print('**Bar shape** (the winnow side with `BARS=round`: round bars of the same diameter, as')
        print("Yade's, instead of square ones; local damping in both codes):")
        print()
        side_by_side(data, densities, {'yade': 'Yade, round bars', 'winnow': 'winnow, square bars',
                                       'winnow-round-bars': 'winnow, round bars'},
                     'bars', ('winnow-round-bars', 'yade', 'winnow round bars / Yade'))


if __name__ == '__main__':
    main()
