#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Two winnowd with the same server_id on one domain (issue 10, defect 8): claims are keyed by
# (job, server id), so two namesakes would read each other's claims as their own and both run
# every job. The one that started later sees the other's ServerInfo from another process, logs an
# error naming the id and exits (status 4) before it journals, bids or publishes a status; the first keeps serving and
# logs the conflict too. A job submitted then runs exactly once.
source "$(dirname "$0")/common.sh"
start_server twin --workers 1
first=$server_pid
wait_log "$work/twin/winnowd.log" "] active$" 1 20
mkdir -p "$work/twin-b"
rc=0
timeout 20 "$WINNOWD" --domain "$domain" --server-id twin --archive-dir "$work/twin-b" --workers 1 >"$work/twin-b.out" 2>&1 || rc=$?
[[ $rc == 4 ]] || fail "the second server with id twin exited with $rc, expected 4: $(tail -5 "$work/twin-b.out")"
grep -q "another server with id 'twin' is on domain $domain" "$work/twin-b/winnowd.log" || fail "the second server's log does not name the conflict"
grep -q "] active$" "$work/twin-b/winnowd.log" && fail "the second server became active"
wait_log "$work/twin/winnowd.log" "another server with id 'twin'" 1 10
kill -0 "$first" 2>/dev/null || fail "the first server stopped"
start_server other --workers 1
wait_log "$work/other/winnowd.log" "] active$" 1 20
client --timeout 30 submit --id dup-1 --file "$tiny" --set settings.duration_s=0.1 --wait >"$work/submit.txt" 2>&1 || fail "submit: $(cat "$work/submit.txt")"
sleep 1
[[ $(runs dup-1 twin twin-b other) == 1 ]] || fail "job dup-1 started $(runs dup-1 twin twin-b other) times"
[[ $(archives dup-1 twin twin-b other) == 1 ]] || fail "job dup-1 has $(archives dup-1 twin twin-b other) archives"
note "duplicate id: the second 'twin' refused (exit 4), the job ran once"
