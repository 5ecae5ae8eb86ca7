#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A file named <id>.h5 that is not a finished archive does not count as one (issue 10, defect 5):
#  1. garbage planted as ga-1.h5 before ga-1 is ever submitted: the request runs (before: "already
#     accepted", no status at all, and the client waited for ever); the garbage is moved aside to
#     corrupt/ga-1.h5, byte for byte, and the job's own archive takes the name;
#  2. ga-2's server is SIGKILLed during the run, and a truncated archive appears as ga-2.h5: the
#     restart does not take it for the result (before: done, with an unreadable archive); ga-2
#     runs again and is done, and the truncated file is kept in corrupt/.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
dir=$work/s1
head -c 3000 /dev/urandom >"$dir/ga-1.h5"
cp "$dir/ga-1.h5" "$work/planted"
client --timeout 30 submit --id ga-1 --file "$tiny" --wait >/dev/null || fail "ga-1 with garbage planted under its name did not end done"
cmp -s "$dir/corrupt/ga-1.h5" "$work/planted" || fail "the garbage was not kept in corrupt/ga-1.h5"
"$PROBE" archive-json "$dir/ga-1.h5" | jq -e '.job_id == "ga-1"' >/dev/null || fail "ga-1.h5 is not ga-1's archive"

client --timeout 60 submit --id ga-2 --file "$tiny" --set settings.duration_s=1.5 --wait >"$work/ga-2.txt" 2>&1 &
submitter=$!
wait_state ga-2 running 30
kill -KILL "$server_pid"; wait "$server_pid" 2>/dev/null || true
size=$(stat -c %s "$dir/ga-1.h5")
head -c $((size / 2)) "$dir/ga-1.h5" >"$dir/ga-2.h5"
cp "$dir/ga-2.h5" "$work/truncated"
start_server s1 --workers 1
wait "$submitter" || fail "ga-2's client did not get a result: $(cat "$work/ga-2.txt")"
wait_state ga-2 done 10
[[ $(runs ga-2 s1) == 2 ]] || fail "ga-2 ran $(runs ga-2 s1) times, expected 2 (killed + after the restart)"
"$PROBE" archive-json "$dir/ga-2.h5" | jq -e '.job_id == "ga-2"' >/dev/null || fail "ga-2.h5 is not ga-2's archive"
cmp -s "$dir/corrupt/ga-2.h5" "$work/truncated" || fail "the truncated file was not kept in corrupt/ga-2.h5"
[[ $(sqlite3 "$dir/journal.sqlite" "select state from jobs where job_id='ga-2'") == done ]] || fail "ga-2 not done in the journal"
