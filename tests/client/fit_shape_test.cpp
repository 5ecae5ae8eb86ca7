// SPDX-License-Identifier: MIT
// One shape of the fit object (issue 12): winnow-run's result line, the bus result (`winnow
// result --json`, `watch`), each `eval` line and `winnow export --format json` (from an archive)
// write the same object, with the keys the README's "The fit object" lists, for a curve that
// separates, a flat one ("no separation": not converged, with the reason) and one too short to fit
// (no fit at all: the same keys, numbers null). Fed the same curve, the four are equal, number for
// number: the server's summary (job_runner's fit_record, archived and sent on the bus) is
// winnow-run's (analysis::summarize_curve), and every path writes it with one function.
#include "archive_commands.hpp"
#include "bus_commands.hpp"
#include "bus.hpp"  // server/src: the server's JobResult fit (fit_sample)

#include "winnow/archive/archive.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/runner/runner.hpp"
#include "winnow/server/job_runner.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

namespace winnow::client {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The README's list ("The fit object").
const std::set<std::string> fit_keys = {"model",     "a",         "b",         "a_stderr",  "b_stderr",
                                        "r2",        "rmse",      "t50_fit_s", "t80_fit_s", "t90_fit_s",
                                        "converged", "message",   "t50_raw_s", "t80_raw_s", "t90_raw_s",
                                        "weibull",   "logistic"};
const std::set<std::string> model_keys = {"a",         "b",         "a_stderr",  "b_stderr",  "r2",       "rmse",
                                          "t50_fit_s", "t80_fit_s", "t90_fit_s", "converged", "message"};

std::set<std::string> keys(const json& object) {
  std::set<std::string> out;
  for (const auto& [key, value] : object.items()) out.insert(key);
  return out;
}

struct Curve {
  std::string name;
  std::vector<double> t_s, fraction;
};

// S = 1 − exp(−0.3 t²) on 0…3 s (separates, t_0.8 = 2.32 s); S = 0 on 0…2 s (the flat curve of
// examples/jobs/tiny.json before issue 12); two points (fit_curve needs three).
std::vector<Curve> curves() {
  Curve separates{"separates", {}, {}}, flat{"flat", {}, {}}, short_curve{"short", {0.0, 0.01}, {0.0, 0.0}};
  for (int i = 0; i <= 300; ++i) {
    separates.t_s.push_back(0.01 * i);
    separates.fraction.push_back(1.0 - std::exp(-0.3 * std::pow(0.01 * i, 2.0)));
  }
  for (int i = 0; i <= 200; ++i) {
    flat.t_s.push_back(0.01 * i);
    flat.fraction.push_back(0.0);
  }
  return {separates, flat, short_curve};
}

json runner_fit(const Curve& c) {
  const experiment::ExperimentConfig config = *experiment::preset("small");
  experiment::ExperimentResult result;
  for (std::size_t i = 0; i < c.t_s.size(); ++i) result.curve.push_back({c.t_s[i], c.fraction[i]});
  std::istringstream lines(runner::result_lines(config, result, 1.0));
  json last;
  for (std::string line; std::getline(lines, line);) last = json::parse(line);
  EXPECT_EQ(last["type"], "result");
  return last["fit"];
}

TEST(FitShape, EveryOutputWritesTheSameFitObject) {
  const fs::path dir = fs::temp_directory_path() / ("winnow-fit-shape-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  for (const Curve& c : curves()) {
    SCOPED_TRACE(c.name);
    const json run = runner_fit(c);

    archive::JobRecord record;
    record.job_id = "fit-shape-" + c.name;
    record.t_s = c.t_s;
    record.fraction = c.fraction;
    record.fit = server::fit_record(c.t_s, c.fraction);
    record.crop_json = record.settings_json = "{}";

    std::string id = record.job_id, empty;
    msg::JobResult r{};
    r.job_id = id.data();
    r.state = winnow_msg_JOB_DONE;
    r.reason = empty.data();
    r.server_id = empty.data();
    r.archive_path = empty.data();
    msg::borrow(r.t_s, record.t_s.data(), record.t_s.size());
    msg::borrow(r.fraction, record.fraction.data(), record.fraction.size());
    r.fit = server::fit_sample(record.fit, record.fit);
    r.logistic_fit = server::fit_sample(record.fit.logistic, record.fit);
    const json outcome = msg::to_json(r, true);
    const json bus = outcome["fit"];
    const json eval = eval_line(outcome, 1)["fit"];

    archive::write_archive(dir, record);
    const fs::path exported = dir / (c.name + ".json");
    ASSERT_EQ(export_curve(Options{}, record.job_id, "json", dir.string(), exported.string()), 0);
    const json from_archive = json::parse(std::ifstream(exported))["fit"];

    for (const auto& [path, fit] : {std::pair{"winnow-run", &run}, std::pair{"result", &bus},
                                    std::pair{"eval", &eval}, std::pair{"export", &from_archive}}) {
      SCOPED_TRACE(path);
      EXPECT_EQ(keys(*fit), fit_keys) << fit->dump();
      EXPECT_EQ(keys(fit->value("weibull", json::object())), model_keys) << fit->dump();
      EXPECT_EQ(keys(fit->value("logistic", json::object())), model_keys) << fit->dump();
      EXPECT_EQ(*fit, run) << fit->dump() << "\nwinnow-run: " << run.dump();
    }
    if (c.name == "separates") {
      EXPECT_EQ(run["converged"], true);
      EXPECT_NEAR(run["a"].get<double>(), 0.3, 1e-6);  // the exact Weibull curve's a
      EXPECT_NEAR(run["t80_raw_s"].get<double>(), std::sqrt(std::log(5.0) / 0.3), 0.01);  // one 10 ms sample
    } else {
      // No fit to report: not converged, the reason said, no number pretending to be one.
      EXPECT_EQ(run["converged"], false);
      EXPECT_NE(run["message"].get<std::string>(), "");
      EXPECT_TRUE(run["t80_fit_s"].is_null());
      EXPECT_TRUE(run["t80_raw_s"].is_null());
      if (c.name == "flat") {
        EXPECT_EQ(run["message"].get<std::string>().rfind("no separation", 0), 0u) << run["message"];
      }
      EXPECT_TRUE(run["a"].is_null());  // NaN in the fit: null in JSON, never a number
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace winnow::client
