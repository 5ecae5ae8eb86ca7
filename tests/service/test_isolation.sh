#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Two servers on different domain ids do not see each other's jobs.
source "$(dirname "$0")/common.sh"
other=$((domain + 1))   # 104
start_server s1 --workers 1
SERVER_DOMAIN=$other start_server s2 --workers 1
out=$(client --timeout 20 submit --file "$tiny" --wait) || fail "submit on $domain"
id=$(head -1 <<<"$out")
rc=0; CLIENT_DOMAIN=$other client --timeout 3 status "$id" >/dev/null 2>&1 || rc=$?
[[ $rc == 3 ]] || fail "domain $other knows job $id (exit $rc)"
CLIENT_DOMAIN=$other client list | grep -q "server s2" || fail "s2 not listed on its domain"
if CLIENT_DOMAIN=$other client list | grep -q "server s1"; then fail "s1 visible on domain $other"; fi
[[ -z $(ls "$work/s2"/*.h5 2>/dev/null) ]] || fail "s2 archived a job of another domain"
grep -q "accepted job $id" "$work/s2/winnowd.log" && fail "s2 accepted a job of another domain"
exit 0
