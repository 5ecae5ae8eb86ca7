// SPDX-License-Identifier: MIT
#include "commands.hpp"

#include "exit_codes.hpp"
#include "terminal_plot.hpp"
#include "winnow/analysis/curve_fit.hpp"
#include "winnow/analysis/design.hpp"
#include "winnow/analysis/regression.hpp"
#include "winnow/archive/archive.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

namespace winnow::client {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

std::string text_of(const char* s) { return std::string(msg::text(s)); }

void say_no_server(const Options& options) {
  std::cerr << "winnow: no winnowd answered on DDS domain " << options.domain_id << " within " << options.timeout_s
            << " s. Start one (`winnowd --domain " << options.domain_id
            << "`), pass --domain, or point CYCLONEDDS_URI at the server's network (README \"Deployment\").\n";
}

std::optional<json> read_json_file(const std::string& path, std::vector<std::string>& errors) {
  std::ifstream in(path);
  if (!in) {
    errors.push_back("cannot open " + path);
    return std::nullopt;
  }
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    errors.push_back(path + ": not valid JSON: " + e.what());
    return std::nullopt;
  }
}

/// Builds the IDL request from a document; problems are appended.
void fill_request(const json& document, msg::JobRequest& request, std::vector<std::string>& errors) {
  std::vector<msg::FieldProblem> problems;
  msg::from_json(document, request, problems);
  for (const auto& p : problems) errors.push_back(p.message());
  if (request.job_id == nullptr) msg::assign(request.job_id, "");
  if (request.preset == nullptr) msg::assign(request.preset, "");
  if (request.crop_set_id == nullptr) msg::assign(request.crop_set_id, "");
  if (request.owner == nullptr) {
    const char* user = std::getenv("USER");
    msg::assign(request.owner, user ? user : "");
  }
  request.submitted_unix_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// Final status (or nullopt) of each job id seen on a status reader.
struct StatusBoard {
  std::map<std::string, json> latest;
  void take(const dds::DataReader<msg::JobStatus>& reader) {
    reader.take([&](const msg::JobStatus& s, const dds_sample_info_t& info) {
      if (info.valid_data) latest[text_of(s.job_id)] = msg::to_json(s);
    });
  }
  [[nodiscard]] const json* find(const std::string& id) const {
    auto it = latest.find(id);
    return it == latest.end() ? nullptr : &it->second;
  }
};

bool final_state(const json& status) {
  const std::string s = status.value("state", "");
  return s == "done" || s == "failed" || s == "cancelled" || s == "rejected";
}

std::string number(double x, int precision = 4) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream s;
  s << std::setprecision(precision) << x;
  return s.str();
}

std::string fit_summary(const json& result) {
  const json& f = result["fit"];
  auto value = [&](const char* key) { return f[key].is_number() ? number(f[key].get<double>()) : std::string("-"); };
  std::ostringstream out;
  out << "fit (" << f.value("model", "weibull") << ", S = 1 - exp(-a t^b)): a = " << value("a") << " ± "
      << value("a_stderr") << ", b = " << value("b") << " ± " << value("b_stderr") << ", R² = " << value("r2")
      << ", RMSE = " << value("rmse") << "\n"
      << "t_0.8 = " << value("t80_fit_s") << " s (fit), " << value("t80_raw_s") << " s (raw curve); "
      << result.value("points", 0) << " points; archive " << result.value("archive_path", "") << "\n";
  return out.str();
}

void print_status_line(const json& s) {
  std::cout << std::left << std::setw(38) << s.value("job_id", "") << std::setw(10) << s.value("state", "")
            << std::setw(11) << s.value("phase", "") << std::right << std::setw(5)
            << static_cast<int>(std::lround(100 * s.value("progress", 0.0))) << "%  sim " << std::setw(6)
            << number(s.value("simulated_s", 0.0), 3) << " s  wall " << std::setw(6) << number(s.value("wall_s", 0.0), 3)
            << " s  S " << std::setw(5) << number(s.value("separated_fraction", 0.0), 3) << "  " << s.value("server_id", "");
  const std::string reason = s.value("reason", "");
  if (!reason.empty()) std::cout << "  (" << reason << ")";
  std::cout << "\n";
}

/// Waits for the JobResult of one job; nullopt when the status says it ended without one or on timeout.
std::optional<json> wait_result(ClientBus& bus, const dds::DataReader<msg::JobResult>& results,
                                const dds::DataReader<msg::JobStatus>& statuses, StatusBoard& board,
                                const std::string& id, Clock::time_point deadline, bool with_curve) {
  std::optional<json> found;
  bus.wait_until(deadline, [&] {
    results.take([&](const msg::JobResult& r, const dds_sample_info_t& info) {
      if (info.valid_data && text_of(r.job_id) == id) found = msg::to_json(r, with_curve);
    });
    board.take(statuses);
    if (found) return true;
    const json* s = board.find(id);
    return s != nullptr && final_state(*s) && s->value("state", "") != "done";
  });
  return found;
}

}  // namespace

// -------------------------------------------------------------------------------- submit

