// SPDX-License-Identifier: MIT
// request_mapping.cpp: a request resolves to a ValidExperiment or to errors naming the field, and
// the server's body limit counts what the experiment builds (experiment::body_count).
// job_runner.cpp: fit_record() is analysis::summarize_curve(), the summary winnow-run writes.
#include "winnow/analysis/curve_summary.hpp"
#include "winnow/server/job_runner.hpp"
#include "winnow/server/request_mapping.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace winnow::server {
namespace {

using nlohmann::json;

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
