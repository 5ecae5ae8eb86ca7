#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# DDS Security with owner_from_identity (README "Security"): a client may cancel only its own jobs,
# and submits only as itself. Alice's running job: bob's cancel is ignored (logged), bob posing
# as alice (his certificate, --identity alice) cannot even open the cancel writer (exit 4, Not
# Allowed By Security), and the job ends done; alice's own cancel of her second job works; alice's
# request naming bob as owner is rejected. Fails without security: bob's cancel cancels the job.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
wait_log "$work/s1/winnowd.log" "] active" 1 20
# About 12 s of wall time alone (4 s of agitation before the release, then 1 s), long enough for
# bob's cancel to arrive while it runs; minutes on a loaded host, hence the long waits.
client --timeout 20 submit --file "$tiny" --id alice-1 --set settings.agitation_s=4 --set settings.duration_s=1 >/dev/null 2>"$work/submit.err" ||
  fail "submit: $(cat "$work/submit.err")"
wait_state alice-1 running 60
# bob's cancel: the server hears it (logged) but does not act; his client waits for a final state
# in vain. Bob posing as alice, at the same time: refused when it opens the writer.
CLIENT_IDENTITY=bob client --timeout 3 cancel alice-1 >"$work/bob.out" 2>"$work/bob.err" &
bob=$!
CLIENT_IDENTITY=bob CLIENT_AS=alice client --timeout 3 cancel alice-1 >"$work/bob-as-alice.out" 2>"$work/bob-as-alice.err" &
pose=$!
rc_bob=0 rc_pose=0
wait "$bob" || rc_bob=$?
wait "$pose" || rc_pose=$?
note "bob's cancel: exit $rc_bob; bob as alice: exit $rc_pose ($(head -c 200 "$work/bob-as-alice.err"))"
[[ $rc_bob != 0 ]] || fail "bob's cancel of alice's job succeeded: $(cat "$work/bob.out")"
[[ $rc_pose == 4 ]] && grep -q "Not Allowed By Security" "$work/bob-as-alice.err" ||
  fail "bob posing as alice: exit $rc_pose, expected 4 with Not Allowed By Security: $(cat "$work/bob-as-alice.err")"
wait_state alice-1 done 180
if [[ $secure == 1 ]]; then
  # heard while the job ran (the log line comes before its end), not after
  ignored=$(grep -n "ignored a cancel of job alice-1 by 'bob': the job's owner is 'alice'" "$work/s1/winnowd.log" | head -1 | cut -d: -f1)
  ended=$(grep -n "job alice-1 done" "$work/s1/winnowd.log" | head -1 | cut -d: -f1)
  [[ -n $ignored ]] || fail "s1 did not log bob's refused cancel"
  ((ignored < ended)) || fail "bob's cancel reached s1 only after the job had ended (line $ignored, the end at line $ended): too late to test"
fi
# The owner's own cancel still works (the test's control).
client --timeout 20 submit "${long_job[@]}" --id alice-2 >/dev/null 2>>"$work/submit.err"
wait_state alice-2 running 60
client --timeout 20 cancel alice-2 >"$work/alice.out" || fail "alice's cancel of her own job: $(cat "$work/alice.out")"
wait_state alice-2 cancelled 10
# A request naming another owner is rejected (owner_from_identity: rejected, not overwritten).
set +e
client --timeout 20 submit --file "$tiny" --id alice-as-bob --owner bob --set settings.duration_s=0.1 >/dev/null 2>"$work/as-bob.err"
rc=$?
set -e
[[ $rc == 1 ]] && grep -q 'owner = "bob": not the identity of the request' "$work/as-bob.err" ||
  fail "alice's request as bob: exit $rc, expected 1 and the owner named: $(cat "$work/as-bob.err")"
note "cancel: bob's cancel ignored, bob cannot pose as alice, alice cancels her own, a request as bob rejected"