json request_document(const SubmitArgs& args, std::vector<std::string>& errors) {
  json doc = json::object();
  if (!args.file.empty()) {
    if (auto file = read_json_file(args.file, errors)) doc = *file;
    if (!doc.is_object()) {
      errors.push_back(args.file + ": expected a JSON object");
      return doc;
    }
  }
  if (!args.preset.empty()) doc["preset"] = args.preset;
  if (!args.crop_set.empty()) doc["crop_set_id"] = args.crop_set;
  if (!args.owner.empty()) doc["owner"] = args.owner;
  if (args.priority_given) doc["priority"] = args.priority;
  if (!args.job_id.empty()) doc["job_id"] = args.job_id;
  for (const auto& assignment : args.sets) {
    const auto eq = assignment.find('=');
    const auto dot = assignment.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
      errors.push_back("--set " + assignment + ": expected crop.<field>=<value> or settings.<field>=<value>");
      continue;
    }
    const std::string section = assignment.substr(0, dot), field = assignment.substr(dot + 1, eq - dot - 1);
    const std::string value = assignment.substr(eq + 1);
    if (section != "crop" && section != "settings") {
      errors.push_back("--set " + assignment + ": the section is crop or settings");
      continue;
    }
    json parsed;
    try {
      parsed = json::parse(value);
    } catch (const json::parse_error&) {
      parsed = value;  // a bare word: a string ("periodic")
    }
    doc[section][field] = parsed;
  }
  if (!doc.contains("job_id")) doc["job_id"] = make_uuid();
  return doc;
}

int submit(const Options& options, const SubmitArgs& args) {
  std::vector<std::string> errors;
  json doc = request_document(args, errors);
  dds::Sample<msg::JobRequest> request;
  if (errors.empty()) fill_request(doc, *request, errors);
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << "winnow submit: " << e << "\n";
    std::cerr << "winnow submit: fix the job file or flags (fields are listed in README \"Client CLI\")\n";
    return exit_code::usage;
  }
  const std::string id = text_of(request->job_id);
  ClientBus bus(options);
  if (!args.crop_file.empty()) {
    const int rc = put_crop_set(options, args.crop_file);
    if (rc != exit_code::ok) return rc;
  }
  dds::DataReader<msg::JobStatus> statuses(bus.participant, bus.topics.status, msg::status_qos());
  dds::DataReader<msg::JobResult> results(bus.participant, bus.topics.result, msg::result_qos());
  bus.watch(statuses);
  bus.watch(results);
  dds::DataWriter<msg::JobRequest> writer(bus.participant, bus.topics.request, msg::request_qos());
  if (!bus.wait_for_reader(writer, bus.deadline(options.timeout_s))) {
    say_no_server(options);
    return exit_code::no_answer;
  }
  writer.write(*request);
  std::cout << id << std::endl;
  StatusBoard board;
  if (!bus.wait_until(bus.deadline(options.timeout_s), [&] {
        board.take(statuses);
        return board.find(id) != nullptr;
      })) {
    std::cerr << "winnow submit: the request was delivered but no server answered for job " << id << " within "
              << options.timeout_s << " s; check `winnow status " << id << "` later or the server log\n";
    return exit_code::no_answer;
  }
  const json first = *board.find(id);
  if (first.value("state", "") == "rejected") {
    std::cerr << "winnow submit: job " << id << " rejected: " << first.value("reason", "") << "\n";
    return exit_code::job_not_done;
  }
  if (args.watch) return watch(options, id, false);
  if (!args.wait) return exit_code::ok;
  auto found = wait_result(bus, results, statuses, board, id, Clock::time_point::max(), false);
  if (!found) {
    const json* s = board.find(id);
    std::cerr << "winnow submit: job " << id << " " << (s ? s->value("state", "") : "ended") << ": "
              << (s ? s->value("reason", "") : "") << "\n";
    return exit_code::job_not_done;
  }
  if (args.json) {
    std::cout << found->dump() << "\n";
  } else {
    std::cout << fit_summary(*found);
  }
  return found->value("state", "") == "done" ? exit_code::ok : exit_code::job_not_done;
}

int put_crop_set(const Options& options, const std::string& file) {
  std::vector<std::string> errors;
  auto doc = read_json_file(file, errors);
  dds::Sample<msg::CropParameterSet> set;
  if (doc) {
    if (!doc->is_object() || !doc->contains("set_id") || !(*doc)["set_id"].is_string()) {
      errors.push_back(file + ": expected {\"set_id\": \"name\", \"preset\": \"small\", \"crop\": {…}}");
    } else {
      msg::assign(set->set_id, (*doc)["set_id"].get<std::string>());
      msg::assign(set->preset, doc->value("preset", ""));
      msg::assign(set->description, doc->value("description", ""));
      std::vector<msg::FieldProblem> problems;
      msg::from_json(doc->value("crop", json::object()), set->crop, "crop", problems);
      for (const auto& [key, value] : doc->items()) {
        if (key != "set_id" && key != "preset" && key != "description" && key != "crop") {
          problems.push_back({key, "unknown field (expected set_id, preset, description, crop)"});
        }
      }
      for (const auto& p : problems) errors.push_back(p.message());
    }
  }
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << "winnow crop-set: " << e << "\n";
    return exit_code::usage;
  }
  ClientBus bus(options);
  dds::DataWriter<msg::CropParameterSet> writer(bus.participant, bus.topics.crop_set, msg::crop_set_qos());
  if (!bus.wait_for_reader(writer, bus.deadline(options.timeout_s))) {
    say_no_server(options);
    return exit_code::no_answer;
  }
  writer.write(*set);
  if (!writer.wait_for_acks(std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000)))) {
    std::cerr << "winnow crop-set: not every server acknowledged the set within " << options.timeout_s << " s\n";
    return exit_code::no_answer;
  }
  std::cerr << "crop set '" << text_of(set->set_id) << "' published\n";
  return exit_code::ok;
}

