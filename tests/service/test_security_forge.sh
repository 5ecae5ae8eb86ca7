#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# DDS Security (README "Security"): a client identity cannot write a claim, a status, a result or a
# server info. While alice's job runs on s1, the probe, as alice, tries a done claim for it (which
# would make s1 stop it: a done claim is final), a cancelled status and a failed result in s1's
# name and a namesake ServerInfo of s1 with an earlier start: each writer is refused ("Not Allowed
# By Security"), and s1's state is unchanged: the job runs on to done, archived once, its last
# status and result by s1, no conflict logged. Fails without security: the four are written,
# and the forged done claim stops the job.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
wait_log "$work/s1/winnowd.log" "] active" 1 20
client --timeout 20 submit --file "$tiny" --id victim --set settings.duration_s=1.5 >/dev/null 2>"$work/submit.err" ||
  fail "submit: $(cat "$work/submit.err")"
wait_state victim running 60
probe_uri=$CYCLONEDDS_URI
[[ $secure == 1 ]] && probe_uri=$(identity_uri clients alice)
set +e
out=$(CYCLONEDDS_URI=$probe_uri "$PROBE" forge "$domain" victim s1)
rc=$?
set -e
note "forgeries: $out"
[[ $rc == 0 ]] || fail "a client identity wrote forged samples: $out"
for topic in JobClaim JobStatus JobResult ServerInfo; do
  jq -e --arg t "$topic" '.forgeries[$t] | startswith("refused: ") and contains("Not Allowed By Security")' <<<"$out" >/dev/null ||
    fail "$topic: expected the writer refused as Not Allowed By Security, got $(jq -c --arg t "$topic" '.forgeries[$t]' <<<"$out")"
done
wait_state victim done 180  # about 6 s alone; minutes on a loaded host
status=$(client --timeout 5 status victim --json)
[[ $(jq -r .server_id <<<"$status") == s1 && $(jq -r .owner <<<"$status") == alice ]] ||
  fail "the job's status is not s1's for alice: $status"
client --timeout 5 result victim --json >"$work/result.json" || fail "no result for victim"
[[ $(jq -r .state "$work/result.json") == done && $(jq -r .server_id "$work/result.json") == s1 ]] ||
  fail "the job's result is not s1's done one: $(jq -c '{state, server_id, reason}' "$work/result.json")"
[[ -f $work/s1/victim.h5 ]] || fail "victim not archived by s1"
[[ $(runs victim s1) == 1 ]] || fail "victim started $(runs victim s1) times, expected once"
! grep -Eq "forger|finished by server|handed_over|server_id 's1' is taken|another process" "$work/s1/winnowd.log" ||
  fail "s1 heard a forgery: $(grep -E 'forger|finished by server|handed_over|another process' "$work/s1/winnowd.log" | head -3)"
note "forge: the four writers refused; the job ran to done on s1, archived once"
