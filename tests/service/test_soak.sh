#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Soak (issue 10): a sweep of WINNOW_SOAK_JOBS tiny jobs (20) while a server is SIGKILLed at
# WINNOW_SOAK_KILLS random moments (20; the nightly mode sets 100) and restarted at once. With
# SOAK_SERVERS=2 (test_soak_two.sh) two servers share the sweep and the victim of each kill is
# drawn at random. The moments come from a seeded generator (WINNOW_SOAK_SEED, default: the
# clock; printed, so a failure can be replayed). Afterwards every job is done exactly once:
# one done row in all journals and one archive, readable, where that row says; each server's
# journal and archive folder agree; every job had exactly one final status on the bus (one state
# by one server, however often it was republished) and the bus says done by the archive's server.
source "$(dirname "$0")/common.sh"
trap 'echo "FAIL: test_soak.sh line $LINENO exited $? (seed ${seed:-?})" >&2' ERR   # set -e never exits silently
short_lease
n_servers=${SOAK_SERVERS:-1}
kills=${WINNOW_SOAK_KILLS:-20}
jobs=${WINNOW_SOAK_JOBS:-20}
seed=${WINNOW_SOAK_SEED:-$(date +%s)}
((jobs >= 20)) || fail "WINNOW_SOAK_JOBS=$jobs: a soak sweep has at least 20 jobs"
note "soak: seed $seed, $kills kills, $jobs jobs, $n_servers server(s) (replay: WINNOW_SOAK_SEED=$seed)"
t_start=$SECONDS
# Every kill during a run counts as a crash of that run (README "max_attempts"): the soak kills at
# random, not because the job is too large, so the limit is set out of its reach.
echo '{"max_attempts": 1000}' >"$work/config.json"
names=(); declare -A pid
for i in $(seq "$n_servers"); do names+=("s$i"); done
start() { start_server "$1" --workers 1 -c "$work/config.json"; pid[$1]=$server_pid; }
for s in "${names[@]}"; do start "$s"; done
for s in "${names[@]}"; do wait_log "$work/$s/winnowd.log" "] active$" 1 20; done
((n_servers == 1)) || wait_peers "${names[@]}"
# The sweep: a Latin hypercube over the straw length on the tiny job, shortened (0.1 s of
# simulated time in all, about 0.8 s of wall time per job) so that kills land in every phase.
python3 - "$tiny" "$jobs" "$seed" >"$work/sweep-in.json" <<'PY'
import json, sys
base = json.load(open(sys.argv[1]))
base["settings"].update(settle_s=0.01, agitation_s=0.01, duration_s=0.08)
print(json.dumps({"design": {"kind": "latin_hypercube", "run_count": int(sys.argv[2]), "base_seed": int(sys.argv[3]) % 100000,
                             "factors": [{"name": "straw_length_m", "low": 0.05, "high": 0.08}]},
                  "base": base}))
