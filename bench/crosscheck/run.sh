#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Runs the cross-check of issue 9: both codes over scene.py's straw densities x seeds, one process
# at a time (nice -n 10, OMP_WAIT_POLICY=passive: the machine is shared), then compare.py.
#
#   bench/crosscheck/run.sh [winnow|yade|both] [RESULTS_DIR]
#
# RESULTS_DIR (default bench/crosscheck/results) gets yade/n{N}_s{SEED}.{csv,json,straw.csv,log},
# winnow/n{N}_s{SEED}.{json,jsonl} (winnow-restitution/ with MODEL=restitution) and table.md.
# A run whose output exists is skipped, so an interrupted sweep goes on where it stopped; delete a
# code's folder to redo it (after an engine change: `rm -r RESULTS_DIR/winnow && run.sh winnow`).
# Needs: winnow-run (WINNOW_RUN, default build/release/runner/winnow-run: cmake --build
# build/release --target winnow-run) and, for the Yade side, Debian's yade (apt-get install -y yade).
# Env: DENSITIES / SEEDS override scene.py's lists (e.g. SEEDS="1 2 3 4 5"); MODEL=restitution
# runs the winnow side under winnow's default dissipation model instead of the local damping the
# codes share (scene.py), into RESULTS_DIR/winnow-restitution/; BARS=round gives winnow round bars
# (Yade's shape; default square) into RESULTS_DIR/winnow-round-bars/; the CROSSCHECK_* variables of
# yade_separation.py reach the Yade runs (diagnostics, README).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
which=${1:-both}
out=${2:-$here/results}
mkdir -p "$out" && out=$(cd "$out" && pwd)   # absolute: the Yade runs work inside $out/yade
winnow_run=${WINNOW_RUN:-$root/build/release/runner/winnow-run}
densities=${DENSITIES:-$(python3 -c "import sys; sys.path.insert(0, '$here'); import scene; print(*scene.DENSITIES)")}
seeds=${SEEDS:-$(python3 -c "import sys; sys.path.insert(0, '$here'); import scene; print(*scene.SEEDS)")}
model=${MODEL:-local}
bars=${BARS:-square}
winnow_dir=$out/winnow$([[ $model == local ]] || echo "-$model")$([[ $bars == square ]] || echo "-$bars-bars")
export OMP_WAIT_POLICY=passive

run_winnow() {
  [[ -x $winnow_run ]] || { echo "run.sh: $winnow_run not found (build the winnow-run target)" >&2; exit 1; }
  mkdir -p "$winnow_dir"
  for n in $densities; do
    for s in $seeds; do
      local base=$winnow_dir/n${n}_s${s}
      [[ -s $base.jsonl ]] && { echo "winnow ($model) n=$n seed=$s: done already"; continue; }
      python3 "$here/scene.py" winnow "$n" "$s" "$model" "$bars" > "$base.json"
      echo "winnow ($model, $bars bars) n=$n seed=$s  [$(date +%T), load $(cut -d' ' -f1-3 /proc/loadavg)]"
      nice -n 10 "$winnow_run" -q -t 1 "$base.json" -o "$base.jsonl"
    done
  done
}

run_yade() {
  command -v yade > /dev/null || { echo "run.sh: yade not found (apt-get install -y yade)" >&2; exit 1; }
  mkdir -p "$out/yade"
  for n in $densities; do
    for s in $seeds; do
      local base=$out/yade/n${n}_s${s}
      [[ -s $base.json ]] && { echo "yade n=$n seed=$s: done already"; continue; }
      echo "yade n=$n seed=$s  [$(date +%T), load $(cut -d' ' -f1-3 /proc/loadavg)]"
      (cd "$out/yade" && nice -n 10 yade -j1 -n -x "$here/yade_separation.py" "$n" "$s" "$base.csv" > "$base.log" 2>&1) \
        || { echo "run.sh: yade n=$n seed=$s failed, see $base.log" >&2; tail -3 "$base.log" >&2; }
    done
  done
}

case $which in
  winnow) run_winnow ;;
  yade) run_yade ;;
  both) run_winnow; run_yade ;;
  *) echo "usage: run.sh [winnow|yade|both] [RESULTS_DIR]" >&2; exit 2 ;;
esac
python3 "$here/compare.py" "$out" | tee "$out/table.md"