// ------------------------------------------------------------------------- status / list

namespace {
/// Collects the transient-local statuses: waits until a server matched and then a short settle.
StatusBoard collect_statuses(ClientBus& bus, const dds::DataReader<msg::JobStatus>& reader,
                             const std::vector<std::string>& wanted) {
  StatusBoard board;
  const bool matched = bus.wait_until(bus.deadline(bus.options().timeout_s), [&] { return reader.matched_writers() > 0; });
  if (!matched) return board;
  // Historical data follows the match at once on loopback; wait for the ids asked for, or 0.5 s.
  const auto settle = bus.deadline(wanted.empty() ? 0.5 : bus.options().timeout_s);
  bus.wait_until(settle, [&] {
    board.take(reader);
    if (wanted.empty()) return false;
    for (const auto& id : wanted) {
      if (!board.find(id)) return false;
    }
    return true;
  });
  board.take(reader);
  return board;
}
}  // namespace

int status(const Options& options, const std::vector<std::string>& job_ids, bool as_json) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> reader(bus.participant, bus.topics.status, msg::status_qos());
  bus.watch(reader);
  StatusBoard board = collect_statuses(bus, reader, job_ids);
  if (reader.matched_writers() == 0) {
    say_no_server(options);
    return exit_code::no_answer;
  }
  int rc = exit_code::ok;
  auto show = [&](const json& s) {
    if (as_json) {
      std::cout << s.dump() << "\n";
    } else {
      print_status_line(s);
    }
  };
  if (job_ids.empty()) {
    for (const auto& [id, s] : board.latest) show(s);
  } else {
    for (const auto& id : job_ids) {
      if (const json* s = board.find(id)) {
        show(*s);
      } else {
        std::cerr << "winnow status: no server knows job " << id << " (finished jobs are forgotten after the server's retention)\n";
        rc = exit_code::no_answer;
      }
    }
  }
  return rc;
}

int list(const Options& options, bool as_json) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> reader(bus.participant, bus.topics.status, msg::status_qos());
  dds::DataReader<msg::ServerInfo> servers(bus.participant, bus.topics.info, msg::server_info_qos());
  bus.watch(reader);
  StatusBoard board = collect_statuses(bus, reader, {});
  std::vector<json> infos;
  servers.take([&](const msg::ServerInfo& s, const dds_sample_info_t& info) {
    if (!info.valid_data || info.instance_state != DDS_IST_ALIVE) return;
    infos.push_back({{"server_id", text_of(s.server_id)}, {"host", text_of(s.host)}, {"pid", s.pid},
                     {"state", text_of(s.state)}, {"workers", s.workers}, {"threads_per_job", s.threads_per_job},
                     {"queue_length", s.queue_length}, {"running", s.running}, {"jobs_done", s.jobs_done},
                     {"archive_dir", text_of(s.archive_dir)}, {"version", text_of(s.version)}});
  });
  if (infos.empty() && reader.matched_writers() == 0) {
    say_no_server(options);
    return exit_code::no_answer;
  }
  if (as_json) {
    for (const auto& i : infos) std::cout << json{{"server", i}}.dump() << "\n";
    for (const auto& [id, s] : board.latest) std::cout << s.dump() << "\n";
    return exit_code::ok;
  }
  for (const auto& i : infos) {
    std::cout << "server " << i["server_id"].get<std::string>() << " on " << i["host"].get<std::string>() << " (pid "
              << i["pid"] << ", " << i["state"].get<std::string>() << "): " << i["running"] << "/" << i["workers"]
              << " workers busy, " << i["queue_length"] << " queued, " << i["jobs_done"] << " done, archive "
              << i["archive_dir"].get<std::string>() << "\n";
  }
  for (const auto& [id, s] : board.latest) print_status_line(s);
  return exit_code::ok;
}

// -------------------------------------------------------------------------------- watch

