// SPDX-License-Identifier: MIT
// Test helper of the service tier:
//   service_probe archive-json FILE          the archive read with the HDF5 C API → JSON (fit, curve,
//                                            the straw_passed table's shape and counts)
//   service_probe burst DOMAIN COUNT GOOD    COUNT requests (GOOD of them valid, tiny) straight onto
//                                            the bus, malformed ones included; waits for every answer
//                                            and prints a JSON summary; exit 0 when each bad one was
//                                            rejected with a reason and each good one is done
//   service_probe utf8 DOMAIN                invalid UTF-8 in every string field of every topic a
//                                            server reads; exit 0 when each bad request was rejected
//                                            naming its field and the servers still work (below)
//   service_probe cancel-early DOMAIN COUNT PREFIX   COUNT jobs, each cancelled microseconds after its
//                                            request; exit 0 when every one ends cancelled
//   service_probe claims DOMAIN SECONDS      listens to JobClaim for SECONDS (transient-local: the
//                                            history too) and prints the claim instances still alive
//                                            (issue 10, defect 8: bounded claims)
//   service_probe finals DOMAIN STOP_FILE     records every final JobStatus (done, failed, cancelled,
//                                            rejected) with its server until STOP_FILE exists; prints
//                                            {job id: ["state@server", …]} (the soak test)
//   service_probe fuzz DOMAIN SAMPLES SEED   the bus fuzzer (bus_fuzz.cpp): SAMPLES seeded raw samples on
//                                            every topic; exit 0 when every request got one final state
//   service_probe unauthenticated DOMAIN SECONDS   every endpoint of the bus; exit 0 when none matched
//                                            and no participant was discovered (security_probe.cpp)
//   service_probe forge DOMAIN JOB SERVER    forged claim, status, result and server info; exit 0 when
//                                            every writer was refused
//   service_probe rtt DOMAIN COUNT           discovery time and COUNT request → status round trips
#include "bus_fuzz.hpp"
#include "security_probe.hpp"

#include "winnow/dds/domain_participant.hpp"
#include "winnow/dds/wait_set.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/msg/topics.hpp"

#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

using nlohmann::json;

