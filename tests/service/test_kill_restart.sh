#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SIGKILL the server while a job runs and restart it: the job completes once, with one archive.
# The submitting client stays alive all along, so its transient-local request is re-delivered to
# the restarted server, which must not run it a second time. Resubmitting the id does not run it.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
id=kill-restart-1
client --timeout 30 submit --id "$id" --file "$tiny" --set settings.duration_s=1.0 --wait >"$work/submit.txt" 2>&1 &
submitter=$!
wait_state "$id" running 30
sleep 1
kill -KILL "$server_pid"; wait "$server_pid" 2>/dev/null || true
note "killed the server during job $id"
start_server s1 --workers 1
wait "$submitter" || fail "the waiting client did not get the result (exit $?): $(cat "$work/submit.txt")"
[[ $(ls "$work/s1"/*.h5 | wc -l) == 1 ]] || fail "expected exactly one archive"
[[ -z $(find "$work/s1" -name '*.tmp') ]] || fail "a temporary archive is left: $(find "$work/s1" -name '*.tmp')"
# the killed server's temporary folder is gone; only the running server's own is there
[[ $(find "$work/s1" -maxdepth 1 -name '.winnowd-*' | wc -l) == 1 ]] || fail "temporary folders: $(find "$work/s1" -maxdepth 1 -name '.winnowd-*')"
runs=$(grep -c "running job $id" "$work/s1/winnowd.log")
[[ $runs == 2 ]] || fail "job ran $runs times in the log (1 killed + 1 after restart expected)"
attempts=$(sqlite3 "$work/s1/journal.sqlite" "select attempt||' '||state from jobs where job_id='$id'")
[[ $attempts == "2 done" ]] || fail "journal: $attempts"
# resubmit the same id: no second run
client submit --id "$id" --file "$tiny" >/dev/null || true
sleep 2
[[ $(grep -c "running job $id" "$work/s1/winnowd.log") == 2 ]] || fail "resubmission ran the job again"
[[ $(ls "$work/s1"/*.h5 | wc -l) == 1 ]] || fail "resubmission made a second archive"
note "kill/restart ok: attempts $attempts"
