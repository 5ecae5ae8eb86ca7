#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The bus fuzzer (issue 10): servers share a domain; service_probe fuzz writes seeded raw
# samples on every topic (bus_fuzz.cpp lists the values). Asserted: both servers stay up, every
# request gets exactly one final state (ids with a final status = request ids; none with two
# different final states, none finished by both servers), and each server's peak RSS (VmHWM)
# stays under a stated bound. The servers' limits keep every valid job tiny, so the run is quick:
# max_bodies 2000 and max_steps 5000 (a job is at most 10⁷ body-steps, well under a second),
# max_simulated_s 0.5, max_snapshots 5, a short queue (max_queue 8: a flood is answered "queue
# is full" at once) and crop_set_wait_s 0.5. claim_settle_s stays at its default, 0.3 s. An
# election once assumed the other servers' bids arrived within it: with 0.1 s two servers on 2
# loaded cores (load 7) both rejected 18 of 5527 requests, each deciding alone 30 ms apart, and
# on CI (stop 21) with 0.3 s some were answered by both (the one count its summary did not print). Now it waits for every active peer's
# bid (work_sharing.cpp, word_wait; test lossy_election). $WINNOW_FUZZ_SAMPLES (default 10000) and
# $WINNOW_FUZZ_SEED (default 1) choose the run (the servers log at $WINNOW_FUZZ_LOG_LEVEL, default info): the nightly mode is e.g. WINNOW_FUZZ_SAMPLES=200000.
# $WINNOW_FUZZ_SERVERS (default 2) servers share the work: their verdicts on one request differ
# when a crop set reached only one of them, or their queues differ, and the election decides
# which verdict is the job's (claim_book.hpp, rejecting_load). With 1, every other property is
# checked the same way (forged claims and server infos included: a lone server shares work and
# reads them all).
source "$(dirname "$0")/common.sh"
samples=${WINNOW_FUZZ_SAMPLES:-10000}
seed=${WINNOW_FUZZ_SEED:-1}
nservers=${WINNOW_FUZZ_SERVERS:-2}
export WINNOW_FUZZ_SERVERS=$nservers  # the probe waits for this many
# The default leases, not short_lease: this test needs no quick takeover, and on 2 cores loaded
# by the flood (and ctest -j2) a 2 s lease can lapse while its server lives. A running job is
# then taken over and finished by both (README "Several servers", conflicts): 1 of 6 runs at a
# load of 6-8 did so.
cat >"$work/winnowd.json" <<JSON
{"max_bodies": 2000, "max_steps": 5000, "max_simulated_s": 0.5, "max_snapshots": 5,
 "max_queue": 8, "crop_set_wait_s": 0.5}
JSON
declare -A pid
names=()
for ((k = 1; k <= nservers; k++)); do
  LOG_LEVEL=${WINNOW_FUZZ_LOG_LEVEL:-info} start_server "s$k" --workers 1 --config "$work/winnowd.json"; pid[s$k]=$server_pid; names+=("s$k")
done
client --timeout 20 list >/dev/null || fail "servers not up"
sleep 1  # both see each other (work sharing elects one owner per job)
rc=0
"$PROBE" fuzz "$domain" "$samples" "$seed" >"$work/fuzz.json" || rc=$?
# Every count the probe's verdict rests on (ok in bus_fuzz.cpp), so that a failure says which.
jq -c '{sent, write_errors, requests, request_ids, ids_with_final_status, ids_with_two_final_states,
        ids_finished_by_two_servers, ids_answered_by_two_servers, answered_by_two, final_states, missing, conflicts,
        write_s, total_s}' "$work/fuzz.json" >&2 || cat "$work/fuzz.json" >&2
if ((rc != 0)); then
  # What each server did with the requests that got no final state (info level: accepted,
  # running, elected), and what they asked (the probe's missing_requests: replay one with
  # winnow-run on its crop and settings).
  jq -r '.missing[] | fromjson' "$work/fuzz.json" 2>/dev/null | head -5 | while IFS= read -r id; do
    for s in "${names[@]}"; do grep -aF -- "job $id" "$work/$s/winnowd.log" | head -8 | sed "s/^/$s: /" >&2; done
  done
  jq -c '.missing_requests[:3][]' "$work/fuzz.json" >&2 || true
fi
for s in "${names[@]}"; do kill -0 "${pid[$s]}" 2>/dev/null || fail "server $s died during the fuzz"; done
((rc == 0)) || fail "fuzz: not every request got exactly one final state (probe exit $rc)"
# Peak RSS bound: a server holds at most a few samples of 10⁶ bytes or elements at once (16 MB
# each at most: a 10⁶-element sequence of doubles) beside its idle ~60 MB (Cyclone, HDF5, the
# engine of one tiny job); the 400 MB of test_bad_input.sh's 10 MB strings is the bound here too.
for s in "${names[@]}"; do
  hwm=$(hwm_kb "${pid[$s]}")
  note "server $s peak RSS ${hwm} kB"
  ((hwm < 400000 * memory_scale)) || fail "server $s peak RSS ${hwm} kB is over the $((400000 * memory_scale)) kB bound"
  ! grep -q "dropped, the server goes on" "$work/$s/winnowd.log" ||
    note "$s: $(grep -c 'dropped, the server goes on' "$work/$s/winnowd.log") samples reached an exception (logged, dropped)"
done
client --timeout 10 list >/dev/null || fail "the servers do not answer after the fuzz"