int watch(const Options& options, const std::string& id, bool plain) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> statuses(bus.participant, bus.topics.status, msg::status_qos());
  dds::DataReader<msg::SeparationSample> samples(bus.participant, bus.topics.sample, msg::sample_qos());
  dds::DataReader<msg::JobResult> results(bus.participant, bus.topics.result, msg::result_qos());
  bus.watch(statuses);
  bus.watch(samples);
  bus.watch(results);
  const bool tty = !plain && isatty(STDOUT_FILENO) == 1;
  std::vector<double> t, s;
  std::uint32_t expected_index = 0;
  bool gap = false;
  std::optional<json> status_json, result_json;
  int drawn_lines = 0;
  auto last_draw = Clock::now() - std::chrono::seconds(1);
  double t_max = 0.0;

  auto draw = [&](bool force) {
    if (!force && Clock::now() - last_draw < std::chrono::milliseconds(100)) return;
    last_draw = Clock::now();
    std::vector<std::string> lines;
    std::vector<double> fit_values;
    if (result_json && (*result_json)["fit"]["a"].is_number()) {
      const double a = (*result_json)["fit"]["a"].get<double>(), b = (*result_json)["fit"]["b"].get<double>();
      for (double x : t) fit_values.push_back(analysis::model_value(analysis::CurveModel::weibull, a, b, x));
    }
    const double span = std::max({t_max, t.empty() ? 0.0 : t.back(), 0.1});
    lines = plot_curve(t, s, fit_values, span);
    const json st = status_json.value_or(json::object());
    std::ostringstream bar;
    bar << progress_bar(st.value("progress", 0.0)) << "  " << st.value("state", "waiting") << " "
        << st.value("phase", "") << "  sim " << number(st.value("simulated_s", 0.0), 3) << " s  S "
        << number(s.empty() ? 0.0 : s.back(), 3);
    const double eta = st.value("eta_s", -1.0);
    if (eta >= 0 && st.value("state", "") == "running") bar << "  ETA " << number(eta, 3) << " s";
    if (gap) bar << "  (some samples missed; the final curve comes with the result)";
    lines.push_back(bar.str());
    if (tty) {
      if (drawn_lines > 0) std::cout << "\x1b[" << drawn_lines << "F";
      for (const auto& line : lines) std::cout << "\x1b[2K" << line << "\n";
      drawn_lines = static_cast<int>(lines.size());
      std::cout << std::flush;
    } else if (force) {
      for (const auto& line : lines) std::cout << line << "\n";
    } else {
      std::cout << lines.back() << "\n";
    }
  };

  const auto first_deadline = bus.deadline(options.timeout_s);
  bool finished = false;
  while (!finished) {
    const bool alive = bus.wait_until(status_json ? Clock::time_point::max() : first_deadline, [&] {
      bool changed = false;
      statuses.take([&](const msg::JobStatus& st, const dds_sample_info_t& info) {
        if (info.valid_data && text_of(st.job_id) == id) {
          status_json = msg::to_json(st);
          changed = true;
        }
      });
      samples.take([&](const msg::SeparationSample& batch, const dds_sample_info_t& info) {
        if (!info.valid_data || text_of(batch.job_id) != id) return;
        if (batch.first_index != expected_index && !t.empty()) gap = true;
        if (batch.first_index < expected_index) return;
        for (std::uint32_t i = 0; i < batch.t_s._length && i < batch.fraction._length; ++i) {
          t.push_back(batch.t_s._buffer[i]);
          s.push_back(batch.fraction._buffer[i]);
        }
        expected_index = batch.first_index + batch.t_s._length;
        changed = true;
      });
      results.take([&](const msg::JobResult& r, const dds_sample_info_t& info) {
        if (!info.valid_data || text_of(r.job_id) != id) return;
        result_json = msg::to_json(r, true);
        t.assign(r.t_s._buffer, r.t_s._buffer + r.t_s._length);
        s.assign(r.fraction._buffer, r.fraction._buffer + r.fraction._length);
        gap = false;
        changed = true;
      });
      return changed;
    });
    if (!alive) {
      std::cerr << "winnow watch: no server reports job " << id << " within " << options.timeout_s
                << " s; check the id with `winnow list`\n";
      return exit_code::no_answer;
    }
    if (status_json && t_max == 0.0) t_max = 0.0;
    if (result_json) finished = true;
    if (status_json && final_state(*status_json) && status_json->value("state", "") != "done") finished = true;
    if (!finished) draw(false);
  }
  draw(true);
  if (result_json) {
    std::cout << fit_summary(*result_json);
    return result_json->value("state", "") == "done" ? exit_code::ok : exit_code::job_not_done;
  }
  std::cerr << "winnow watch: job " << id << " " << status_json->value("state", "") << ": "
            << status_json->value("reason", "") << "\n";
  return exit_code::job_not_done;
}

// ------------------------------------------------------------------------ cancel / result

