#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# submit → watch → result → archive read back with the HDF5 API equal to the result on the bus;
# a late-joining status sees the last state; export from the bus and from the archive agree.
source "$(dirname "$0")/common.sh"
start_server s1 --workers 1
id=$(client --timeout 20 submit --file "$tiny")
[[ -n $id ]] || fail "no job id printed"
client watch "$id" --plain >"$work/watch.txt" || fail "watch exited $?"
grep -q "t_0.8" "$work/watch.txt" || fail "watch did not end with the fit"
grep -q '\*' "$work/watch.txt" || fail "watch drew no curve"
client result "$id" --json >"$work/result.json" || fail "result exited $?"
archive=$(jq -r .archive_path "$work/result.json")
[[ -f $archive ]] || fail "archive $archive missing"
"$PROBE" archive-json "$archive" >"$work/archive.json"
python3 - "$work/result.json" "$work/archive.json" <<'PY' || fail "archive differs from the bus result"
import json, sys, math
bus = json.load(open(sys.argv[1])); h5 = json.load(open(sys.argv[2]))
assert h5["job_id"] == bus["job_id"] and h5["jobs_in_file"] == 1
assert bus["curve"]["t_s"] == h5["curve"]["t_s"], "t differs"
assert bus["curve"]["S"] == h5["curve"]["fraction"], "S differs"  # the probe reads the HDF5 file with its own names
assert len(bus["curve"]["t_s"]) > 10, "curve too short"
for k in ("a", "b", "r2", "rmse", "t80_fit_s", "t80_raw_s"):
    x, y = bus["fit"][k], h5["fit"][k]
    assert (x is None and y is None) or x == y, (k, x, y)
for k in ("a", "b", "r2", "rmse", "t80_fit_s"):  # the logistic fit, when the bus carries it
    if "logistic" in bus["fit"]:
        assert bus["fit"]["logistic"][k] == h5["fit"]["logistic"][k], ("logistic", k)
straw = h5["straw_passed"]  # the straws through the grating: table, counts and threshold agree
assert straw["columns"] == 11 and straw["rows"] == straw["count"] == bus["straw_passed_count"], (straw, bus)
assert straw["end_on"] == bus["straw_passed_end_on"] and straw["tilted"] == bus["straw_passed_tilted"], (straw, bus)
assert straw["end_on"] + straw["tilted"] == straw["count"], straw
assert straw["end_on_max_tilt_rad"] == bus["straw_end_on_max_tilt_rad"] > 0, (straw, bus)
print("bus == archive:", len(bus["curve"]["t_s"]), "points, a =", bus["fit"]["a"], "b =", bus["fit"]["b"],
      "straws passed", straw["count"])
PY
# The same experiment in winnow-run: the same curve and the same summary (analysis::summarize_curve).
"$WINNOW_RUN" -q "$tiny" -o "$work/run.jsonl" || fail "winnow-run exited $?"
python3 - "$work/result.json" "$work/run.jsonl" <<'PY' || fail "winnowd and winnow-run summarise the run differently"
import json, sys
bus = json.load(open(sys.argv[1]))
lines = [json.loads(l) for l in open(sys.argv[2])]
run = [l for l in lines if l["type"] == "result"][0]["fit"]
assert [l["S"] for l in lines if l["type"] == "sample"] == bus["curve"]["S"], "the curves differ"
for k in ("a", "b", "r2", "rmse", "t80_fit_s"):
    assert bus["fit"][k] == run["weibull"][k], ("weibull", k, bus["fit"][k], run["weibull"][k])
assert bus["fit"]["t80_raw_s"] == run["t80_raw_s"]
# One fit object (README "The fit object"): the bus's is winnow-run's, key for key, number for number.
assert bus["fit"] == run, (bus["fit"], run)
result = [l for l in lines if l["type"] == "result"][0]
for k in ("straw_passed_count", "straw_passed_end_on", "straw_passed_tilted", "straw_end_on_max_tilt_rad"):
    assert bus[k] == result[k], (k, bus[k], result[k])
print("winnowd == winnow-run:", sorted(run))
PY
# late-joining status (a new process, after the fact)
state=$(client status "$id" --json | jq -r .state)
[[ $state == done ]] || fail "late status: $state"
client list | grep -q "server s1" || fail "list shows no server"
client export "$id" --format csv -o "$work/bus.csv"
client export "$id" --format csv --archive "$work/s1" -o "$work/h5.csv"
cmp -s "$work/bus.csv" "$work/h5.csv" || fail "export from bus and archive differ"
client export "$id" --format json --archive "$work/s1" -o "$work/h5.json"
python3 - "$work/result.json" "$work/h5.json" <<'PY' || fail "export --archive writes another fit object than the bus result"
import json, sys
bus, h5 = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert h5["fit"] == bus["fit"], (h5["fit"], bus["fit"])
PY
h5dump -H "$archive" >/dev/null || fail "h5dump cannot read the archive"
note "roundtrip ok: $id"
