// SPDX-License-Identifier: MIT
// request_mapping.cpp: a request resolves to a ValidExperiment or to errors naming the field, and
// the server's body limit counts what the experiment builds (experiment::body_count).
// job_runner.cpp: fit_record() is analysis::summarize_curve(), the summary winnow-run writes.
#include "winnow/analysis/curve_summary.hpp"
#include "winnow/config/experiment_json.hpp"
#include "winnow/experiment/fields.hpp"
#include "winnow/server/job_runner.hpp"
#include "winnow/server/request_mapping.hpp"
#include "winnow/server/server_config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

namespace winnow::server {
namespace {

using nlohmann::json;
using experiment::number_text;

const std::map<std::string, json> no_sets;

bool mentions(const std::vector<std::string>& errors, const std::string& text) {
  for (const auto& e : errors) {
    if (e.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(RequestMapping, ValidRequestGivesTheCheckedConfig) {
  ServerConfig limits;
  const json request = {{"preset", "small"}, {"settings", {{"seed", 7u}}}};
  const Resolution r = resolve_request(request, no_sets, limits);
  ASSERT_TRUE(r.errors.empty()) << r.errors.front();
  ASSERT_TRUE(r.experiment.has_value());
  EXPECT_EQ(r.experiment->settings().seed, 7u);
  EXPECT_EQ(r.experiment->crop().straw_length_m, experiment::preset("small")->crop.straw_length_m);
}

TEST(RequestMapping, AJobTakesItsCropSetsPresetUnlessItNamesOne) {
  // issue 12, defect 2: a set made over "small" is a small job, settings included.
  ServerConfig limits;
  const std::map<std::string, json> sets{{"short", {{"preset", "small"}, {"crop", {{"straw_length_m", 0.06}}}}}};
  const auto small = *experiment::preset("small");
  const auto large = *experiment::preset("default");
  Resolution r = resolve_request({{"crop_set_id", "short"}}, sets, limits);
  ASSERT_TRUE(r.errors.empty()) << r.errors.front();
  EXPECT_EQ(r.preset, "small");
  EXPECT_EQ(r.preset_from, "short");
  EXPECT_EQ(r.experiment->settings().box_length_x_m, small.settings.box_length_x_m);
  EXPECT_EQ(r.experiment->settings().duration_s, small.settings.duration_s);
  EXPECT_EQ(r.experiment->crop().straw_length_m, 0.06);
  // Named by the request, the request's preset is the base of the settings; the set's crop fields
  // still lie over its own preset's crop.
  r = resolve_request({{"preset", "default"}, {"crop_set_id", "short"}}, sets, limits);
  ASSERT_TRUE(r.errors.empty()) << r.errors.front();
  EXPECT_EQ(r.preset, "default");
  EXPECT_EQ(r.preset_from, "");
  EXPECT_EQ(r.experiment->settings().duration_s, large.settings.duration_s);
  EXPECT_EQ(r.experiment->crop().straw_segments, small.crop.straw_segments);
}

TEST(RequestMapping, WithoutAPresetEveryFieldIsRequiredAndToldInOneLine) {
  ServerConfig limits;
  Resolution r = resolve_request({{"settings", {{"duration_s", 1.0}}}}, no_sets, limits);
  ASSERT_EQ(r.errors.size(), 1u);
  // Every crop and settings field but the one given.
  std::size_t fields = 0;
  const experiment::ExperimentConfig any;
  experiment::visit_fields(any.crop, [&](const char*, const auto&) { ++fields; });
  experiment::visit_fields(any.settings, [&](const char*, const auto&) { ++fields; });
  EXPECT_TRUE(mentions(r.errors, "preset: none named, so every field is required, and " + std::to_string(fields - 1) +
                                     " are missing"))
      << r.errors[0];
  EXPECT_TRUE(mentions(r.errors, "name a preset (default, small)")) << r.errors[0];
  EXPECT_FALSE(r.experiment.has_value());
  // Every field given (the shipped small.json has no preset): as winnow-run reads it.
  const auto full = config::to_json(*experiment::preset("small"));
  r = resolve_request(full, no_sets, limits);
  EXPECT_TRUE(r.errors.empty()) << r.errors.front();
  EXPECT_EQ(r.preset, "");
  // A set without a preset gives the crop; the settings must then all be there.
  const std::map<std::string, json> bare{{"bare", {{"crop", full["crop"]}}}};
  r = resolve_request({{"crop_set_id", "bare"}, {"settings", full["settings"]}}, bare, limits);
  EXPECT_TRUE(r.errors.empty()) << r.errors.front();
  r = resolve_request({{"crop_set_id", "bare"}}, bare, limits);
  EXPECT_TRUE(mentions(r.errors, "nor by crop set \"bare\"")) << r.errors.front();
  // A set without a preset that lacks a crop field, under a job without one: missing, unless the
  // request gives it inline (the default preset's value is not taken silently).
  json partial = full["crop"];
  partial.erase("straw_length_m");
  const std::map<std::string, json> thin{{"thin", {{"crop", partial}}}};
  r = resolve_request({{"crop_set_id", "thin"}, {"settings", full["settings"]}}, thin, limits);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_TRUE(mentions(r.errors, "1 are missing (crop_set[thin].crop.straw_length_m)")) << r.errors.front();
  r = resolve_request({{"crop_set_id", "thin"}, {"crop", {{"straw_length_m", 0.08}}}, {"settings", full["settings"]}}, thin, limits);
  EXPECT_TRUE(r.errors.empty()) << r.errors.front();
}

TEST(RequestMapping, InvalidRequestGivesErrorsAndNoConfig) {
  ServerConfig limits;
  const Resolution r = resolve_request({{"preset", "small"}, {"crop", {{"straw_wall_m", 0.01}}}}, no_sets, limits);
  EXPECT_FALSE(r.experiment.has_value());
  EXPECT_TRUE(mentions(r.errors, "crop.straw_wall_m"));
}

TEST(RequestMapping, BodyLimitCountsWhatTheExperimentBuilds) {
  ServerConfig limits;
  const auto count = experiment::body_count(*experiment::preset("small"));  // 757 bodies
  limits.max_bodies = static_cast<double>(count.bodies());
  EXPECT_TRUE(resolve_request({{"preset", "small"}}, no_sets, limits).errors.empty());
  limits.max_bodies = static_cast<double>(count.bodies() - 1);
  const Resolution r = resolve_request({{"preset", "small"}}, no_sets, limits);
  EXPECT_FALSE(r.experiment.has_value());
  EXPECT_TRUE(mentions(r.errors, std::to_string(count.kernels) + " grains and " + std::to_string(count.straws) +
                                     " straws exceed this server's max_bodies = 756"))
      << (r.errors.empty() ? "" : r.errors.front());
}

TEST(RequestMapping, SimulatedTimeLimitIsNamed) {
  ServerConfig limits;
  limits.max_simulated_s = 1.0;
  const Resolution r = resolve_request({{"preset", "small"}}, no_sets, limits);
  EXPECT_FALSE(r.experiment.has_value());
  EXPECT_TRUE(mentions(r.errors, "settings.duration_s: settle_s + agitation_s + duration_s = 5.4 s"));
}

// --- the step budget and the snapshot limits (issue 10, defect 3)

// examples/jobs/tiny.json, the service tests' job, read from the source tree.
json tiny_job() {
  std::ifstream in(WINNOW_SOURCE_DIR "/examples/jobs/tiny.json");
  if (!in) throw std::runtime_error(WINNOW_SOURCE_DIR "/examples/jobs/tiny.json: cannot open");
  return json::parse(in);
}

class NullSink final : public JobSink {
 public:
  void on_progress(const ProgressReport&) override {}
  void on_points(std::uint32_t, std::span<const double>, std::span<const double>) override {}
};

TEST(RequestMapping, TinyTimeStepIsRefusedByTheStepBudget) {
  // The request: dt_s = 1e-12 s is valid for the engine, and ~1e13 steps.
  ServerConfig limits;
  json request = {{"preset", "small"}, {"settings", {{"dt_s", 1e-12}}}};
  const Resolution r = resolve_request(request, no_sets, limits);
  EXPECT_FALSE(r.experiment.has_value());
  EXPECT_TRUE(mentions(r.errors, "settings.dt_s = 1e-12 s")) << (r.errors.empty() ? "" : r.errors.front());
  EXPECT_TRUE(mentions(r.errors, "over this server's max_steps = 1e+08"));
  // The shipped experiments fit the default budget.
  for (const char* name : {"small", "default"}) {
    EXPECT_TRUE(resolve_request({{"preset", name}}, no_sets, limits).errors.empty()) << name;
  }
}

TEST(RequestMapping, StepBudgetAndSnapshotBytesAreWhatTheJobRuns) {
  // The budget counts the steps run_experiment takes and the snapshot size what it holds: run the
  // tiny job with the settling never at rest (it runs all of settle_s) and two snapshots, then the
  // same request must pass with max_steps = the steps it took and fail with one less, and pass
  // with max_snapshot_bytes = the bytes of its snapshots and fail with one less.
  json request = tiny_job();
  // (> 0 is required; no bed 0.05 s after it was laid is that still, so the settling runs to settle_s)
  request["settings"]["settle_kinetic_energy_per_body_j"] = 1e-300;
  request["settings"]["snapshot_times_s"] = {0.05, 0.1};
  ServerConfig limits;
  const Resolution r = resolve_request(request, no_sets, limits);
  ASSERT_TRUE(r.experiment) << r.errors.front();
  NullSink sink;
  const RunOutcome outcome = run_job(*r.experiment, sink, std::stop_token{}, std::chrono::seconds(10));
  ASSERT_FALSE(outcome.cancelled);
  double held = 0.0;
  for (const auto& snapshot : outcome.record.snapshots) {
    held += 8.0 * static_cast<double>(3 * snapshot.sphere_positions_m.size() + snapshot.sphere_radii_m.size() +
                                      3 * snapshot.straw_nodes_m.size() + snapshot.straw_offsets.size()) +
            16.0;  // time_s, box_z_m
  }
  ASSERT_EQ(outcome.record.snapshots.size(), 2u);
  limits.max_steps = static_cast<double>(outcome.record.steps);
  limits.max_snapshot_bytes = held;
  EXPECT_TRUE(resolve_request(request, no_sets, limits).errors.empty()) << outcome.record.steps << " steps";
  limits.max_steps = static_cast<double>(outcome.record.steps - 1);
  const Resolution over_steps = resolve_request(request, no_sets, limits);
  EXPECT_TRUE(mentions(over_steps.errors, number_text(static_cast<double>(outcome.record.steps)) + " steps, over"))
      << (over_steps.errors.empty() ? "accepted" : over_steps.errors.front());
  limits.max_steps = 1e8;
  limits.max_snapshot_bytes = held - 1.0;
  const Resolution over_bytes = resolve_request(request, no_sets, limits);
  EXPECT_TRUE(mentions(over_bytes.errors, "settings.snapshot_times_s: 2 snapshots of " + number_text(held / 2.0) +
                                              " bytes each"))
      << (over_bytes.errors.empty() ? "accepted" : over_bytes.errors.front());
}

TEST(RequestMapping, ThousandSnapshotsAreRefusedByCount) {
  // The request: 1000 snapshots, all at t = 0, were accepted and held in memory.
  ServerConfig limits;
  json request = {{"preset", "small"}, {"settings", {{"snapshot_times_s", std::vector<double>(1000, 0.0)}}}};
  const Resolution r = resolve_request(request, no_sets, limits);
  EXPECT_FALSE(r.experiment.has_value());
  EXPECT_TRUE(mentions(r.errors, "settings.snapshot_times_s: 1000 snapshots, at most 200 (this server's max_snapshots)"))
      << (r.errors.empty() ? "accepted" : r.errors.front());
}

// A Weibull curve sampled as the experiment samples it.
void weibull_curve(std::vector<double>& t, std::vector<double>& s) {
  for (int i = 0; i <= 400; ++i) {
    t.push_back(0.01 * i);
    s.push_back(1.0 - std::exp(-0.27 * std::pow(t.back(), 2.1)));
  }
}

void expect_same(const archive::ModelFitRecord& record, const analysis::CurveFit& fit) {
  EXPECT_EQ(record.a, fit.a);
  EXPECT_EQ(record.b, fit.b);
  EXPECT_EQ(record.a_stderr, fit.a_stderr);
  EXPECT_EQ(record.r2, fit.r2);
  EXPECT_EQ(record.rmse, fit.rmse);
  EXPECT_EQ(record.t80_fit_s, fit.t80_fit_s.value_or(NAN));
  EXPECT_EQ(record.converged, fit.converged);
}

TEST(ServerConfig, CheckpointIntervalIsSecondsOfWallTimeOrOff) {
  // Default 5 min (issue 11); 0 turns checkpoints off; a test's 0.5 s is allowed; a negative
  // interval, or one past a day, is an error naming the field and its range.
  EXPECT_EQ(ServerConfig{}.checkpoint_interval_s, 300.0);
  EXPECT_EQ(default_config_json().at("checkpoint_interval_s"), 300.0);
  for (double ok : {0.0, 0.5, 300.0, 86400.0}) {
    ServerConfig c;
    std::vector<std::string> errors;
    apply_json(nlohmann::json{{"checkpoint_interval_s", ok}}, c, errors);
    EXPECT_TRUE(errors.empty());
    EXPECT_EQ(c.checkpoint_interval_s, ok);
    EXPECT_TRUE(validate(c).empty()) << ok;
  }
  for (double bad : {-1.0, 86401.0}) {
    ServerConfig c;
    c.checkpoint_interval_s = bad;
    const auto errors = validate(c);
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_EQ(errors[0], "checkpoint_interval_s = " + nlohmann::json(bad).dump() + ": expected 0 (off) .. 86400 seconds");
  }
  ServerConfig c;
  std::vector<std::string> errors;
  apply_json(nlohmann::json{{"checkpoint_interval_s", "5 min"}}, c, errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "checkpoint_interval_s: expected a number");
}

TEST(FitRecord, IsTheCurveSummary) {
  std::vector<double> t, s;
  weibull_curve(t, s);
  const auto summary = analysis::summarize_curve(t, s);
  ASSERT_TRUE(summary.weibull && summary.logistic);
  const archive::FitRecord record = fit_record(t, s);
  EXPECT_EQ(record.model, "weibull");
  expect_same(record, *summary.weibull);
  EXPECT_EQ(record.logistic.model, "logistic");
  expect_same(record.logistic, *summary.logistic);
  EXPECT_EQ(record.t50_raw_s, *summary.t50_raw_s);
  EXPECT_EQ(record.t80_raw_s, *summary.t80_raw_s);
  EXPECT_EQ(record.t90_raw_s, *summary.t90_raw_s);
}

TEST(FitRecord, NoCurveIsNaNWithTheReason) {
  const archive::FitRecord record = fit_record({}, {});
  EXPECT_TRUE(std::isnan(record.a) && std::isnan(record.b) && std::isnan(record.t80_raw_s));
  EXPECT_TRUE(std::isnan(record.logistic.a));
  EXPECT_FALSE(record.converged);
  EXPECT_FALSE(record.logistic.converged);
  EXPECT_NE(record.message.find("at least 3"), std::string::npos) << record.message;
}

}  // namespace
}  // namespace winnow::server