namespace {

double double_attribute(hid_t object, const char* name) {
  double value = std::nan("");
  if (H5Aexists(object, name) > 0) {
    const hid_t a = H5Aopen(object, name, H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, &value);
    H5Aclose(a);
  }
  return value;
}

std::uint64_t count_attribute(hid_t object, const char* name) {
  std::uint64_t value = 0;
  if (H5Aexists(object, name) > 0) {
    const hid_t a = H5Aopen(object, name, H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_UINT64, &value);
    H5Aclose(a);
  }
  return value;
}

json number_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

int archive_json(const std::string& path) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) {
    std::cerr << "cannot open " << path << "\n";
    return 1;
  }
  const hid_t root = H5Gopen(file, "/job", H5P_DEFAULT);
  char name[512] = {};
  H5Lget_name_by_idx(root, ".", H5_INDEX_NAME, H5_ITER_INC, 0, name, sizeof name, H5P_DEFAULT);
  hsize_t count = 0;
  H5Gget_num_objs(root, &count);
  const std::string job = name;
  const hid_t curve = H5Dopen(file, ("/job/" + job + "/curve").c_str(), H5P_DEFAULT);
  const hid_t space = H5Dget_space(curve);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::vector<double> data(dims[0] * dims[1]);
  if (!data.empty()) H5Dread(curve, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  std::vector<double> t, s;
  for (hsize_t i = 0; i < dims[0]; ++i) {
    t.push_back(data[2 * i]);
    s.push_back(data[2 * i + 1]);
  }
  const hid_t fit = H5Gopen(file, ("/job/" + job + "/fit").c_str(), H5P_DEFAULT);
  auto model_fit = [](hid_t group) {
    return json{{"a", number_or_null(double_attribute(group, "a"))},
                {"b", number_or_null(double_attribute(group, "b"))},
                {"r2", number_or_null(double_attribute(group, "r2"))},
                {"rmse", number_or_null(double_attribute(group, "rmse"))},
                {"t80_fit_s", number_or_null(double_attribute(group, "t80_fit_s"))}};
  };
  json fit_json = model_fit(fit);
  fit_json["t50_raw_s"] = number_or_null(double_attribute(fit, "t50_raw_s"));
  fit_json["t80_raw_s"] = number_or_null(double_attribute(fit, "t80_raw_s"));
  fit_json["t90_raw_s"] = number_or_null(double_attribute(fit, "t90_raw_s"));
  if (H5Lexists(fit, "logistic", H5P_DEFAULT) > 0) {
    const hid_t logistic = H5Gopen(fit, "logistic", H5P_DEFAULT);
    fit_json["logistic"] = model_fit(logistic);
    H5Gclose(logistic);
  }
  // The straws that passed: the table's rows and the job group's counts.
  const hid_t job_group = H5Gopen(file, ("/job/" + job).c_str(), H5P_DEFAULT);
  const hid_t straw = H5Dopen(file, ("/job/" + job + "/straw_passed").c_str(), H5P_DEFAULT);
  const hid_t straw_space = H5Dget_space(straw);
  hsize_t straw_dims[2] = {0, 0};
  H5Sget_simple_extent_dims(straw_space, straw_dims, nullptr);
  const json straw_json{{"rows", straw_dims[0]},
                        {"columns", straw_dims[1]},
                        {"end_on_max_tilt_rad", number_or_null(double_attribute(straw, "end_on_max_tilt_rad"))},
                        {"count", count_attribute(job_group, "straw_passed_count")},
                        {"end_on", count_attribute(job_group, "straw_passed_end_on")},
                        {"tilted", count_attribute(job_group, "straw_passed_tilted")}};
  H5Sclose(straw_space);
  H5Dclose(straw);
  H5Gclose(job_group);
  json out{{"job_id", job},
           {"jobs_in_file", count},
           {"fit", std::move(fit_json)},
           {"straw_passed", straw_json},
           {"curve", {{"t_s", t}, {"fraction", s}}}};
  H5Gclose(fit);
  H5Sclose(space);
  H5Dclose(curve);
  H5Gclose(root);
  H5Fclose(file);
  std::cout << out.dump() << "\n";
  return 0;
}

using winnow::probe::good_document;  // bus_fuzz.cpp: one tiny valid job for every mode