PY
"$PROBE" finals "$domain" "$work/stop" >"$work/finals.json" &
probe=$!
servers+=("$probe")
client --timeout 30 sweep "$work/sweep-in.json" -o "$work/sweep.json" >"$work/table.txt" 2>"$work/sweep.err" &
sweeper=$!
servers+=("$sweeper")
# The kill schedule: each server lives a uniform 0.2–2.6 s after its (re)start, so kills fall in
# the start-up (identity check, recovery), the election, a run and the archive write alike.
read -r -a plan <<<"$(python3 -c "
import random, sys
r = random.Random($seed)
print(' '.join(f'{r.uniform(0.2, 2.6):.2f}:{r.randrange($n_servers) + 1}' for _ in range($kills)))")"
during=0
for k in "${!plan[@]}"; do
  delay=${plan[$k]%%:*}; victim=s${plan[$k]##*:}
  sleep "$delay"
  kill -0 "$sweeper" 2>/dev/null && during=$((during + 1))
  kill -KILL "${pid[$victim]}" 2>/dev/null || fail "kill $((k + 1)): $victim was not running"
  wait "${pid[$victim]}" 2>/dev/null || true
  start "$victim"
done
note "soak: $kills kills done ($during while the sweep ran) after $((SECONDS - t_start)) s"
timeout_s=$((60 + jobs * 2))   # the tail: every job left runs once, about 1 s each
for ((t = 0; t < timeout_s * 10; t++)); do kill -0 "$sweeper" 2>/dev/null || break; sleep 0.1; done
kill -0 "$sweeper" 2>/dev/null && fail "the sweep did not finish within ${timeout_s} s after the last kill: $(tail -3 "$work/sweep.err")"
wait "$sweeper" || fail "sweep exit $?: $(tail -5 "$work/sweep.err")"
sleep 1   # the last final statuses reach the probe
touch "$work/stop"; wait "$probe" || fail "probe finals exit $?"
ids=$(jq -r '.runs[].job_id' "$work/sweep.json")
[[ $(wc -w <<<"$ids") == "$jobs" ]] || fail "the sweep file holds $(wc -w <<<"$ids") runs, expected $jobs"
# shellcheck disable=SC2086  # one argument per id
client_status=$(client --timeout 10 status $ids --json 2>/dev/null || true)
stop_all   # SIGTERM: the journals are quiet when read
lost=0; duplicates=0
for id in $ids; do
  state=$(jq -r --arg id "$id" '.runs[] | select(.job_id == $id) | .state' "$work/sweep.json")
  [[ $state == done ]] || { lost=$((lost + 1)); note "job $id: sweep says $state"; continue; }
  holders=(); done_rows=0
  for s in "${names[@]}"; do
    [[ -f $work/$s/$id.h5 ]] && holders+=("$s")
    done_rows=$((done_rows + $(sqlite3 "$work/$s/journal.sqlite" "select count(*) from jobs where job_id='$id' and state='done'")))
  done
  ((${#holders[@]} == 1 && done_rows == 1)) || { duplicates=$((duplicates + 1)); note "job $id: archives in [${holders[*]}], $done_rows done rows"; continue; }
  h=${holders[0]}
  path=$(sqlite3 "$work/$h/journal.sqlite" "select archive_path from jobs where job_id='$id' and state='done'")
  [[ $path -ef $work/$h/$id.h5 ]] || fail "job $id: $h's journal says done at '$path', its archive is $work/$h/$id.h5"
  "$PROBE" archive-json "$work/$h/$id.h5" >"$work/archive.json" || fail "job $id: the archive of $h is not readable"
  finals=$(jq -c --arg id "$id" '.[$id] // []' "$work/finals.json")
  [[ $finals == "[\"done@$h\"]" ]] || fail "job $id: final statuses seen $finals, expected exactly [\"done@$h\"]"
  said=$(jq -r --arg id "$id" 'select(.job_id == $id) | .state + "@" + .server_id' <<<"$client_status")
  [[ $said == "done@$h" ]] || fail "job $id: the bus says '$said', expected done@$h"
done
# Journal and archive agree: every archive has its done row, every done row its archive, no
# half-written file is left.
for s in "${names[@]}"; do
  archived=$(find "$work/$s" -maxdepth 1 -name '*.h5' -printf '%f\n' | sed 's/\.h5$//' | sort | tr '\n' ' ')
  journalled=$(sqlite3 "$work/$s/journal.sqlite" "select job_id from jobs where state='done' order by job_id" | sort | tr '\n' ' ')
  [[ $archived == "$journalled" ]] || fail "$s: archives [$archived] but done rows [$journalled]"
  [[ -z $(ls -a "$work/$s" | grep '\.tmp$') ]] || fail "$s: a temporary archive is left"
done
restarts=$(cat "$work"/s*/winnowd.log | grep -c "\] active$")
note "soak result: seed $seed, kills $kills ($during during the sweep), restarts to active $((restarts - n_servers)), jobs $jobs, duplicates $duplicates, lost $lost, wall $((SECONDS - t_start)) s"
((lost == 0 && duplicates == 0)) || fail "lost $lost, duplicates $duplicates (seed $seed)"
