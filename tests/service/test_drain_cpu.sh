#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A draining server does not spin (issue 10, defect 7). While draining the server takes no
# requests; a request that arrives then (and its instance's dispose when the client leaves)
# stayed in the reader, its read condition stayed attached to the waitset, and the main loop
# woke at once, forever: 100 % of a core. Here a job runs (drain_timeout_s 30 keeps the server
# draining), SIGTERM, then a client submits; the main thread's CPU time over 2 s of the drain must
# stay under 0.2 s. Why that bound: the idle loop wakes on its 100 ms timeout and once a second to
# publish ServerInfo, some 30 wake-ups of microseconds (< 10 ms in all); the spinning loop took a
# full core's share (0.5–2 s of 2 s on these 2 shared cores). The worker's job runs on another
# thread and is not counted.
source "$(dirname "$0")/common.sh"
echo '{"drain_timeout_s": 30.0}' >"$work/config.json"
start_server s1 --workers 1 --config "$work/config.json"
id=$(client --timeout 20 submit "${long_job[@]}")
wait_state "$id" running 30
kill -TERM "$server_pid"
wait_log "$work/s1/winnowd.log" "draining" 1 10
# a request during the drain: not taken (the client waits for a status it does not get)
client --timeout 30 submit --file "$tiny" >/dev/null 2>&1 &
late=$!
sleep 2   # discovery and delivery (loopback: 0.2–0.5 s)
main_cpu_ticks() { awk '{print $14 + $15}' "/proc/$server_pid/task/$server_pid/stat"; }
ticks_per_s=$(getconf CLK_TCK)
c0=$(main_cpu_ticks); t0=$(date +%s.%N)
sleep 2
c1=$(main_cpu_ticks); t1=$(date +%s.%N)
kill "$late" 2>/dev/null || true
python3 - "$c0" "$c1" "$ticks_per_s" "$t0" "$t1" <<'PY' || fail "the draining server's main thread is busy"
import sys
c0, c1, hz, t0, t1 = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
cpu = (c1 - c0) / hz
print(f"# draining main thread: {cpu:.2f} s of CPU in {t1 - t0:.2f} s (bound 0.2 s)", file=sys.stderr)
sys.exit(0 if cpu < 0.2 else 1)
PY
grep -q "draining" "$work/s1/winnowd.log" && kill -0 "$server_pid" || fail "the server is not draining any more"
kill -TERM "$server_pid"   # a second SIGTERM: interrupt the job, exit
rc=0; wait "$server_pid" || rc=$?
((rc == 0)) || fail "winnowd exited $rc"
