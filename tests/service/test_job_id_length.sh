#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Job ids of 247–257 bytes (issue 10, defect 2): the archive writes ".<id>.h5.tmp", so on a
# 255-byte NAME_MAX file system (ext4, tmpfs, xfs, btrfs) the longest id whose files fit is
# 255 − 8 = 247 bytes. 247 runs and is archived under its name; 248–257 are rejected naming
# job_id and the limit. Every request is answered: eval ends (before, 253–256 got no status, as
# "<id>.h5" no longer fit and the server's exists() threw, and eval waited forever; 248–252 ran
# in full and failed at the archive; 257 was dropped unanswered, being over max_string_bytes).
source "$(dirname "$0")/common.sh"
start_server s1 --workers 2
name_max=$(getconf NAME_MAX "$work")  # 255 on the file systems named above
limit=$((name_max - 8))
python3 - "$tiny" "$limit" >"$work/jobs.jsonl" <<'PY'
import json, sys
doc, limit = json.load(open(sys.argv[1])), int(sys.argv[2])
for n in range(limit, limit + 11):
    prefix = f"id{n}-"
    print(json.dumps(dict(doc, job_id=prefix + "x" * (n - len(prefix)))))
PY
rc=0; timeout 120 "$WINNOW" --domain "$domain" --timeout 20 eval <"$work/jobs.jsonl" >"$work/results.jsonl" 2>"$work/eval.err" || rc=$?
((rc != 124)) || fail "eval still waits after 120 s: a request got no status ($(wc -l <"$work/results.jsonl") of 11 answered)"
[[ $(wc -l <"$work/results.jsonl") == 11 ]] || fail "expected 11 answers: $(cat "$work/results.jsonl")"
for n in $(seq "$limit" $((limit + 10))); do
  line=$(grep "\"id$n-" "$work/results.jsonl") || fail "no answer for the $n-byte id"
  if ((n == limit)); then
    [[ $(jq -r .state <<<"$line") == done ]] || fail "the $n-byte id: $(cut -c1-300 <<<"$line")"
    id=$(jq -r .job_id <<<"$line")
    [[ -f $work/s1/$id.h5 ]] || fail "the $n-byte id is not archived under its name"
  else
    error=$(jq -r .error <<<"$line")
    [[ $error == "rejected: job_id: $n bytes, at most $limit (the archive file \".<job_id>.h5.tmp\" must fit the archive folder's longest file name, $name_max bytes)" ]] ||
      fail "the $n-byte id: $(cut -c1-300 <<<"$line")"
  fi
done
note "NAME_MAX $name_max: the $limit-byte id done and archived; $((limit + 1))–$((limit + 10)) rejected naming job_id"
kill -0 "$server_pid" || fail "server died"
