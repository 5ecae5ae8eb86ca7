#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The anchors and winnow-bench, side by side in one session on one machine, each figure with the
# machine's load at the time (uptime). Output: a log under $OUT (default /tmp/winnow-bench).
#
#   bench/side-by-side.sh [BUILD_DIR] [-- winnow-bench options]
#
# Order: anchors (LIGGGHTS 5000/1, 20000/1, 20000/2, Yade fibres -j1), winnow-bench, the anchors
# again, so a drift in the machine's load shows up as a difference between the two anchor passes.
# Needs: apt-get install -y liggghts yade ; a Release build of winnow-bench.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build/bench}; shift || true
[[ ${1:-} == -- ]] && shift
anchor=${WINNOW_ANCHOR_SCRIPT:-$root/../shared/bench/run-anchor.sh}
out=${OUT:-/tmp/winnow-bench}
mkdir -p "$out"
log=$out/side-by-side-$(date +%Y%m%d-%H%M%S).log

anchors() {
  for a in "liggghts 5000 1" "liggghts 20000 1" "liggghts 20000 2" "yade-fibres 1"; do
    echo "== anchor $a   [before: $(uptime)]"
    # CPU seconds of the whole anchor process (and its MPI ranks), next to its own wall figure
    /usr/bin/time -f "   [cpu: user_s=%U sys_s=%S wall_s=%e]" "$anchor" $a
    echo "   [after: $(uptime)]"
  done
}

{
  echo "# side-by-side $(date -Is) on $(hostname), $(nproc) CPUs"
  anchors
  echo "== winnow-bench $*   [before: $(uptime)]"
  "$build/bench/winnow-bench" --json "$out/winnow-bench.json" "$@" || echo "winnow-bench exited with $?"
  echo "   [after: $(uptime)]"
  anchors
} 2>&1 | tee "$log"
echo "log: $log"
