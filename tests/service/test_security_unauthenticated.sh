#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# DDS Security (README "Security"): with the servers' governance (allow_unauthenticated_participants
# false), a participant without an identity matches none of the service's readers and writers,
# and a plain client's request is never answered; a permitted client (alice) is served meanwhile.
# Fails without security: the plain probe matches every endpoint (10 of 10) and the plain client is served.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
wait_log "$work/s1/winnowd.log" "] active" 1 20
# The permitted client first: the server is up and serves an identity.
client --timeout 20 submit --file "$tiny" --id permitted --set settings.duration_s=0.1 --wait >/dev/null 2>"$work/permitted.err" ||
  fail "alice's job did not end done: $(cat "$work/permitted.err")"
assert_unauthenticated_sees_nothing 3
# A plain client (no identity): no server answers its request, and the server never heard of it.
set +e
CYCLONEDDS_URI=$plain_uri "$WINNOW" --domain "$domain" --timeout 2 submit --file "$tiny" --id plain --set settings.duration_s=0.1 \
  >/dev/null 2>"$work/plain.err"
rc=$?
set -e
[[ $rc == 3 ]] || fail "a client without an identity got exit $rc, expected 3 (no server answered): $(cat "$work/plain.err")"
! grep -q "job plain" "$work/s1/winnowd.log" || fail "s1 heard of the unauthenticated client's request: $(grep 'job plain' "$work/s1/winnowd.log")"
note "unauthenticated: nothing matched; the plain client's request went unanswered (exit 3)"
