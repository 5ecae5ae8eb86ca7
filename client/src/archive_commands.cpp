// SPDX-License-Identifier: MIT
// export and compare: the commands that read HDF5 job archives (archive_commands.hpp).
#include "archive_commands.hpp"

#include "exit_codes.hpp"
#include "status_board.hpp"
#include "text_format.hpp"
#include "winnow/analysis/comparison.hpp"
#include "winnow/analysis/fit_json.hpp"
#include "winnow/archive/archive.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

namespace winnow::client {

using nlohmann::json;

// -------------------------------------------------------------------------------- export

namespace {

// The archived summary (NaN = not defined; an archive before the logistic fit reads it NaN with
// "not in this archive"), for the one fit object of every output.
analysis::CurveSummary curve_summary(const archive::FitRecord& fit) {
  analysis::CurveSummary summary;
  summary.t50_raw_s = analysis::defined(fit.t50_raw_s);
  summary.t80_raw_s = analysis::defined(fit.t80_raw_s);
  summary.t90_raw_s = analysis::defined(fit.t90_raw_s);
  summary.weibull = analysis::curve_fit_of(fit, analysis::CurveModel::weibull, fit.message);
  summary.logistic = analysis::curve_fit_of(fit.logistic, analysis::CurveModel::logistic, fit.logistic.message);
  return summary;
}

}  // namespace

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
             {"fit", analysis::fit_json(curve_summary(record.fit))},
             {"crop", json::parse(record.crop_json)},
             {"settings", json::parse(record.settings_json)},
             {"curve", {{"t_s", record.t_s}, {"S", record.fraction}}}};
    } catch (const std::exception& e) {
      std::cerr << "winnow export: " << e.what() << "\n";
      return exit_code::bus_error;
    }
  } else {
    ClientBus bus(options);
    const JobReaders readers(bus);
    StatusBoard board;
    auto found = wait_result(bus, readers, board, id, bus.deadline(options.timeout_s), true);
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
      stream << c["t_s"][i].get<double>() << "," << c["S"][i].get<double>() << "\n";
    }
  }
  return exit_code::ok;
}

// ------------------------------------------------------------------------------- compare
// A measured curve (CSV t,S) against archived simulated curves (DESIGN §2.4).

namespace {

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

}  // namespace

int compare(const std::string& measured_file, std::vector<std::string> job_ids, const std::string& sweep_file,
            const std::string& archive_dir, double tolerance, bool as_json) {
  analysis::SampledCurve measured;
  try {
    std::ifstream in(measured_file);
    if (!in) {
      std::cerr << "winnow compare: cannot open " << measured_file << "\n";
      return exit_code::usage;
    }
    std::ostringstream text;
    text << in.rdbuf();
    measured = analysis::parse_curve_csv(text.str());
  } catch (const std::exception& e) {
    std::cerr << "winnow compare: " << measured_file << ": " << e.what() << "\n";
    return exit_code::usage;
  }
  if (!sweep_file.empty()) {
    std::ifstream in(sweep_file);
    json sweep;
    try {
      sweep = json::parse(in);
      for (const auto& run : sweep.at("runs")) {
        if (run.value("state", "") == "done") job_ids.push_back(run.at("job_id").get<std::string>());
      }
    } catch (const std::exception& e) {
      std::cerr << "winnow compare: " << sweep_file << " is not a sweep file written by `winnow sweep -o`: " << e.what() << "\n";
      return exit_code::usage;
    }
  }
  if (job_ids.empty()) {
    std::cerr << "winnow compare: name at least one job id, or --sweep with finished runs\n";
    return exit_code::usage;
  }

  std::vector<analysis::SampledCurve> simulated;
  json per_job = json::array();
  for (const auto& id : job_ids) {
    const auto path = archive::archive_path(archive_dir, id);
    try {
      const auto record = archive::read_archive(path);
      analysis::SampledCurve curve{record.t_s, record.fraction};
      const auto c = analysis::compare_curves(measured, curve);
      per_job.push_back({{"job_id", id}, {"rmse", c.rmse}, {"max_abs_deviation", c.max_abs_deviation},
                         {"t_at_max_deviation_s", c.t_at_max_deviation_s},
                         {"t80_measured_s", optional_number(c.t80_measured_s)},
                         {"t80_simulated_s", optional_number(c.t80_simulated_s)},
                         {"t80_difference_s", optional_number(c.t80_difference_s)},
                         {"points_outside_simulated_span", c.points_outside_simulated_span}});
      simulated.push_back(std::move(curve));
    } catch (const std::exception& e) {
      std::cerr << "winnow compare: job " << id << ": " << e.what() << " (is " << path.string()
                << " there? pass --archive <folder>)\n";
      return exit_code::bus_error;
    }
  }
  const auto envelope = analysis::envelope_check(measured, simulated, tolerance);
  // The jobs as seed replicates of one model: mean and 95 % interval of each figure.
  auto figure = [&per_job](const char* key) {
    std::vector<double> values;
    for (const auto& j : per_job) values.push_back(j[key].is_number() ? j[key].get<double>() : std::nan(""));
    return replicate_json(values);
  };
  const json replicates{{"rmse", figure("rmse")}, {"t80_simulated_s", figure("t80_simulated_s")},
                        {"t80_difference_s", figure("t80_difference_s")}};
  json out{{"measured", measured_file}, {"jobs", per_job}, {"replicates", replicates},
           {"envelope", {{"inside", envelope.inside}, {"fraction_inside", envelope.fraction_inside},
                         {"points", envelope.points}, {"curves", simulated.size()}, {"tolerance", tolerance}}}};
  if (envelope.first_outside) {
    out["envelope"]["first_outside_t_s"] = measured.t_s[*envelope.first_outside];
  }
  if (as_json) {
    std::cout << out.dump() << "\n";
  } else {
    std::cout << "job_id,rmse,max_abs_deviation,t80_measured_s,t80_simulated_s,t80_difference_s\n";
    for (const auto& j : per_job) {
      std::cout << j["job_id"].get<std::string>() << "," << j["rmse"] << "," << j["max_abs_deviation"] << ","
                << j["t80_measured_s"] << "," << j["t80_simulated_s"] << "," << j["t80_difference_s"] << "\n";
    }
    if (per_job.size() > 1) {
      std::cout << "over the " << per_job.size() << " jobs as seed replicates: RMSE " << replicate_text(replicates["rmse"])
                << "; t_0.8 simulated " << replicate_text(replicates["t80_simulated_s"]) << " s; t_0.8 difference "
                << replicate_text(replicates["t80_difference_s"]) << " s\n";
    }
    std::cout << "measured curve " << (envelope.inside ? "inside" : "outside") << " the envelope of "
              << simulated.size() << " simulated curve(s): " << envelope.points_inside << "/" << envelope.points
              << " points inside";
    if (envelope.first_outside) std::cout << ", first outside at t = " << measured.t_s[*envelope.first_outside] << " s";
    std::cout << "\n";
  }
  return exit_code::ok;
}

