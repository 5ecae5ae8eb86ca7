// SPDX-License-Identifier: MIT
// submit, crop-set, status, list, watch, cancel, result, eval: the commands that talk to servers over DDS.
#include "bus_commands.hpp"

#include "exit_codes.hpp"
#include "job_batch.hpp"
#include "job_document.hpp"
#include "status_board.hpp"
#include "terminal_plot.hpp"
#include "text_format.hpp"
#include "winnow/analysis/curve_fit.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <variant>

namespace winnow::client {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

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
  const JobReaders readers(bus);
  auto writer = bus.open_writer(bus.topics.request, msg::request_qos());
  if (!writer) return exit_code::no_answer;
  writer->write(*request);
  std::cout << id << std::endl;
  StatusBoard board;
  if (!bus.wait_until(bus.deadline(options.timeout_s), [&] {
        board.take(readers.statuses);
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
  // The server's plan on acceptance: the preset, the bodies, the simulated time and its estimate
  // of the wall time (a job meant to take a minute must not quietly take two hours).
  std::cerr << "winnow submit: job " << id << " " << first.value("state", "") << " on "
            << first.value("server_id", "?") << ": " << first.value("reason", "") << "\n";
  if (args.watch) return watch(options, id, false);
  if (!args.wait) return exit_code::ok;
  auto found = wait_result(bus, readers, board, id, Clock::time_point::max(), false);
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
  auto writer = bus.open_writer(bus.topics.crop_set, msg::crop_set_qos());
  if (!writer) return exit_code::no_answer;
  writer->write(*set);
  if (!writer->wait_for_acks(std::chrono::milliseconds(static_cast<long>(options.timeout_s * 1000)))) {
    std::cerr << "winnow crop-set: not every server acknowledged the set within " << options.timeout_s << " s\n";
    return exit_code::no_answer;
  }
  std::cerr << "crop set '" << text_of(set->set_id) << "' published\n";
  return exit_code::ok;
}

// ------------------------------------------------------------------------- status / list

namespace {
/// Collects the transient-local statuses: reaches a server (nullopt when none answered, already
/// said) and then waits a short settle.
std::optional<StatusBoard> collect_statuses(ClientBus& bus, const dds::DataReader<msg::JobStatus>& reader,
                                            const std::vector<std::string>& wanted) {
  if (!bus.reach_server(reader)) return std::nullopt;
  StatusBoard board;
  // Historical data follows the match at once on loopback; wait for the ids asked for, or --settle
  // (a slow link or a sanitized build may need more than its default).
  const auto settle = bus.deadline(wanted.empty() ? bus.options().settle_s : bus.options().timeout_s);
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

int status(const Options& options, const std::vector<std::string>& job_ids, const JobFilter& filter, bool as_json) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> reader(bus.participant, bus.topics.status, msg::status_qos());
  bus.watch(reader);
  const auto board = collect_statuses(bus, reader, job_ids);
  if (!board) return exit_code::no_answer;
  int rc = exit_code::ok;
  auto show = [&](const json& s) {
    if (!filter.matches_status(s)) return;
    if (as_json) {
      std::cout << s.dump() << "\n";
    } else {
      print_status_line(s);
    }
  };
  if (job_ids.empty()) {
    for (const auto& [id, s] : board->latest) show(s);
  } else {
    for (const auto& id : job_ids) {
      if (const json* s = board->find(id)) {
        show(*s);
      } else {
        std::cerr << "winnow status: no server knows job " << id << " (finished jobs are forgotten after the server's retention)\n";
        rc = exit_code::no_answer;
      }
    }
  }
  return rc;
}

int list(const Options& options, const JobFilter& filter, bool as_json) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> reader(bus.participant, bus.topics.status, msg::status_qos());
  dds::DataReader<msg::ServerInfo> servers(bus.participant, bus.topics.info, msg::server_info_qos());
  bus.watch(reader);
  const auto board = collect_statuses(bus, reader, {});
  if (!board) return exit_code::no_answer;
  std::vector<json> infos;
  servers.take([&](const msg::ServerInfo& s, const dds_sample_info_t& info) {
    if (!info.valid_data || info.instance_state != DDS_IST_ALIVE) return;
    infos.push_back({{"server_id", text_of(s.server_id)}, {"host", text_of(s.host)}, {"pid", s.pid},
                     {"state", text_of(s.state)}, {"workers", s.workers}, {"threads_per_job", s.threads_per_job},
                     {"queue_length", s.queue_length}, {"running", s.running}, {"jobs_done", s.jobs_done},
                     {"archive_dir", text_of(s.archive_dir)}, {"version", text_of(s.version)}});
  });
  if (as_json) {
    for (const auto& i : infos) std::cout << json{{"server", i}}.dump() << "\n";
    for (const auto& [id, s] : board->latest) {
      if (filter.matches_status(s)) std::cout << s.dump() << "\n";
    }
    return exit_code::ok;
  }
  for (const auto& i : infos) {
    std::cout << "server " << i["server_id"].get<std::string>() << " on " << i["host"].get<std::string>() << " (pid "
              << i["pid"] << ", " << i["state"].get<std::string>() << "): " << i["running"] << "/" << i["workers"]
              << " workers busy, " << i["queue_length"] << " queued, " << i["jobs_done"] << " done, archive "
              << i["archive_dir"].get<std::string>() << "\n";
  }
  for (const auto& [id, s] : board->latest) {
    if (filter.matches_status(s)) print_status_line(s);
  }
  return exit_code::ok;
}

// -------------------------------------------------------------------------------- watch

int watch(const Options& options, const std::string& id, bool plain, bool as_json) {
  ClientBus bus(options);
  const JobReaders readers(bus);
  dds::DataReader<msg::SeparationSample> samples(bus.participant, bus.topics.sample, msg::sample_qos());
  bus.watch(samples);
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
    if (as_json) {
      // One line per update, flushed: a program reads the feedback as it comes.
      const json st = status_json.value_or(json::object());
      json line{{"job_id", id},
                {"state", st.value("state", "waiting")},
                {"phase", st.value("phase", "")},
                {"progress", st.value("progress", 0.0)},
                {"simulated_s", st.value("simulated_s", 0.0)},
                {"eta_s", st.value("eta_s", -1.0)},
                {"S", s.empty() ? 0.0 : s.back()},
                {"points", s.size()}};
      if (gap) line["missed_samples"] = true;
      std::cout << line.dump(-1, ' ', false, json::error_handler_t::replace) << std::endl;
      return;
    }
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
      readers.statuses.take([&](const msg::JobStatus& st, const dds_sample_info_t& info) {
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
      readers.results.take([&](const msg::JobResult& r, const dds_sample_info_t& info) {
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
    if (status_json && ended_without_result(*status_json)) finished = true;
    if (!finished) draw(false);
  }
  draw(true);
  if (result_json) {
    if (as_json) {
      std::cout << json{{"result", *result_json}}.dump(-1, ' ', false, json::error_handler_t::replace) << std::endl;
    } else {
      std::cout << fit_summary(*result_json);
    }
    return result_json->value("state", "") == "done" ? exit_code::ok : exit_code::job_not_done;
  }
  std::cerr << "winnow watch: job " << id << " " << status_json->value("state", "") << ": "
            << status_json->value("reason", "") << "\n";
  return exit_code::job_not_done;
}

// ------------------------------------------------------------------------ cancel / result

int cancel(const Options& options, const std::vector<std::string>& ids, const std::string& reason) {
  ClientBus bus(options);
  dds::DataReader<msg::JobStatus> statuses(bus.participant, bus.topics.status, msg::status_qos());
  bus.watch(statuses);
  auto writer = bus.open_writer(bus.topics.cancel, msg::cancel_qos());
  if (!writer) return exit_code::no_answer;
  for (const auto& id : ids) {
    dds::Sample<msg::JobCancel> request;
    msg::assign(request->job_id, id);
    msg::assign(request->reason, reason);
    writer->write(*request);
  }
  StatusBoard board;
  bus.wait_until(bus.deadline(options.timeout_s), [&] {
    board.take(statuses);
    for (const auto& id : ids) {
      const json* s = board.find(id);
      if (s == nullptr || !final_state(*s)) return false;
    }
    return true;
  });
  int rc = exit_code::ok;
  for (const auto& id : ids) {
    const json* s = board.find(id);
    if (s == nullptr || !final_state(*s)) {
      std::cerr << "winnow cancel: no final state for job " << id << " within " << options.timeout_s
                << " s; the cancel stays on the bus while this process runs — check `winnow status " << id << "`\n";
      rc = std::max(rc, exit_code::no_answer);
      continue;
    }
    std::cout << id << " " << s->value("state", "") << "\n";
    if (s->value("state", "") != "cancelled") rc = std::max(rc, exit_code::job_not_done);
  }
  return rc;
}

int result(const Options& options, const std::string& id, bool as_json, bool with_curve, bool wait) {
  ClientBus bus(options);
  const JobReaders readers(bus);
  StatusBoard board;
  auto found = wait_result(bus, readers, board, id,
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
      for (std::size_t i = 0; i < c["t_s"].size(); ++i) std::cout << c["t_s"][i] << "," << c["S"][i] << "\n";
    }
  }
  return found->value("state", "") == "done" ? exit_code::ok : exit_code::job_not_done;
}

// -------------------------------------------------------------------------------- eval
// A stream: stdin is read on its own thread while the jobs run, each result line is written (and
// flushed) as soon as it and every earlier line are done, so a caller can write one set, read its
// answer and decide the next (an optimiser's ask–tell loop).

namespace {

/// Lines of stdin, read on a thread of their own; each new line (and the end) triggers `wake`.
class LineReader {
 public:
  explicit LineReader(const dds::GuardCondition& wake) : m_thread([this, &wake] { read(wake); }) {}
  ~LineReader() { m_thread.join(); }  // returns once stdin ends (eval waits for that anyway)
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  /// Moves the lines read so far into `out`; true once stdin has ended and all were taken.
  bool take(std::deque<std::string>& out) {
    std::lock_guard lock(m_mutex);
    while (!m_lines.empty()) {
      out.push_back(std::move(m_lines.front()));
      m_lines.pop_front();
    }
    return m_ended;
  }

 private:
  void read(const dds::GuardCondition& wake) {
    std::string line;
    while (std::getline(std::cin, line)) {
      {
        std::lock_guard lock(m_mutex);
        m_lines.push_back(std::move(line));
      }
      wake.trigger();
    }
    {
      std::lock_guard lock(m_mutex);
      m_ended = true;
    }
    wake.trigger();
  }

  std::mutex m_mutex;
  std::deque<std::string> m_lines;
  bool m_ended = false;
  std::thread m_thread;  // last: starts once the members above exist
};

constexpr std::size_t max_line_bytes = 1 << 20;  // a job document is a few kB; 1 MiB is far beyond any

/// One input line as a job document, or the reason it is not one.
std::variant<json, std::string> eval_document(const std::string& line, const std::string& preset,
                                              const json& base_settings) {
  if (line.size() > max_line_bytes) return "line of " + std::to_string(line.size()) + " bytes: expected at most 1 MiB";
  if (line.find_first_not_of(" \t\r") == std::string::npos) return std::string("empty line");
  json parsed;
  try {
    parsed = json::parse(line);
  } catch (const json::exception& e) {  // bad syntax, invalid UTF-8, a number beyond double
    return std::string("not valid JSON: ") + e.what();
  }
  if (!parsed.is_object()) return std::string("expected a JSON object (a crop set, or {\"crop\": …, \"settings\": …})");
  // A line is a crop set, or a whole job document when it has "crop", "settings" or "preset".
  json doc = (parsed.contains("crop") || parsed.contains("settings") || parsed.contains("preset")) ? parsed
                                                                                                   : json{{"crop", parsed}};
  if (!doc.contains("preset") && !preset.empty()) doc["preset"] = preset;
  if (!base_settings.empty()) {
    if (doc.contains("settings") && !doc["settings"].is_object()) return std::string("settings: expected a JSON object");
    json settings = base_settings;
    if (doc.contains("settings")) settings.update(doc["settings"]);
    doc["settings"] = settings;
  }
  return doc;
}

}  // namespace

json eval_line(const json& outcome, std::size_t line) {
  if (outcome.contains("error")) {
    json out{{"line", line}, {"error", outcome["error"]}};
    if (outcome.contains("job_id")) out["job_id"] = outcome["job_id"];
    return out;
  }
  return json{{"line", line},       {"job_id", outcome["job_id"]}, {"state", outcome["state"]},
              {"fit", outcome["fit"]}, {"curve", outcome["curve"]},   {"archive_path", outcome["archive_path"]}};
}

int eval(const Options& options, const std::string& preset, const std::string& settings_file, int parallel) {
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
  JobBatch batch(options, true);
  if (!batch.connect()) return exit_code::no_answer;
  const std::string run = make_uuid().substr(0, 8);
  std::deque<std::string> waiting;  // read, not yet submitted (--parallel full)
  std::size_t n = 0;
  bool all_ok = true;
  LineReader reader(batch.bus().wake);
  batch.bus().wait_until(std::chrono::steady_clock::time_point::max(), [&] {
    (void)batch.bus().wake.take_triggered();
    const bool ended = reader.take(waiting);
    while (!waiting.empty() && (parallel <= 0 || batch.in_flight() < static_cast<std::size_t>(parallel))) {
      ++n;
      auto doc = eval_document(waiting.front(), preset, base_settings);
      waiting.pop_front();
      if (auto* reason = std::get_if<std::string>(&doc)) {
        batch.add_error(*reason);
        continue;
      }
      json& d = std::get<json>(doc);
      if (!d.contains("job_id")) d["job_id"] = "eval-" + run + "-" + std::to_string(n);
      try {
        batch.add(d);
      } catch (const std::exception& e) {  // a document the request mapping cannot hold
        batch.add_error(std::string("cannot submit this line: ") + e.what());
      }
    }
    const bool all_handed_on = batch.hand_on_ready([&](std::size_t i) {
      const json out = eval_line(batch.outcome(i), i + 1);
      all_ok = all_ok && !out.contains("error");
      // Strings from the bus may be anything: bad UTF-8 is replaced, never a reason to stop.
      std::cout << out.dump(-1, ' ', false, json::error_handler_t::replace) << std::endl;  // endl: flushed
    });
    return ended && waiting.empty() && all_handed_on;
  });
  return all_ok ? exit_code::ok : exit_code::job_not_done;
}

}  // namespace winnow::client