int cancel(const Options& options, const std::string& id, const std::string& reason) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> statuses(bus.participant, bus.topics.status, msg::status_qos());
  bus.watch(statuses);
  dds::DataWriter<msg::JobCancel> writer(bus.participant, bus.topics.cancel, msg::cancel_qos());
  if (!bus.wait_for_reader(writer, bus.deadline(options.timeout_s))) {
    say_no_server(options);
    return exit_code::no_answer;
  }
  dds::Sample<msg::JobCancel> request;
  msg::assign(request->job_id, id);
  msg::assign(request->reason, reason);
  writer.write(*request);
  StatusBoard board;
  const bool ended = bus.wait_until(bus.deadline(options.timeout_s), [&] {
    board.take(statuses);
    const json* s = board.find(id);
    return s != nullptr && final_state(*s);
  });
  const json* s = board.find(id);
  if (!ended || s == nullptr) {
    std::cerr << "winnow cancel: no final state for job " << id << " within " << options.timeout_s
              << " s; the cancel stays on the bus while this process runs — check `winnow status " << id << "`\n";
    return exit_code::no_answer;
  }
  std::cout << id << " " << s->value("state", "") << "\n";
  return s->value("state", "") == "cancelled" ? exit_code::ok : exit_code::job_not_done;
}

int result(const Options& options, const std::string& id, bool as_json, bool with_curve, bool wait) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> statuses(bus.participant, bus.topics.status, msg::status_qos());
  dds::DataReader<msg::JobResult> results(bus.participant, bus.topics.result, msg::result_qos());
  bus.watch(statuses);
  bus.watch(results);
  StatusBoard board;
  auto found = wait_result(bus, results, statuses, board, id,
                           wait ? Clock::time_point::max() : bus.deadline(options.timeout_s), as_json || with_curve);
  if (!found) {
    const json* s = board.find(id);
    if (s == nullptr) {
      std::cerr << "winnow result: no server reports job " << id << " within " << options.timeout_s << " s\n";
      return exit_code::no_answer;
    }
    std::cerr << "winnow result: job " << id << " is " << s->value("state", "")
              << (final_state(*s) ? ": " + s->value("reason", "")
                                  : " (" + number(100 * s->value("progress", 0.0), 3) +
                                        "%); wait with `winnow result --wait " + id + "` or `winnow watch " + id + "`")
              << "\n";
    return final_state(*s) ? exit_code::job_not_done : exit_code::no_answer;
  }
  if (as_json) {
    std::cout << found->dump() << "\n";
  } else {
    std::cout << "job " << id << " " << found->value("state", "") << " on " << found->value("server_id", "") << " in "
              << number(found->value("wall_s", 0.0), 3) << " s (" << found->value("steps", 0) << " steps, dt "
              << number(found->value("dt_s", 0.0), 3) << " s)\n"
              << fit_summary(*found);
    if (with_curve) {
      const auto& c = (*found)["curve"];
      for (std::size_t i = 0; i < c["t_s"].size(); ++i) std::cout << c["t_s"][i] << "," << c["fraction"][i] << "\n";
    }
  }
  return found->value("state", "") == "done" ? exit_code::ok : exit_code::job_not_done;
}

int export_curve(const Options& options, const std::string& id, const std::string& format, const std::string& archive_file,
                 const std::string& output) {
  if (format != "csv" && format != "json") {
    std::cerr << "winnow export: --format is csv or json\n";
    return exit_code::usage;
  }
  json out;
  if (!archive_file.empty()) {
    try {
      std::filesystem::path path = archive_file;
      if (std::filesystem::is_directory(path)) path = archive::archive_path(path, id);
      const auto record = archive::read_archive(path);
      out = {{"job_id", record.job_id},
             {"source", path.string()},
             {"fit", {{"model", record.fit.model}, {"a", record.fit.a}, {"b", record.fit.b}, {"r2", record.fit.r2},
                      {"rmse", record.fit.rmse}, {"t80_fit_s", record.fit.t80_fit_s}, {"t80_raw_s", record.fit.t80_raw_s}}},
             {"crop", json::parse(record.crop_json)},
             {"settings", json::parse(record.settings_json)},
             {"curve", {{"t_s", record.t_s}, {"fraction", record.fraction}}}};
    } catch (const std::exception& e) {
      std::cerr << "winnow export: " << e.what() << "\n";
      return exit_code::bus_error;
    }
  } else {
    ClientBus bus(options);
    dds::DataReader<msg::JobStatus> statuses(bus.participant, bus.topics.status, msg::status_qos());
    dds::DataReader<msg::JobResult> results(bus.participant, bus.topics.result, msg::result_qos());
    bus.watch(results);
    StatusBoard board;
    auto found = wait_result(bus, results, statuses, board, id, bus.deadline(options.timeout_s), true);
    if (!found) {
      std::cerr << "winnow export: no result for job " << id
                << " on the bus; pass --archive <file or folder> to read the archive instead\n";
      return exit_code::no_answer;
    }
    out = *found;
    out["source"] = "bus";
  }
  std::ofstream file;
  if (!output.empty()) {
    file.open(output);
    if (!file) {
      std::cerr << "winnow export: cannot write " << output << "\n";
      return exit_code::bus_error;
    }
  }
  std::ostream& stream = output.empty() ? std::cout : file;
  if (format == "json") {
    stream << out.dump(2) << "\n";
  } else {
    stream << "t_s,S\n" << std::setprecision(17);
    const auto& c = out["curve"];
    for (std::size_t i = 0; i < c["t_s"].size(); ++i) {
      stream << c["t_s"][i].get<double>() << "," << c["fraction"][i].get<double>() << "\n";
    }
  }
  return exit_code::ok;
}

