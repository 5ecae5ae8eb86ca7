#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A cancel in the first millisecond (issue 10, defect 6): 40 jobs, each cancelled microseconds
# after its request (service_probe cancel-early), to a server whose idle worker takes each job as
# it is accepted (share_work off: accepted at once, the cancel races the worker), then to one
# with work sharing (the cancel arrives before the election: applied at acceptance). Every job
# ends cancelled with its final status, no journal row stays queued, and a restart runs none.
source "$(dirname "$0")/common.sh"
echo '{"share_work": false}' >"$work/alone.json"
for mode in alone shared; do
  args=(--workers 2)
  [[ $mode == alone ]] && args+=(--config "$work/alone.json")
  start_server "$mode" "${args[@]}"
  client --timeout 20 list >/dev/null || fail "server $mode not up"
  "$PROBE" cancel-early "$domain" 40 "early-$mode" >"$work/$mode-probe.json" || { cat "$work/$mode-probe.json" >&2; fail "$mode: not every job cancelled"; }
  jq -c . "$work/$mode-probe.json" >&2
  rows=$(sqlite3 "$work/$mode/journal.sqlite" "select state, count(*) from jobs group by state" | tr '\n' ' ')
  note "$mode journal: $rows"
  [[ $rows == "cancelled|40 " ]] || fail "$mode: journal rows $rows, expected 40 cancelled"
  kill -TERM "$server_pid"; wait "$server_pid" || fail "$mode: exit $? on SIGTERM"
  before=$(grep -c "running job early-" "$work/$mode/winnowd.log" || true)
  start_server "$mode" "${args[@]}"
  client --timeout 20 list >/dev/null || fail "server $mode not up after its restart"
  sleep 2
  after=$(grep -c "running job early-" "$work/$mode/winnowd.log" || true)
  [[ $after == "$before" ]] || fail "$mode: the restart ran $((after - before)) cancelled job(s)"
  kill -TERM "$server_pid"; wait "$server_pid" || true
done
