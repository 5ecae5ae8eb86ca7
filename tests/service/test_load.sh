#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Load figures: submit → running on an idle server, status and sample rates of one job, engine
# steps per second inside the server (compare with the runner, README "Service").
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
client --timeout 20 list >/dev/null
id=load-1
python3 - "$WINNOW" "$domain" "$tiny" "$id" <<'PY' || fail "latency probe"
import subprocess, sys, time, json
winnow, domain, tiny, jid = sys.argv[1:]
t0 = time.time()
subprocess.run([winnow, "-d", domain, "submit", "--id", jid, "--file", tiny, "--set", "settings.duration_s=1.0"], check=True, stdout=subprocess.DEVNULL)
t_accepted = time.time()
# watch --plain prints one line per status/sample update: count them
p = subprocess.run([winnow, "-d", domain, "watch", jid, "--plain"], capture_output=True, text=True, check=True)
updates = sum(1 for l in p.stdout.splitlines() if l.startswith("["))
print(json.dumps({"submit_to_queued_s": round(t_accepted - t0, 3), "watch_updates": updates}))
PY
log=$work/s1/winnowd.log
grep "job $id done" "$log" >&2
t_acc=$(grep "accepted job $id" "$log" | sed 's/^\[\([^]]*\)\].*/\1/')
t_run=$(grep "running job $id" "$log" | sed 's/^\[\([^]]*\)\].*/\1/')
python3 - "$t_acc" "$t_run" <<'PY'
import sys, datetime
f = lambda s: datetime.datetime.strptime(s, "%Y-%m-%d %H:%M:%S.%f")
print("# accepted → running (server log):", (f(sys.argv[2]) - f(sys.argv[1])).total_seconds(), "s")
PY
