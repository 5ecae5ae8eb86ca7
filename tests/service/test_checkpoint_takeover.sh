#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A checkpoint across a takeover (README "Checkpoints of a running job"): two servers share one
# archive folder (each with its own journal and log) and work; the server running a job is
# SIGKILLed after the job's checkpoint; the other takes the job over once the owner's lease lapses
# and resumes it from that checkpoint (its log line names the step), and the archived curve and
# straw passes equal those of the same job run without a kill, bit for bit.
source "$(dirname "$0")/common.sh"
short_lease
shared=$work/shared
mkdir -p "$shared" "$work/s1" "$work/s2"
jq '.settings.duration_s = 4.0' "$tiny" >"$work/job.json"
for s in s1 s2; do
  jq -n --arg j "$work/$s/journal.sqlite" --arg l "$work/$s/winnowd.log" \
    '{checkpoint_interval_s: 0.5, journal_path: $j, log_file: $l}' >"$work/$s.json"
done
# serve NAME: a server on the shared folder → server_pid
serve() {
  "$WINNOWD" -c "$work/$1.json" --domain "$domain" --server-id "$1" --archive-dir "$shared" --workers 1 \
    >"$work/$1.out" 2>&1 &
  server_pid=$!
  servers+=("$server_pid")
}
archived() { h5dump -m %.17g -d "/job/$1/curve" -d "/job/$1/straw_passed" "$shared/$1.h5" | grep -v -e DATASET -e HDF5 -e GROUP; }

serve s1; declare -A pid=([s1]=$server_pid)
client --timeout 120 submit --id plain --file "$work/job.json" --wait >"$work/plain.txt" 2>&1 ||
  fail "the uninterrupted job: $(cat "$work/plain.txt")"
serve s2; pid[s2]=$server_pid
wait_peers s1 s2

id=moved
touch "$work/started"
client --timeout 300 submit --id "$id" --file "$work/job.json" --wait >"$work/submit.txt" 2>&1 &
submitter=$!
wait_state "$id" running 60
owner=$(client --timeout 5 status "$id" --json | jq -r .server_id)
other=$([[ $owner == s1 ]] && echo s2 || echo s1)
[[ -n ${pid[$owner]:-} ]] || fail "job $id runs on '$owner', not on s1 or s2"
for _ in $(seq "$(scaled 600)"); do [[ $shared/$id.ckpt -nt $work/started ]] && break; sleep 0.05; done
[[ $shared/$id.ckpt -nt $work/started ]] || fail "no checkpoint of $id in 30 s of running on $owner"
kill -KILL "${pid[$owner]}"; wait "${pid[$owner]}" 2>/dev/null || true
note "SIGKILLed $owner, which ran $id after its checkpoint"
wait_log "$work/$other/winnowd.log" "job $id resumes from its checkpoint" 1 60
wait "$submitter" || fail "the waiting client did not get the result (exit $?): $(cat "$work/submit.txt")"
[[ $(client --timeout 5 status "$id" --json | jq -r .server_id) == "$other" ]] || fail "job $id did not end on $other"
[[ ! -e $shared/$id.ckpt ]] || fail "the archived job's checkpoint is left"
diff <(archived plain) <(archived "$id") >"$work/diff.txt" ||
  fail "the job resumed on $other differs from the uninterrupted one: $(head "$work/diff.txt")"
note "checkpoint takeover ok: $(grep "job $id resumes" "$work/$other/winnowd.log" | tail -1 | sed -E 's/.*(step [0-9]+).*/\1/') on $other, curve equal bit for bit"