// -------------------------------------------------------------------------------- history

int history(const std::string& archive_dir, const JobFilter& filter, bool as_json) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(archive_dir, ec)) {
    std::cerr << "winnow history: --archive " << archive_dir << ": not a folder (the servers' archive_dir)\n";
    return exit_code::usage;
  }
  if (!filter.state.empty() && filter.state != "done") {
    std::cerr << "winnow history: the archive holds done jobs only (--state " << filter.state
              << " matches none; `winnow status --state " << filter.state << "` asks the servers)\n";
    return exit_code::ok;
  }
  struct Row {
    std::int64_t finished_ns;
    json value;
  };
  std::vector<Row> rows;
  std::size_t skipped = 0;
  for (const auto& entry : fs::directory_iterator(archive_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || name.starts_with('.') || entry.path().extension() != ".h5") continue;
    try {
      const auto record = archive::read_archive(entry.path());
      json request = json::object();
      try {
        request = json::parse(record.request_json);
      } catch (const json::exception&) {
      }
      const std::string owner = request.is_object() ? request.value("owner", std::string()) : std::string();
      const std::int64_t finished = parse_utc(record.finished_utc).value_or(0);
      if (!filter.matches("done", owner, finished)) continue;
      auto finite = [](double v) { return std::isfinite(v) ? json(v) : json(); };
      rows.push_back({finished,
                      {{"job_id", record.job_id},
                       {"finished_utc", record.finished_utc},
                       {"owner", owner},
                       {"preset", request.is_object() ? request.value("preset", std::string()) : std::string()},
                       {"server_id", record.server_id},
                       {"wall_s", record.wall_s},
                       {"steps", record.steps},
                       {"a", finite(record.fit.a)},
                       {"b", finite(record.fit.b)},
                       {"converged", record.fit.converged},
                       {"t80_raw_s", finite(record.fit.t80_raw_s)},
                       {"archive_path", entry.path().string()}}});
    } catch (const std::exception& e) {
      std::cerr << "winnow history: skipped " << entry.path().string() << ": " << e.what() << "\n";
      ++skipped;
    }
  }
  std::sort(rows.begin(), rows.end(), [](const Row& x, const Row& y) { return x.finished_ns < y.finished_ns; });
  if (!as_json) {
    std::cout << std::left << std::setw(22) << "finished (UTC)" << std::setw(38) << "job" << std::setw(12) << "owner"
              << std::setw(9) << "preset" << std::setw(10) << "wall s" << std::setw(10) << "a" << std::setw(8) << "b"
              << "t80 raw s\n";
  }
  for (const auto& row : rows) {
    const json& v = row.value;
    if (as_json) {
      std::cout << v.dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
      continue;
    }
    auto cell = [](const json& x) { return x.is_number() ? number(x.get<double>(), 4) : std::string("-"); };
    // An archive's strings can be anything: bad bytes as U+FFFD, control characters escaped.
    auto printable = [](const json& x) {
      const std::string quoted = x.dump(-1, ' ', false, json::error_handler_t::replace);
      return quoted.substr(1, quoted.size() - 2);
    };
    std::cout << std::left << std::setw(22) << v["finished_utc"].get<std::string>() << std::setw(38)
              << v["job_id"].get<std::string>() << std::setw(12) << printable(v["owner"]) << std::setw(9)
              << v["preset"].get<std::string>() << std::setw(10) << cell(v["wall_s"]) << std::setw(10) << cell(v["a"])
              << std::setw(8) << cell(v["b"]) << cell(v["t80_raw_s"]) << "\n";
  }
  if (!as_json) std::cerr << "winnow history: " << rows.size() << " job(s)" << (skipped ? ", " + std::to_string(skipped) + " unreadable file(s) skipped" : "") << "\n";
  return exit_code::ok;
}

}  // namespace winnow::client
