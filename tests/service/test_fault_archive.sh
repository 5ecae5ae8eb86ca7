#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A full or failing disk under the archive (issue 10, defect 4), made by the LD_PRELOAD shim
# (fault_shim.c) on the half-written archive files "*.h5.tmp":
#  1. ENOSPC after 4 kB, then the disk has room again: the finished run's result is kept in
#     memory, the job stays running ("archive failed … archived again"), and once the disk has
#     room it is archived and done, with a readable archive and no temporary left (before: the job
#     failed at once and the computed curve was lost).
#  2. EIO that does not go away (archive_retry_s = 3): the job ends failed with the reason naming
#     the error and the retry budget, and the server keeps serving: the next job is done.
source "$(dirname "$0")/common.sh"
: "${FAULT_SHIM:?}"
shim() { LD_PRELOAD=$FAULT_SHIM WINNOW_FAULT_PATH='*.h5.tmp' "$@"; }

# 1. ENOSPC, then room again
echo '{"archive_retry_s": 60}' >"$work/retry60.json"
full=$work/disk-full; touch "$full"
WINNOW_FAULT_ERRNO=ENOSPC WINNOW_FAULT_AFTER_BYTES=4096 WINNOW_FAULT_SWITCH=$full shim start_server s1 --workers 1 -c "$work/retry60.json"
s1=$server_pid
id=fault-archive-1
client --timeout 20 submit --id "$id" --file "$tiny" >/dev/null || fail "submit $id"
wait_log "$work/s1/winnowd.log" "job $id: archive failed" 1 60
st=$(client --timeout 5 status "$id" --json | jq -r '"\(.state): \(.reason)"')
[[ $st == running:*"No space left on device"*"kept in memory"* ]] || fail "during ENOSPC the job is '$st', expected running, kept in memory"
kill -0 "$s1" || fail "the server died on ENOSPC"
rm -f "$full"
note "disk has room again"
wait_state "$id" done 60
"$PROBE" archive-json "$work/s1/$id.h5" | jq -e --arg id "$id" '.job_id == $id and (.curve.t_s | length) > 10' >/dev/null ||
  fail "the late archive of $id does not read back whole"
[[ -z $(find "$work/s1" -name '*.tmp') ]] || fail "temporaries left: $(find "$work/s1" -name '*.tmp')"
n=$(grep -c "job $id: archive failed" "$work/s1/winnowd.log")
note "ENOSPC: $n failed archive attempt(s), then archived"

# 2. EIO for good: failed with the reason, and the server goes on
echo '{"archive_retry_s": 3}' >"$work/retry3.json"
broken=$work/disk-broken; touch "$broken"
WINNOW_FAULT_ERRNO=EIO WINNOW_FAULT_SWITCH=$broken shim start_server s2 --workers 1 -c "$work/retry3.json"
s2=$server_pid
kill -TERM "$s1"; wait "$s1" 2>/dev/null || true
id=fault-archive-2
client --timeout 20 submit --id "$id" --file "$tiny" >/dev/null || fail "submit $id"
wait_state "$id" failed 60
reason=$(client --timeout 5 status "$id" --json | jq -r .reason)
[[ $reason == *"Input/output error"* && $reason == *"archive_retry_s"* ]] || fail "failed with reason '$reason', expected the EIO and the retry budget"
kill -0 "$s2" || fail "the server died on EIO"
rm -f "$broken"
id=fault-archive-3
client --timeout 20 submit --id "$id" --file "$tiny" --wait >/dev/null || fail "the job after the EIO failure did not end well"
wait_state "$id" done 10
note "EIO: '$reason'; the next job done"