// --------------------------------------------------------------------------------- batches

namespace {

/// Submits a batch of request documents and collects their outcomes, in order. Outcomes are
/// JSON: the result (with curve when asked) or {"error": reason}. `on_ready(i)` is called in
/// index order as soon as outcome i and all before it are known.
class Batch {
 public:
  Batch(const Options& options, bool with_curve) : m_bus(options), m_with_curve(with_curve),
        m_statuses(m_bus.participant, m_bus.topics.status, msg::status_qos()),
        m_results(m_bus.participant, m_bus.topics.result, msg::result_qos()),
        m_writer(m_bus.participant, m_bus.topics.request, msg::request_qos()) {
    m_bus.watch(m_statuses);
    m_bus.watch(m_results);
  }

  bool connect() { return m_bus.wait_for_reader(m_writer, m_bus.deadline(m_bus.options().timeout_s)); }

  /// Adds a document; an error instead makes the outcome at once.
  void add(const json& doc) {
    std::vector<std::string> errors;
    dds::Sample<msg::JobRequest> request;
    if (doc.is_object()) fill_request(doc, *request, errors);
    else errors.emplace_back("expected a JSON object");
    m_outcomes.emplace_back();
    if (!errors.empty()) {
      std::string joined;
      for (const auto& e : errors) joined += (joined.empty() ? "" : "; ") + e;
      m_outcomes.back() = json{{"error", joined}};
      return;
    }
    const std::string id = text_of(request->job_id);
    m_index[id] = m_outcomes.size() - 1;
    m_writer.write(*request);
  }
  void add_error(const std::string& error) { m_outcomes.emplace_back(json{{"error", error}}); }

  template <class OnReady>
  void wait_all(OnReady on_ready) {
    m_bus.wait_until(Clock::time_point::max(), [&] {
      m_results.take([&](const msg::JobResult& r, const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        auto it = m_index.find(text_of(r.job_id));
        if (it != m_index.end() && !m_outcomes[it->second]) m_outcomes[it->second] = msg::to_json(r, m_with_curve);
      });
      m_board.take(m_statuses);
      for (const auto& [id, index] : m_index) {
        if (m_outcomes[index]) continue;
        const json* s = m_board.find(id);
        if (s && final_state(*s) && s->value("state", "") != "done") {
          m_outcomes[index] = json{{"job_id", id}, {"error", s->value("state", "") + ": " + s->value("reason", "")}};
        }
      }
      while (m_next < m_outcomes.size() && m_outcomes[m_next]) on_ready(m_next++);
      return m_next == m_outcomes.size();
    });
  }
  const json& outcome(std::size_t i) const { return *m_outcomes[i]; }

 private:
  ClientBus m_bus;
  bool m_with_curve;
  dds::DataReader<msg::JobStatus> m_statuses;
  dds::DataReader<msg::JobResult> m_results;
  dds::DataWriter<msg::JobRequest> m_writer;
  StatusBoard m_board;
  std::vector<std::optional<json>> m_outcomes;
  std::map<std::string, std::size_t> m_index;
  std::size_t m_next = 0;
};

json eval_line(const json& outcome, std::size_t line) {
  if (outcome.contains("error")) {
    json out{{"line", line}, {"error", outcome["error"]}};
    if (outcome.contains("job_id")) out["job_id"] = outcome["job_id"];
    return out;
  }
  const json& f = outcome["fit"];
  return json{{"line", line},          {"job_id", outcome["job_id"]}, {"state", outcome["state"]},
              {"a", f["a"]},           {"b", f["b"]},                 {"r2", f["r2"]},
              {"rmse", f["rmse"]},     {"t80_fit_s", f["t80_fit_s"]}, {"t80_raw_s", f["t80_raw_s"]},
              {"curve", outcome["curve"]}, {"archive_path", outcome["archive_path"]}};
}

}  // namespace

int eval(const Options& options, const std::string& preset, const std::string& settings_file, int /*parallel*/) {
  json base_settings = json::object();
  if (!settings_file.empty()) {
    std::vector<std::string> errors;
    auto doc = read_json_file(settings_file, errors);
    if (!doc) {
      std::cerr << "winnow eval: " << errors.front() << "\n";
      return exit_code::usage;
    }
    base_settings = *doc;
  }
  Batch batch(options, true);
  if (!batch.connect()) {
    say_no_server(options);
    return exit_code::no_answer;
  }
  const std::string run = make_uuid().substr(0, 8);
  std::string line;
  std::size_t n = 0;
  while (std::getline(std::cin, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      batch.add_error("empty line");
      continue;
    }
    json parsed;
    try {
      parsed = json::parse(line);
    } catch (const json::parse_error& e) {
      batch.add_error(std::string("not valid JSON: ") + e.what());
      continue;
    }
    if (!parsed.is_object()) {
      batch.add_error("expected a JSON object (a crop set, or {\"crop\": …, \"settings\": …})");
      continue;
    }
    // A line is a crop set, or a whole job document when it has "crop" or "settings".
    json doc = (parsed.contains("crop") || parsed.contains("settings") || parsed.contains("preset"))
                   ? parsed
                   : json{{"crop", parsed}};
    if (!doc.contains("preset") && !preset.empty()) doc["preset"] = preset;
    if (!base_settings.empty()) {
      json settings = base_settings;
      if (doc.contains("settings")) settings.update(doc["settings"]);
      doc["settings"] = settings;
    }
    if (!doc.contains("job_id")) doc["job_id"] = "eval-" + run + "-" + std::to_string(n);
    batch.add(doc);
  }
  bool all_ok = true;
  batch.wait_all([&](std::size_t i) {
    const json out = eval_line(batch.outcome(i), i + 1);
    all_ok = all_ok && !out.contains("error");
    std::cout << out.dump() << std::endl;
  });
  return all_ok ? exit_code::ok : exit_code::job_not_done;
}