int burst(std::uint32_t domain, int count, int good) {
  winnow::msg::use_loopback_unless_configured();
  winnow::dds::DomainParticipant participant(domain);
  winnow::dds::Topic<winnow::msg::JobRequest> request_topic(participant, winnow::msg::request_qos());
  winnow::dds::Topic<winnow::msg::JobStatus> status_topic(participant, winnow::msg::status_qos());
  winnow::dds::DataReader<winnow::msg::JobStatus> statuses(participant, status_topic, winnow::msg::status_qos());
  winnow::dds::DataWriter<winnow::msg::JobRequest> writer(participant, request_topic, winnow::msg::request_qos());
  winnow::dds::WaitSet waitset(participant);
  winnow::dds::ReadCondition ready(statuses);
  waitset.attach(ready.handle(), 1);
  const auto start = std::chrono::steady_clock::now();
  while (writer.matched_readers() == 0) {
    if (std::chrono::steady_clock::now() - start > winnow::probe::scaled(std::chrono::seconds(10))) {
      std::cerr << "no server\n";
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string big(10 * 1024 * 1024, 'x');
  std::map<std::string, std::string> expected;  // id → "done" or "rejected"
  std::map<std::string, std::string> kind_of;
  int bad_index = 0;
  const int every = good > 0 ? std::max(1, count / good) : count + 1;
  int goods = 0;
  for (int i = 0; i < count; ++i) {
    winnow::dds::Sample<winnow::msg::JobRequest> r;
    std::vector<winnow::msg::FieldProblem> problems;
    json doc = good_document();
    std::string id = "burst-" + std::to_string(i);
    std::string kind = "good";
    std::string owner = "probe";
    std::string crop_set;
    if (i % every == 0 && goods < good) {
      ++goods;
    } else {
      switch (bad_index++ % 8) {
        case 0: kind = "negative straw length"; doc["crop"]["straw_length_m"] = -0.1; break;
        case 1: kind = "zero segments"; doc["crop"]["straw_segments"] = 0; break;
        case 2: kind = "absurd duration"; doc["settings"]["duration_s"] = 1e9; break;
        case 3: kind = "unknown crop set"; crop_set = "no-such-set"; break;
        case 4: kind = "unknown preset"; doc["preset"] = "huge"; break;
        case 5: kind = "bad enum"; doc["settings"]["lateral"] = "sideways"; break;
        case 6: kind = "absurd box"; doc["settings"]["box_length_x_m"] = 1e4; doc["settings"]["box_length_y_m"] = 1e4; break;
        case 7: kind = "10 MB owner"; owner = big; break;
      }
    }
    winnow::msg::from_json(doc, *r, problems);
    winnow::msg::assign(r->job_id, id);
    winnow::msg::assign(r->owner, owner);
    winnow::msg::assign(r->crop_set_id, crop_set);
    if (r->preset == nullptr) winnow::msg::assign(r->preset, "");
    writer.write(*r);
    expected[id] = kind == "good" ? "done" : "rejected";
    kind_of[id] = kind;
  }
  // Two more: an empty id (rejected under the empty key) and a 10 MB id (rejected too: every
  // request is answered; the server lets go of that status at once rather than hold 10 MB keys).
  {
    winnow::dds::Sample<winnow::msg::JobRequest> r;
    std::vector<winnow::msg::FieldProblem> problems;
    winnow::msg::from_json(good_document(), *r, problems);
    winnow::msg::assign(r->job_id, "");
    winnow::msg::assign(r->owner, "");
    winnow::msg::assign(r->crop_set_id, "");
    writer.write(*r);
    expected[""] = "rejected";
    kind_of[""] = "empty id";
    winnow::msg::assign(r->job_id, big);
    writer.write(*r);
    expected[big] = "rejected";
    kind_of[big] = "10 MB id";
  }
  const double submit_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::map<std::string, json> seen;
  const auto deadline = std::chrono::steady_clock::now() + winnow::probe::scaled(std::chrono::seconds(240));
  auto settled = [&] {
    for (const auto& [id, state] : expected) {
      auto it = seen.find(id);
      if (it == seen.end() || (*it).second["state"] != state) return false;
    }
    return true;
  };
  while (!settled() && std::chrono::steady_clock::now() < deadline) {
    (void)waitset.wait(std::chrono::milliseconds(200));
    statuses.take([&](const winnow::msg::JobStatus& s, const dds_sample_info_t& info) {
      if (info.valid_data) seen[std::string(winnow::msg::text(s.job_id))] = winnow::msg::to_json(s);
    });
  }
  int ok = 0, wrong = 0, missing = 0, rejected_without_reason = 0;
  std::map<std::string, std::string> sample_reasons;
  for (const auto& [id, state] : expected) {
    auto it = seen.find(id);
    if (it == seen.end()) {
      ++missing;
      continue;
    }
    const json& s = it->second;
    if (s["state"] != state) {
      ++wrong;
      std::cerr << "job '" << id << "' (" << kind_of[id] << "): " << s.dump().substr(0, 300) << "\n";
      continue;
    }
    if (state == "rejected" && s["reason"].get<std::string>().empty()) ++rejected_without_reason;
    if (state == "rejected") sample_reasons[kind_of[id]] = s["reason"].get<std::string>().substr(0, 160);
    ++ok;
  }
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  json summary{{"requests", count + 2}, {"good", goods}, {"as_expected", ok}, {"wrong", wrong}, {"missing", missing},
               {"rejected_without_reason", rejected_without_reason}, {"submit_s", submit_s}, {"total_s", total_s},
               {"reasons", sample_reasons}};
  std::cout << summary.dump(1) << "\n";
  return (wrong == 0 && missing == 0 && rejected_without_reason == 0) ? 0 : 1;
}

// ------------------------------------------------------------------------------------ utf8

// Byte strings that are not UTF-8 (RFC 3629; DDS strings cannot hold NUL): the issue's Latin-1
// é, a lone continuation byte, a truncated sequence, an overlong '/', a surrogate, U+110000, FF.
const std::vector<std::string> bad_utf8 = {"\xe9", "x\x80y", "ab\xe2\x82", "\xc0\xaf", "\xed\xa0\x80",
                                           "\xf4\x90\x80\x80", "\xff"};

// Invalid UTF-8 in every string field of every topic a server reads (README "Topics": crop sets,
// requests, cancels, and, with security off, server infos and claims), one sample per field
// (each bad pattern in turn), then a good request. Each bad request must be rejected with a
// reason naming its field; the crop set with a bad field must not be stored (a request naming it
// is rejected: unknown crop set); a cancel with a bad reason still cancels; the good job is done.
// Prints a JSON summary; exit 0 when all of that holds.
int utf8(std::uint32_t domain) {
  namespace msg = winnow::msg;
  msg::use_loopback_unless_configured();
  winnow::dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  winnow::dds::DataWriter<msg::JobRequest> requests(participant, topics.request, msg::request_qos());
  winnow::dds::DataWriter<msg::CropParameterSet> sets(participant, topics.crop_set, msg::crop_set_qos());
  winnow::dds::DataWriter<msg::JobCancel> cancels(participant, topics.cancel, msg::cancel_qos());
  winnow::dds::DataWriter<msg::ServerInfo> infos(participant, topics.info, msg::server_info_qos());
  winnow::dds::DataWriter<msg::JobClaim> claims(participant, topics.claim, msg::claim_qos());
  winnow::dds::DataReader<msg::JobStatus> statuses(participant, topics.status, msg::status_qos());
  winnow::dds::WaitSet waitset(participant);
  winnow::dds::ReadCondition ready(statuses);
  waitset.attach(ready.handle(), 1);
  const auto start = std::chrono::steady_clock::now();
  while (requests.matched_readers() == 0 || sets.matched_readers() == 0 || cancels.matched_readers() == 0) {
    if (std::chrono::steady_clock::now() - start > winnow::probe::scaled(std::chrono::seconds(10))) {
      std::cerr << "no server\n";
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::size_t pattern = 0;
  const auto next_bad = [&] { return bad_utf8[pattern++ % bad_utf8.size()]; };
  std::map<std::string, int> sent;                 // topic → samples with a bad string
  std::map<std::string, std::string> expected;     // job id → state
  std::map<std::string, std::string> must_name;    // job id → text its reason must hold

  // Crop sets: one bad field each; then a request that names the set.
  const char* set_fields[] = {"set_id", "preset", "description", "crop.grain_radius_spread"};
  for (const std::string field : set_fields) {
    winnow::dds::Sample<msg::CropParameterSet> set;
    const std::string set_id = "utf8-set-" + field;
    msg::assign(set->set_id, field == "set_id" ? set_id + next_bad() : set_id);
    msg::assign(set->preset, field == "preset" ? next_bad() : "small");
    msg::assign(set->description, field == "description" ? "a set " + next_bad() : "a set");
    if (field == "crop.grain_radius_spread") msg::assign(set->crop.grain_radius_spread, next_bad());
    sets.write(*set);
    ++sent["CropParameterSet"];
  }
  // Requests: one bad field each (the job id too), and one naming each bad crop set.
  const char* request_fields[] = {"job_id", "preset", "crop_set_id", "owner", "crop.grain_radius_spread",
                                  "settings.lateral", "settings.bar_shape", "settings.normal_model", "settings.damping_model",
                                  "settings.fill_method"};
  const auto request = [&](const std::string& id, const std::string& field, const std::string& crop_set) {
    winnow::dds::Sample<msg::JobRequest> r;
    std::vector<msg::FieldProblem> problems;
    msg::from_json(good_document(), *r, problems);
    msg::assign(r->job_id, id);
    msg::assign(r->owner, field == "owner" ? next_bad() : "probe");
    msg::assign(r->crop_set_id, field == "crop_set_id" ? next_bad() : crop_set);
    if (field == "preset") msg::assign(r->preset, next_bad());
    if (field == "crop.grain_radius_spread") msg::assign(r->crop.grain_radius_spread, next_bad());
    if (field == "settings.lateral") msg::assign(r->settings.lateral, next_bad());
    if (field == "settings.bar_shape") msg::assign(r->settings.bar_shape, next_bad());
    if (field == "settings.normal_model") msg::assign(r->settings.normal_model, next_bad());
    if (field == "settings.damping_model") msg::assign(r->settings.damping_model, next_bad());
    if (field == "settings.fill_method") msg::assign(r->settings.fill_method, next_bad());
    requests.write(*r);
  };
  for (const std::string field : request_fields) {
    const std::string id = field == "job_id" ? "utf8-" + next_bad() : "utf8-" + field;
    request(id, field, "");
    ++sent["JobRequest"];
    expected[id] = "rejected";
    must_name[id] = field;
  }
  for (const std::string field : set_fields) {
    if (field == "set_id") continue;  // its id held the bad bytes: no request can name it
    const std::string id = "utf8-uses-set-" + field;
    request(id, "", "utf8-set-" + field);
    expected[id] = "rejected";
    must_name[id] = "unknown crop set";
  }
  // Cancels: a bad job id (ignored), and a bad reason for a queued job (it is cancelled anyway).
  {
    winnow::dds::Sample<msg::JobCancel> c;
    msg::assign(c->job_id, "utf8-" + next_bad());
    msg::assign(c->reason, "");
    cancels.write(*c);
    ++sent["JobCancel"];
    json doc = good_document();
    doc["settings"]["duration_s"] = 30.0;  // still running or queued when its cancel comes
    winnow::dds::Sample<msg::JobRequest> r;
    std::vector<msg::FieldProblem> problems;
    msg::from_json(doc, *r, problems);
    msg::assign(r->job_id, "utf8-cancelled");
    msg::assign(r->owner, "probe");
    msg::assign(r->crop_set_id, "");
    requests.write(*r);
    expected["utf8-cancelled"] = "cancelled";
    must_name["utf8-cancelled"] = "cancelled: x\\xFF";
  }
  // Server infos and claims, as a rogue peer would write them (every string field in turn).
  const char* info_fields[] = {"server_id", "host", "version", "state", "archive_dir", "crop_sets"};
  for (const std::string field : info_fields) {
    winnow::dds::Sample<msg::ServerInfo> info;
    msg::assign(info->server_id, field == "server_id" ? "utf8-peer-" + next_bad() : "utf8-peer-" + field);
    msg::assign(info->host, field == "host" ? next_bad() : "host");
    msg::assign(info->version, field == "version" ? next_bad() : "0");
    msg::assign(info->state, field == "state" ? next_bad() : "active");
    msg::assign(info->archive_dir, field == "archive_dir" ? next_bad() : "/nowhere");
    std::string bad_name = next_bad();
    char* names[] = {bad_name.data()};
    if (field == "crop_sets") {
      info->crop_sets._buffer = names;
      info->crop_sets._length = info->crop_sets._maximum = 1;
      info->crop_sets._release = false;
    }
    infos.write(*info);
    if (field == "crop_sets") info->crop_sets = {};  // borrowed: not freed with the sample
    ++sent["ServerInfo"];
  }
  for (const std::string field : {"job_id", "server_id"}) {
    winnow::dds::Sample<msg::JobClaim> claim;
    msg::assign(claim->job_id, field == "job_id" ? "utf8-" + next_bad() : "utf8-claimed");
    msg::assign(claim->server_id, field == "server_id" ? "utf8-peer-" + next_bad() : "utf8-peer");
    claim->state = winnow_msg_CLAIM_OWNER;
    claim->round = 1;
    claims.write(*claim);
    ++sent["JobClaim"];
  }
  // Then the cancel with a bad reason, once the job is surely accepted (its status is out).
  std::map<std::string, json> seen;
  const auto take = [&] {
    (void)waitset.wait(std::chrono::milliseconds(200));
    statuses.take([&](const msg::JobStatus& st, const dds_sample_info_t& info) {
      if (info.valid_data) seen[std::string(msg::text(st.job_id))] = msg::to_json(st);
    });
  };
  const auto deadline = std::chrono::steady_clock::now() + winnow::probe::scaled(std::chrono::seconds(60));
  while (!seen.contains("utf8-cancelled") && std::chrono::steady_clock::now() < deadline) take();
  {
    winnow::dds::Sample<msg::JobCancel> c;
    msg::assign(c->job_id, "utf8-cancelled");
    msg::assign(c->reason, "x\xff");
    cancels.write(*c);
    ++sent["JobCancel"];
  }
  // Last, a good job: the servers still run what is valid.
  request("utf8-good", "", "");
  expected["utf8-good"] = "done";
  const auto settled = [&] {
    for (const auto& [id, state] : expected) {
      if (!seen.contains(id) || seen[id]["state"] != state) return false;
    }
    return true;
  };
  while (!settled() && std::chrono::steady_clock::now() < deadline) take();
  int ok = 0;
  json wrong = json::array();
  for (const auto& [id, state] : expected) {
    const std::string shown_id = json(id).dump(-1, ' ', true, json::error_handler_t::replace);
    if (!seen.contains(id)) {
      wrong.push_back(shown_id + ": no status");
      continue;
    }
    const json& st = seen[id];
    const std::string reason = st.value("reason", std::string());
    if (st["state"] != state || (must_name.contains(id) && reason.find(must_name[id]) == std::string::npos)) {
      wrong.push_back(shown_id + ": " + st.dump(-1, ' ', true, json::error_handler_t::replace).substr(0, 400));
      continue;
    }
    ++ok;
  }
  json reasons;
  for (const auto& [id, st] : seen) {
    reasons[json(id).dump(-1, ' ', true, json::error_handler_t::replace)] = st.value("reason", std::string()).substr(0, 200);
  }
  const json summary{{"bad_samples_sent", sent}, {"requests_expected", expected.size()}, {"as_expected", ok},
                     {"wrong", wrong}, {"reasons", reasons}};
  std::cout << summary.dump(1, ' ', true, json::error_handler_t::replace) << "\n";
  return wrong.empty() ? 0 : 1;
}

// ------------------------------------------------------------------------------ cancel-early

// COUNT jobs (30 s of simulated time each: never done by themselves in this test), each
// cancelled right after its request is written (the two writes microseconds apart). Every job
// must end cancelled; prints a JSON summary (states, the request → cancel gaps); exit 0
// when all are cancelled.
int cancel_early(std::uint32_t domain, int count, const std::string& prefix) {
  namespace msg = winnow::msg;
  msg::use_loopback_unless_configured();
  winnow::dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  winnow::dds::DataWriter<msg::JobRequest> requests(participant, topics.request, msg::request_qos());
  winnow::dds::DataWriter<msg::JobCancel> cancels(participant, topics.cancel, msg::cancel_qos());
  winnow::dds::DataReader<msg::JobStatus> statuses(participant, topics.status, msg::status_qos());
  winnow::dds::WaitSet waitset(participant);
  winnow::dds::ReadCondition ready(statuses);
  waitset.attach(ready.handle(), 1);
  const auto start = std::chrono::steady_clock::now();
  while (requests.matched_readers() == 0 || cancels.matched_readers() == 0) {
    if (std::chrono::steady_clock::now() - start > winnow::probe::scaled(std::chrono::seconds(10))) {
      std::cerr << "no server\n";
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  json doc = good_document();
  doc["settings"]["duration_s"] = 30.0;
  std::vector<double> gaps_us;
  std::map<std::string, std::string> state_of;
  for (int i = 0; i < count; ++i) {
    const std::string id = prefix + "-" + std::to_string(i);
    winnow::dds::Sample<msg::JobRequest> r;
    std::vector<msg::FieldProblem> problems;
    msg::from_json(doc, *r, problems);
    msg::assign(r->job_id, id);
    msg::assign(r->owner, "probe");
    msg::assign(r->crop_set_id, "");
    winnow::dds::Sample<msg::JobCancel> c;
    msg::assign(c->job_id, id);
    msg::assign(c->reason, "cancel in the first millisecond");
    const auto t0 = std::chrono::steady_clock::now();
    requests.write(*r);
    cancels.write(*c);
    gaps_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    state_of[id] = "";
    // One pair at a time, each a few ms after the last: the server's workers are idle at each.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto deadline = std::chrono::steady_clock::now() + winnow::probe::scaled(std::chrono::seconds(60));
  const auto final_count = [&] {
    int n = 0;
    for (const auto& [id, state] : state_of) n += (state == "cancelled" || state == "done" || state == "failed" || state == "rejected");
    return n;
  };
  while (final_count() < count && std::chrono::steady_clock::now() < deadline) {
    (void)waitset.wait(std::chrono::milliseconds(200));
    statuses.take([&](const msg::JobStatus& st, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const std::string id(msg::text(st.job_id));
      if (state_of.contains(id)) state_of[id] = std::string(msg::to_string(st.state));
    });
  }
  std::map<std::string, int> states;
  json not_cancelled = json::array();
  for (const auto& [id, state] : state_of) {
    ++states[state.empty() ? "no final status" : state];
    if (state != "cancelled") not_cancelled.push_back(id + ": " + (state.empty() ? "no status" : state));
  }
  std::sort(gaps_us.begin(), gaps_us.end());
  const json summary{{"jobs", count}, {"states", states},
                     {"request_to_cancel_us", {{"median", gaps_us[gaps_us.size() / 2]}, {"max", gaps_us.back()}}},
                     {"not_cancelled", not_cancelled}};
  std::cout << summary.dump(1) << "\n";
  return not_cancelled.empty() ? 0 : 1;
}

// The JobClaim instances alive on the bus: a late reader gets every instance a writer still holds
// (transient-local), so after SECONDS the instances whose last state is alive are what every
// server keeps registered. Prints {"alive", "alive_by_state", "instances"}; exit 0.
int claims(std::uint32_t domain, double seconds) {
  namespace msg = winnow::msg;
  msg::use_loopback_unless_configured();
  winnow::dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  winnow::dds::DataReader<msg::JobClaim> reader(participant, topics.claim, msg::claim_qos());
  struct Instance {
    bool alive = false;
    std::string state;
  };
  std::map<std::string, Instance> instances;  // job id + NUL + server id → last news
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    reader.take([&](const msg::JobClaim& claim, const dds_sample_info_t& info) {
      auto& it = instances[std::string(msg::text(claim.job_id)) + '\0' + std::string(msg::text(claim.server_id))];
      it.alive = info.instance_state == DDS_IST_ALIVE;
      if (info.valid_data) {
        it.state = claim.state == winnow_msg_CLAIM_DONE      ? "done"
                   : claim.state == winnow_msg_CLAIM_OWNER   ? "owner"
                   : claim.state == winnow_msg_CLAIM_OFFERED ? "offered"
                                                             : "bid";
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::map<std::string, int> by_state;
  int alive = 0;
  for (const auto& [key, it] : instances) {
    if (!it.alive) continue;
    ++alive;
    ++by_state[it.state];
  }
  std::cout << json{{"alive", alive}, {"alive_by_state", by_state}, {"instances", instances.size()}}.dump() << "\n";
  return 0;
}

// Every distinct final status each job had on the bus while the probe listened (a status
// republished by a restarted server is the same "state@server" again). Listens until
// `stop_file` exists (the soak test creates it), then takes what is left and prints the JSON.
int finals(std::uint32_t domain, const std::string& stop_file) {
  namespace msg = winnow::msg;
  msg::use_loopback_unless_configured();
  winnow::dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  winnow::dds::DataReader<msg::JobStatus> statuses(participant, topics.status, msg::status_qos());
  std::map<std::string, std::set<std::string>> seen;
  const auto take = [&] {
    statuses.take([&](const msg::JobStatus& st, const dds_sample_info_t& info) {
      if (!info.valid_data || st.state == winnow_msg_JOB_QUEUED || st.state == winnow_msg_JOB_RUNNING) return;
      seen[std::string(msg::text(st.job_id))].insert(std::string(msg::to_string(st.state)) + "@" +
                                                     std::string(msg::text(st.server_id)));
    });
  };
  while (!std::ifstream(stop_file)) {
    take();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  take();
  std::cout << json(seen).dump() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 2 && args[0] == "archive-json") return archive_json(args[1]);
  if (args.size() == 4 && args[0] == "burst") {
    return burst(static_cast<std::uint32_t>(std::stoul(args[1])), std::stoi(args[2]), std::stoi(args[3]));
  }
  if (args.size() == 2 && args[0] == "utf8") return utf8(static_cast<std::uint32_t>(std::stoul(args[1])));
  if (args.size() == 4 && args[0] == "cancel-early") {
    return cancel_early(static_cast<std::uint32_t>(std::stoul(args[1])), std::stoi(args[2]), args[3]);
  }
  if (args.size() == 3 && args[0] == "finals") return finals(static_cast<std::uint32_t>(std::stoul(args[1])), args[2]);
  if (args.size() == 3 && args[0] == "claims") return claims(static_cast<std::uint32_t>(std::stoul(args[1])), std::stod(args[2]));
  if (args.size() == 4 && args[0] == "fuzz") {
    return winnow::probe::bus_fuzz(static_cast<std::uint32_t>(std::stoul(args[1])), std::stol(args[2]),
                                   std::stoull(args[3]));
  }
  if (args.size() == 3 && args[0] == "unauthenticated") {
    return winnow::probe::unauthenticated(static_cast<std::uint32_t>(std::stoul(args[1])), std::stod(args[2]));
  }
  if (args.size() == 4 && args[0] == "forge") {
    return winnow::probe::forge(static_cast<std::uint32_t>(std::stoul(args[1])), args[2], args[3]);
  }
  if (args.size() == 3 && args[0] == "rtt") {
    return winnow::probe::round_trip(static_cast<std::uint32_t>(std::stoul(args[1])), std::stoi(args[2]));
  }
  std::cerr << "usage: service_probe archive-json FILE | burst DOMAIN COUNT GOOD | utf8 DOMAIN | cancel-early DOMAIN COUNT PREFIX"
               " | claims DOMAIN SECONDS | finals DOMAIN STOP_FILE | fuzz DOMAIN SAMPLES SEED"
               " | unauthenticated DOMAIN SECONDS | forge DOMAIN JOB SERVER | rtt DOMAIN COUNT\n";
  return 2;
}
