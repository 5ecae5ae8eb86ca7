#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# winnow eval streams (README "Client CLI"): with stdin kept open, each line's answer comes back
# before the next line is written (an optimiser's ask–tell loop); hostile lines (bad UTF-8, a
# number beyond double, any JSON type, a 2 MiB line, a reused job id) each get their own error
# line and the loop goes on; --parallel 1 holds a line back until the one before it is answered.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 2
python3 - "$WINNOW" "$domain" "$tiny" <<'PY' || fail "eval stream"
import json, os, select, subprocess, sys, time
winnow, domain, tiny = sys.argv[1], sys.argv[2], sys.argv[3]
doc = json.load(open(tiny))

def start(*extra):
    return subprocess.Popen([winnow, "--domain", domain, "--timeout", "20", "eval", *extra],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)

def ask(p, raw, timeout=60):
    """Writes one line (bytes) and waits for one answer line, stdin still open."""
    p.stdin.write(raw + b"\n")
    p.stdin.flush()
    ready, _, _ = select.select([p.stdout], [], [], timeout)
    assert ready, f"no answer within {timeout} s to {raw[:80]!r}: eval does not stream"
    line = p.stdout.readline()
    assert line, "eval ended"
    return json.loads(line)

p = start()
good = lambda jid: json.dumps(dict(doc, job_id=jid)).encode()
# Ask, read, ask again: three rounds, each answered while stdin stays open.
for k in range(1, 4):
    out = ask(p, good(f"stream-{k}"))
    assert out["line"] == k and out["state"] == "done" and "converged" in out["fit"] and "message" in out["fit"], out
hostile = [b'{"straw_length_m": 0.06, "owner": "\xe9"}',   # invalid UTF-8
           b'{"straw_length_m": 1e999}',                 # beyond double
           b'[1, 2, 3]', b'"a string"', b'null', b'42', b'',
           b'{"crop": 5}', b'{"settings": [1]}',
           b'{"x": "' + b"y" * (2 << 20) + b'"}',        # 2 MiB
           good("stream-1")]                             # a job id this batch has used
for k, raw in enumerate(hostile, start=4):
    out = ask(p, raw)
    assert out["line"] == k and "error" in out, (k, out)
print("hostile lines: each its own error line")
out = ask(p, good("stream-after"))  # and the loop goes on
assert out["state"] == "done", out
p.stdin.close()
rc = p.wait(30)
assert rc == 1, f"eval with error lines should exit 1, exited {rc}"

# --parallel 1: two lines written at once; the second is not submitted until the first is
# answered, so its job can not start before the first one's result exists.
p = start("--parallel", "1")
p.stdin.write(good("par-1") + b"\n" + good("par-2") + b"\n")
p.stdin.close()
lines = [json.loads(l) for l in p.stdout.read().splitlines()]
assert p.wait(60) == 0 and [l["job_id"] for l in lines] == ["par-1", "par-2"], lines
print("eval streams; hostile lines rejected one by one; --parallel 1 keeps one job in flight")
PY
# --parallel 1 as seen by the server: par-2 was accepted only after par-1 finished.
log=$work/s1/winnowd.log
first_done=$(grep -n "par-1" "$log" | grep -m1 -i "done\|finished" | cut -d: -f1)
second_seen=$(grep -n "par-2" "$log" | head -1 | cut -d: -f1)
[[ -n $first_done && -n $second_seen && $second_seen -gt $first_done ]] \
  || fail "--parallel 1: par-2 reached the server (log line ${second_seen:-none}) before par-1 was done (${first_done:-none})"
echo "PASS"
