#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Checkpoints of a running job (README "Checkpoints of a running job"): with checkpoint_interval_s
# 0.5, a job whose server is SIGKILLed at random moments three times resumes each time from its
# newest checkpoint (the log line names the step, each later than the one before) and its archived
# curve and straw passes equal those of the same job run without a kill, bit for bit; a planted
# cut checkpoint is not used (a log line says why) and the job starts over, to the same curve; the
# checkpoint is gone once the job is archived; a drain (SIGTERM, drain_timeout_s 0) writes one
# where it stopped the job, which resumes from it after the restart. Prints the time from each SIGKILL to the job's
# progress past its checkpoint on the restarted server.
source "$(dirname "$0")/common.sh"
jq '.settings.duration_s = 4.0' "$tiny" >"$work/job.json"
jq -n '{checkpoint_interval_s: 0.5, max_attempts: 10, drain_timeout_s: 0}' >"$work/server.json"
now() { date +%s.%N; }
steps_of() { client --timeout 5 status "$1" --json 2>/dev/null | jq -r '.steps // 0' || echo 0; }
# The archived curve and straw passes of job ID in folder DIR, every double printed exactly.
archived() { h5dump -m %.17g -d "/job/$2/curve" -d "/job/$2/straw_passed" "$1/$2.h5" | grep -v -e DATASET -e HDF5 -e GROUP; }

touch "$work/started"
start_server s1 --workers 1 --config "$work/server.json"
client --timeout 120 submit --id plain --file "$work/job.json" --wait >"$work/plain.txt" 2>&1 ||
  fail "the uninterrupted job: $(cat "$work/plain.txt")"
[[ ! -e $work/s1/plain.ckpt ]] || fail "the finished job's checkpoint is left"
grep -q "job plain resumes" "$work/s1/winnowd.log" && fail "the uninterrupted job resumed"

id=killed
client --timeout 300 submit --id "$id" --file "$work/job.json" --wait >"$work/submit.txt" 2>&1 &
submitter=$!
last_step=0 resumes=0
for kill in 1 2 3; do
  wait_state "$id" running 60
  wait_log "$work/s1/winnowd.log" "running job $id" "$kill" 60
  # A checkpoint of this run first (so that the next resume must start later), then a random moment.
  for _ in $(seq "$(scaled 600)"); do [[ $work/s1/$id.ckpt -nt $work/started ]] && break; sleep 0.05; done
  [[ $work/s1/$id.ckpt -nt $work/started ]] || fail "no checkpoint of $id after kill $((kill - 1)) in 30 s of running"
  sleep "$((RANDOM % 2)).$((RANDOM % 10))"
  killed_at=$(now)
  kill -KILL "$server_pid"; wait "$server_pid" 2>/dev/null || true
  note "kill $kill of the server during job $id"
  touch "$work/started"
  start_server s1 --workers 1 --config "$work/server.json"
  resumes=$((resumes + 1))
  wait_log "$work/s1/winnowd.log" "job $id resumes from its checkpoint" "$resumes" 60
  step=$(grep "job $id resumes from its checkpoint" "$work/s1/winnowd.log" | tail -1 | sed -E 's/.*step ([0-9]+).*/\1/')
  ((step > last_step)) || fail "resume $kill at step $step, not after step $last_step"
  last_step=$step
  # Progress past the checkpoint, reported by the restarted server.
  until (($(steps_of "$id") > step)); do
    (($(echo "$(now) - $killed_at > $(scaled 60)" | bc) == 1)) && fail "no progress after resume $kill"
    sleep 0.05
  done
  note "resume $kill: from step $step, progress past it $(echo "$(now) - $killed_at" | bc) s after the SIGKILL"
done
wait "$submitter" || fail "the waiting client did not get the result (exit $?): $(cat "$work/submit.txt")"
[[ ! -e $work/s1/$id.ckpt ]] || fail "the archived job's checkpoint is left"
diff <(archived "$work/s1" plain) <(archived "$work/s1" "$id") >"$work/diff.txt" ||
  fail "the resumed job's curve differs from the uninterrupted one: $(head "$work/diff.txt")"
points=$(h5dump -H -d "/job/$id/curve" "$work/s1/$id.h5" | grep -o 'DATASPACE  SIMPLE { ( [0-9]*' | grep -o '[0-9]*$' | head -1)
note "curve of $points points and straw passes equal bit for bit after 3 kills"

# A planted cut checkpoint: not used, said so, the job starts over and ends with the same curve.
id=planted
client --timeout 300 submit --id "$id" --file "$work/job.json" --wait >"$work/planted.txt" 2>&1 &
submitter=$!
wait_state "$id" running 60
sleep 1.5
kill -KILL "$server_pid"; wait "$server_pid" 2>/dev/null || true
[[ -f $work/s1/$id.ckpt ]] || fail "no checkpoint of $id to cut"
head -c $(($(stat -c %s "$work/s1/$id.ckpt") * 2 / 3)) "$work/s1/$id.ckpt" >"$work/cut" && mv "$work/cut" "$work/s1/$id.ckpt"
start_server s1 --workers 1 --config "$work/server.json"
wait_log "$work/s1/winnowd.log" "job $id: checkpoint .* is not used (.*fails its seal.*); starts from the beginning" 1 60
wait "$submitter" || fail "the planted job did not end: $(cat "$work/planted.txt")"
grep -q "job $id resumes" "$work/s1/winnowd.log" && fail "the job resumed from the cut checkpoint"
diff <(archived "$work/s1" plain) <(archived "$work/s1" "$id") >"$work/diff.txt" ||
  fail "the restarted job's curve differs: $(head "$work/diff.txt")"
note "checkpoint kill ok: $(grep "job planted: checkpoint" "$work/s1/winnowd.log" | tail -1 | cut -c1-200)"

# A drain (SIGTERM) writes a checkpoint where it interrupts the job; after the restart it resumes
# from there (a later step than any interval's checkpoint could be: the log line says which).
id=drained
client --timeout 300 submit --id "$id" --file "$work/job.json" --wait >"$work/drained.txt" 2>&1 &
submitter=$!
wait_state "$id" running 60
sleep 1.2
kill -TERM "$server_pid"; wait "$server_pid" 2>/dev/null || true
[[ -f $work/s1/$id.ckpt ]] || fail "the drain left no checkpoint of $id"
start_server s1 --workers 1 --config "$work/server.json"
wait_log "$work/s1/winnowd.log" "job $id resumes from its checkpoint" 1 60
wait "$submitter" || fail "the drained job did not end: $(cat "$work/drained.txt")"
diff <(archived "$work/s1" plain) <(archived "$work/s1" "$id") >"$work/diff.txt" ||
  fail "the drained and resumed job's curve differs: $(head "$work/diff.txt")"
note "drain: $(grep "job $id resumes" "$work/s1/winnowd.log" | sed -E 's/.*(step [0-9]+).*/\1/')"