// ---------------------------------------------------------------------------- sweep / analyse

namespace {

analysis::Design design_from_json(const json& d, std::vector<std::string>& errors) {
  analysis::Design design;
  const std::string kind = d.value("kind", "full_factorial");
  if (kind == "full_factorial") design.kind = analysis::DesignKind::full_factorial;
  else if (kind == "fractional_factorial") design.kind = analysis::DesignKind::fractional_factorial;
  else if (kind == "plackett_burman") design.kind = analysis::DesignKind::plackett_burman;
  else if (kind == "latin_hypercube") design.kind = analysis::DesignKind::latin_hypercube;
  else errors.push_back("design.kind = " + kind + ": expected full_factorial, fractional_factorial, plackett_burman or latin_hypercube");
  for (const auto& f : d.value("factors", json::array())) {
    analysis::Factor factor;
    factor.name = f.value("name", "");
    factor.low = f.value("low", 0.0);
    factor.high = f.value("high", 1.0);
    factor.levels = f.value("levels", 2);
    design.factors.push_back(factor);
  }
  design.generators = d.value("generators", std::vector<std::string>{});
  design.run_count = d.value("run_count", 0);
  design.lhs_centred = d.value("lhs_centred", false);
  design.seed = d.value("seed", std::uint64_t{1});
  design.centre_points = d.value("centre_points", 0);
  design.replicates = d.value("replicates", 1);
  design.base_seed = d.value("base_seed", std::uint64_t{1});
  for (const auto& e : analysis::design_errors(design)) errors.push_back(e);
  return design;
}

}  // namespace

int sweep(const Options& options, const std::string& design_file, const std::string& output, bool as_json) {
  std::vector<std::string> errors;
  auto file = read_json_file(design_file, errors);
  analysis::Design design;
  std::vector<analysis::DesignRun> runs;
  if (file) {
    if (!file->is_object() || !file->contains("design")) errors.push_back(design_file + ": expected {\"design\": {…}, \"base\": {job document}}");
    else design = design_from_json((*file)["design"], errors);
    if (errors.empty()) runs = analysis::expand(design);
  }
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << "winnow sweep: " << e << "\n";
    return exit_code::usage;
  }
  const json base = file->value("base", json::object());
  Batch batch(options, false);
  if (!batch.connect()) {
    say_no_server(options);
    return exit_code::no_answer;
  }
  const std::string tag = make_uuid().substr(0, 8);
  std::vector<std::string> ids;
  for (const auto& run : runs) {
    json doc = base;
    for (const auto& [name, value] : run.values) {
      if (name.rfind("settings.", 0) == 0) doc["settings"][name.substr(9)] = value;
      else if (name == "straw_segments") doc["crop"][name] = static_cast<int>(std::lround(value));
      else doc["crop"][name.rfind("crop.", 0) == 0 ? name.substr(5) : name] = value;
    }
    doc["settings"]["seed"] = run.seed;
    ids.push_back("sweep-" + tag + "-" + std::to_string(run.index));
    doc["job_id"] = ids.back();
    batch.add(doc);
  }
  std::cerr << "winnow sweep: " << runs.size() << " jobs submitted\n";
  json sweep_doc{{"design", (*file)["design"]}, {"base", base}, {"runs", json::array()}};
  std::vector<std::string> names;
  for (const auto& f : design.factors) names.push_back(f.name);
  sweep_doc["factors"] = names;
  if (!as_json) {
    std::cout << "run";
    for (const auto& n : names) std::cout << "," << n;
    std::cout << ",seed,job_id,state,a,b,r2,t80_fit_s,t80_raw_s\n";
  }
  bool all_done = true;
  batch.wait_all([&](std::size_t i) {
    const json& outcome = batch.outcome(i);
    const auto& run = runs[i];
    json row{{"index", run.index}, {"coded", run.coded}, {"values", run.values}, {"seed", run.seed},
             {"centre", run.centre}, {"job_id", ids[i]}};
    if (outcome.contains("error")) {
      row["state"] = "error";
      row["error"] = outcome["error"];
      all_done = false;
    } else {
      row["state"] = outcome["state"];
      row["fit"] = outcome["fit"];
    }
    sweep_doc["runs"].push_back(row);
    if (as_json) {
      std::cout << row.dump() << std::endl;
    } else {
      std::cout << run.index;
      for (const auto& n : names) std::cout << "," << run.values.at(n);
      std::cout << "," << run.seed << "," << ids[i] << "," << row["state"].get<std::string>();
      for (const char* k : {"a", "b", "r2", "t80_fit_s", "t80_raw_s"}) {
        std::cout << "," << (row.contains("fit") && row["fit"][k].is_number() ? number(row["fit"][k].get<double>(), 6) : "");
      }
      std::cout << std::endl;
    }
  });
  if (!output.empty()) {
    std::ofstream out(output);
    out << sweep_doc.dump(1) << "\n";
    if (!out) {
      std::cerr << "winnow sweep: cannot write " << output << "\n";
      return exit_code::bus_error;
    }
  }
  return all_done ? exit_code::ok : exit_code::job_not_done;
}

