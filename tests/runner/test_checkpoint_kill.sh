#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# winnow-run --checkpoint / --resume: a run SIGKILLed at random moments three times and resumed
# each time from its newest checkpoint ends with output equal to the uninterrupted run's, line for
# line and bit for bit (the JSON numbers are printed exactly; only wall_s and steps_per_s may
# differ, and resumed_at_step is the step of the last resume, 0 for the straight run); every resume starts later than the one before; a cut checkpoint and a checkpoint of
# another scenario are refused (exit 2) with the reason. The scenario is the small preset's crop
# and box with a thin bed and short phases (about 6 s a run; killed at a random moment after its first checkpoint).
set -euo pipefail
run=${WINNOW_RUN:?WINNOW_RUN is the winnow-run binary}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; [[ -f $work/log ]] && tail -20 "$work/log" >&2; exit 1; }
export OMP_WAIT_POLICY=passive
scenario() {  # seed
  cat <<JSON
{"preset": "small",
 "settings": {"fill_method": "layers", "straw_area_density_kg_per_m2": 0.15, "grain_area_density_kg_per_m2": 0.6,
              "box_height_m": 0.12, "settle_s": 0.06, "agitation_s": 0.15, "agitation_ramp_periods": 0.5,
              "duration_s": 1.0, "seed": $1, "threads": 1}}
JSON
}
scenario 1 >"$work/scenario.json"
scenario 2 >"$work/other.json"
"$run" -q "$work/scenario.json" -o "$work/straight.jsonl"

ck=$work/run.ckpt
args=("$work/scenario.json" -o "$work/resumed.jsonl" --checkpoint "$ck" --checkpoint-interval 0.2)
kills=0 last_step=0
for attempt in 1 2 3 4 5 6 7 8; do
  resume=()
  if [[ -f $ck ]]; then
    resume=(--resume "$ck")
  fi
  touch "$work/started"
  "$run" "${args[@]}" "${resume[@]}" 2>>"$work/log" &
  pid=$!
  if ((kills < 3)); then
    # A checkpoint of this run first (on a loaded machine one may take longer than the sleep), so
    # that the next resume must start later than this one; then a random moment.
    for _ in $(seq 200); do [[ $ck -nt $work/started || -f $work/resumed.jsonl ]] && break; sleep 0.05; done
    sleep "0.$((RANDOM % 6))"
    if kill -KILL "$pid" 2>/dev/null; then
      kills=$((kills + 1))
      echo "killed attempt $attempt" >>"$work/log"
    fi
  fi
  wait "$pid" || true
  if [[ ${#resume[@]} -gt 0 ]]; then
    step=$(grep -o "resuming from .*step [0-9]*" "$work/log" | tail -1 | grep -o "[0-9]*$")
    ((step > last_step)) || fail "attempt $attempt resumed at step $step, not after step $last_step"
    last_step=$step
  fi
  [[ -f $work/resumed.jsonl ]] && break
done
((kills == 3)) || fail "$kills kills, expected 3 (the run ended too early)"
[[ -f $work/resumed.jsonl ]] || fail "the resumed run did not end"
[[ ! -e $ck && ! -e $ck.tmp ]] || fail "the checkpoint is left after the run ended"
python3 - "$work/straight.jsonl" "$work/resumed.jsonl" "$last_step" <<'PY' || fail "the resumed output differs"
import json, sys
a = open(sys.argv[1]).read().splitlines()
b = open(sys.argv[2]).read().splitlines()
assert len(a) == len(b), f"{len(a)} and {len(b)} lines"
straight, resumed = json.loads(a[-1]), json.loads(b[-1])
assert straight["resumed_at_step"] == 0, straight["resumed_at_step"]
assert resumed["resumed_at_step"] == int(sys.argv[3]), f"resumed_at_step {resumed['resumed_at_step']}, last resume at {sys.argv[3]}"
for i, (x, y) in enumerate(zip(a, b)):
    if x == y:
        continue
    jx, jy = json.loads(x), json.loads(y)
    for k in ("wall_s", "steps_per_s", "resumed_at_step"):
        jx.pop(k, None), jy.pop(k, None)
    assert jx == jy, f"line {i + 1}: {x} != {y}"
    # the numbers as text: the same digits (JSON prints doubles exactly)
    assert json.dumps(jx, sort_keys=True) == json.dumps(jy, sort_keys=True), f"line {i + 1}"
print(f"{len(a)} lines equal")
PY

# A cut checkpoint and one of another scenario are refused, naming why.
"$run" "$work/scenario.json" -o "$work/x.jsonl" --checkpoint "$ck" --checkpoint-interval 0.2 2>>"$work/log" &
pid=$!
for _ in $(seq 50); do [[ -f $ck ]] && break; sleep 0.1; done
kill -KILL "$pid"; wait "$pid" 2>/dev/null || true
[[ -f $ck ]] || fail "no checkpoint written in 5 s"
set +e
"$run" -q "$work/other.json" -o "$work/x.jsonl" --resume "$ck" 2>"$work/other.txt"; code=$?
head -c $(($(stat -c %s "$ck") / 2)) "$ck" >"$work/cut.ckpt"
"$run" -q "$work/scenario.json" -o "$work/x.jsonl" --resume "$work/cut.ckpt" 2>"$work/cut.txt"; cut_code=$?
set -e
((code == 2)) || fail "a checkpoint of another scenario: exit $code"
grep -q "is refused: the checkpoint is of another experiment: settings.seed is 1 in the checkpoint, 2 in this one" "$work/other.txt" ||
  fail "other scenario: $(cat "$work/other.txt")"
((cut_code == 2)) || fail "a cut checkpoint: exit $cut_code"
grep -q "is refused: .*fails its seal" "$work/cut.txt" || fail "cut checkpoint: $(cat "$work/cut.txt")"
echo "ok: killed $kills times, resumed up to step $last_step, output equal; refusals: $(cat "$work/cut.txt")"
