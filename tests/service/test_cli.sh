#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The CLI conventions of issue 12 against a real server: global options after the subcommand,
# cancel of several ids, status/list filters (--state, --owner, --since), watch --json (a JSON line per
# update, then the result; ros2's --feedback), history from the archive folder (sacct) with
# --owner and --since, and the exit codes.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
# Global options after the subcommand.
a=$("$WINNOW" submit "${long_job[@]}" --owner ann --domain "$domain" --timeout 20 2>/dev/null) || fail "submit with --domain after it"
b=$(client submit "${long_job[@]}" --owner bob 2>/dev/null) || fail "submit b"
wait_state "$a" running 30
# Filters: one running, one queued.
[[ $(client status --state running --json | jq -r .job_id) == "$a" ]] || fail "status --state running"
[[ $(client status --state queued --json | jq -r .job_id) == "$b" ]] || fail "status --state queued"
[[ $(client list --state done --json | grep -c job_id || true) == 0 ]] || fail "list --state done is not empty"
# --owner: the owner each status carries (the request's), in status and list, alone and with --state.
[[ $(client status --owner ann --json | jq -r .job_id) == "$a" ]] || fail "status --owner ann: $(client status --owner ann --json)"
[[ $(client status --owner bob --json | jq -r .owner) == bob ]] || fail "status --owner bob"
[[ $(client list --owner bob --json | jq -r 'select(.job_id) | .job_id') == "$b" ]] || fail "list --owner bob"
[[ $(client status --owner carol --json | grep -c job_id || true) == 0 ]] || fail "status --owner carol is not empty"
[[ $(client list --owner ann --state queued --json | grep -c job_id || true) == 0 ]] || fail "list --owner ann --state queued"
[[ $(client status --since 1h --json | grep -c job_id) == 2 ]] || fail "status --since 1h"
[[ $(client status --since 2000-01-01 --json | grep -c job_id) == 2 ]] || fail "status --since a date"
[[ $(client status --since 2099-01-01 --json | grep -c job_id || true) == 0 ]] || fail "status --since the future"
rc=0; client status --since yesterday 2>"$work/since.err" || rc=$?
[[ $rc == 2 ]] && grep -q "expected an age" "$work/since.err" || fail "a bad --since: exit $rc"
rc=0; client status --state sleeping 2>/dev/null || rc=$?
[[ $rc == 2 ]] || fail "a bad --state: exit $rc"
# Cancel both in one call.
client --timeout 20 cancel "$a" "$b" >"$work/cancel.txt" || fail "cancel a b exited $?"
[[ $(grep -c " cancelled$" "$work/cancel.txt") == 2 ]] || fail "cancel a b: $(cat "$work/cancel.txt")"
[[ $(client status --state cancelled --json | grep -c job_id) == 2 ]] || fail "status --state cancelled"
# watch --json: lines of feedback, each JSON, then the result.
c=$(client submit --file "$tiny" --owner ann 2>/dev/null) || fail "submit c"
client --timeout 30 watch "$c" --json >"$work/watch.jsonl" || fail "watch --json exited $?"
python3 - "$work/watch.jsonl" "$c" <<'PY' || fail "watch --json output"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
feedback, last = lines[:-1], lines[-1]
assert feedback and all(f["job_id"] == sys.argv[2] and 0.0 <= f["progress"] <= 1.0 for f in feedback), feedback
assert last["result"]["state"] == "done" and last["result"]["job_id"] == sys.argv[2], last
print(f"watch --json: {len(feedback)} feedback lines, then the result")
PY
client submit --file "$tiny" --owner bob --wait >"$work/d.txt" 2>/dev/null || fail "submit d"
d=$(head -1 "$work/d.txt")
# history: both done jobs from the archive folder; --owner and --since select.
client history --archive "$work/s1" --json >"$work/history.jsonl" 2>/dev/null || fail "history exited $?"
[[ $(jq -r .job_id "$work/history.jsonl" | sort | tr '\n' ' ') == "$(printf '%s\n' "$c" "$d" | sort | tr '\n' ' ')" ]] || fail "history: $(cat "$work/history.jsonl")"
[[ $(client history --archive "$work/s1" --owner ann --json | jq -r .job_id) == "$c" ]] || fail "history --owner ann"
[[ $(client history --archive "$work/s1" --since 2099-01-01 --json | grep -c job_id || true) == 0 ]] || fail "history --since the future"
echo garbage >"$work/s1/planted.h5"
client history --archive "$work/s1" >"$work/history.txt" 2>"$work/history.err" || fail "history with a garbage file exited $?"
grep -q "skipped .*planted.h5" "$work/history.err" || fail "the garbage archive is not named: $(cat "$work/history.err")"
rc=0; client history --archive "$work/nowhere" 2>/dev/null || rc=$?
[[ $rc == 2 ]] || fail "history of a missing folder: exit $rc"