int analyse(const Options& /*options*/, const std::string& sweep_file, const std::string& response, bool as_json) {
  std::vector<std::string> errors;
  auto doc = read_json_file(sweep_file, errors);
  if (!doc || !doc->contains("runs") || !doc->contains("factors")) {
    std::cerr << "winnow analyse: " << (errors.empty() ? sweep_file + ": not a sweep file (write one with `winnow sweep -o`)" : errors.front()) << "\n";
    return exit_code::usage;
  }
  static const std::set<std::string> responses{"t80_raw_s", "t80_fit_s", "t50_fit_s", "t90_fit_s", "a", "b", "r2", "rmse"};
  if (!responses.contains(response)) {
    std::cerr << "winnow analyse: --response is one of t80_raw_s, t80_fit_s, t50_fit_s, t90_fit_s, a, b, r2, rmse\n";
    return exit_code::usage;
  }
  const auto names = (*doc)["factors"].get<std::vector<std::string>>();
  std::vector<std::vector<double>> rows;
  std::vector<double> y;
  std::size_t skipped = 0;
  for (const auto& run : (*doc)["runs"]) {
    if (run.value("state", "") != "done" || !run["fit"][response].is_number()) {
      ++skipped;
      continue;
    }
    rows.push_back(run["coded"].get<std::vector<double>>());
    y.push_back(run["fit"][response].get<double>());
  }
  if (rows.size() < names.size() + 2) {
    std::cerr << "winnow analyse: only " << rows.size() << " runs have a " << response << " (" << skipped
              << " without); need at least " << names.size() + 2
              << " — longer runs (settings.duration_s) let the curve reach 0.8, or analyse a or b\n";
    return exit_code::job_not_done;
  }
  Eigen::MatrixXd coded(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(names.size()));
  Eigen::VectorXd response_values(static_cast<Eigen::Index>(y.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < names.size(); ++j) coded(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
    response_values(static_cast<Eigen::Index>(i)) = y[i];
  }
  const auto report = analysis::sensitivity_analysis(coded, names, response_values);
  json out{{"response", response}, {"runs", rows.size()}, {"skipped", skipped}, {"ranking", json::array()}, {"models", json::array()}};
  for (const auto& e : report.ranking) {
    out["ranking"].push_back({{"factor", e.factor}, {"coefficient", e.coefficient}, {"effect", e.effect},
                              {"std_error", e.std_error}, {"t", e.t_value}, {"p", e.p_value}});
  }
  for (const auto& m : report.selected) {
    json terms = json::array();
    for (std::size_t i = 0; i < m.fit.terms.size(); ++i) {
      terms.push_back({{"term", m.fit.terms[i]}, {"coefficient", m.fit.coefficients(static_cast<Eigen::Index>(i))},
                       {"std_error", m.fit.std_errors(static_cast<Eigen::Index>(i))}});
    }
    out["models"].push_back({{"criterion", analysis::criterion_name(m.criterion)}, {"method", m.method},
                             {"value", m.value}, {"r2", m.fit.r2}, {"terms", terms}});
  }
  if (as_json) {
    std::cout << out.dump(1) << "\n";
    return exit_code::ok;
  }
  std::cout << "sensitivity of " << response << " over " << rows.size() << " runs (" << skipped << " skipped)\n"
            << "ranking (effect = change from low to high):\n";
  for (const auto& e : report.ranking) {
    std::cout << "  " << std::left << std::setw(28) << e.factor << std::right << " effect " << std::setw(12) << number(e.effect)
              << "  ± " << std::setw(10) << number(2 * e.std_error) << "  p " << number(e.p_value, 3) << "\n";
  }
  for (const auto& m : out["models"]) {
    std::cout << m["criterion"].get<std::string>() << " (" << m["method"].get<std::string>() << "): ";
    for (const auto& t : m["terms"]) std::cout << t["term"].get<std::string>() << "=" << number(t["coefficient"].get<double>()) << " ";
    std::cout << " R²=" << number(m["r2"].get<double>(), 3) << "\n";
  }
  return exit_code::ok;
}

}  // namespace winnow::client
