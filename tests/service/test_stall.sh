#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A false takeover (README "Several servers on one domain", conflicts): the owner stalls (SIGSTOP)
# past the lease, the other server takes its job over, then the owner resumes. Two owners: the
# lower round keeps the job, the taker-over stops its run and journals handed_over; one archive.
source "$(dirname "$0")/common.sh"
# STALL_LEASE=default: Cyclone's participant lease (10 s) instead of 2 s, longer than the claims'
# liveliness (3 s): the stalled owner's claims lapse, but its participant stays, so nothing is
# delivered again when it resumes.
[[ ${STALL_LEASE:-short} == default ]] || short_lease
declare -A pid
start_server s1 --workers 1; pid[s1]=$server_pid
start_server s2 --workers 1; pid[s2]=$server_pid
wait_peers s1 s2
id=stall-1
client --timeout 30 submit --id "$id" --file "$tiny" --set settings.duration_s=1.5 --wait >"$work/submit.txt" 2>&1 &
submitter=$!
servers+=("$submitter")
wait_state "$id" running 30
owner=$(client --timeout 5 status "$id" --json | jq -r .server_id)
[[ $owner == s1 ]] && other=s2 || other=s1
sleep 0.3
kill -STOP "${pid[$owner]}"
wait_log "$work/$other/winnowd.log" "accepted job $id .*taken over from server $owner" 1 20
wait_log "$work/$other/winnowd.log" "running job $id (" 1 20
kill -CONT "${pid[$owner]}"
note "stalled $owner until $other took $id over, then resumed it"
wait_log "$work/$other/winnowd.log" "job $id: handed over to server $owner" 1 20
wait "$submitter" || fail "the waiting client did not get the result: $(cat "$work/submit.txt")"
# Handed over while the owner still ran it (the two owners met), not only once the owner's done
# claim came: the logs' stamps are one clock's, and "[YYYY-mm-dd HH:MM:SS.mmm]" sorts as text.
stamp() { grep -m1 -e "$2" "$work/$1/winnowd.log" | cut -c2-24; }
handed=$(stamp "$other" "job $id: handed over to server $owner") done_at=$(stamp "$owner" "job $id done in")
[[ -n $done_at && $handed < $done_at ]] ||
  fail "$other handed $id over at '$handed', not before $owner finished it at '$done_at': both ran it to the end"
[[ $(archives "$id" s1 s2) == 1 ]] || fail "$(archives "$id" s1 s2) archives of $id"
[[ -f $work/$owner/$id.h5 ]] || fail "$owner (the first owner) did not archive $id"
state=$(sqlite3 "$work/$other/journal.sqlite" "select state from jobs where job_id='$id'")
[[ $state == handed_over ]] || fail "$other's journal says '$state', expected handed_over"
said=$(client --timeout 5 status "$id" --json | jq -r '.state + " " + .server_id')
[[ $said == "done $owner" ]] || fail "status: $said"
note "stall ok: $owner kept $id, $other handed it back at $handed ($owner done at $done_at)"
