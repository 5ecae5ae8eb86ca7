// SPDX-License-Identifier: MIT
// summarize_curve: the raw crossing times and both model fits, each as fit_curve makes it; a curve
// that cannot be fitted keeps its raw times and says why.
#include "winnow/analysis/curve_summary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace winnow::analysis {
namespace {

TEST(CurveSummary, RawTimesAndBothFits) {
  std::vector<double> t, s;
  for (int i = 0; i <= 400; ++i) {
    t.push_back(0.01 * i);
    s.push_back(1.0 - std::exp(-0.27 * std::pow(t.back(), 2.1)));
  }
  const CurveSummary summary = summarize_curve(t, s);
  EXPECT_EQ(summary.t50_raw_s, crossing_time(t, s, 0.5));
  EXPECT_EQ(summary.t80_raw_s, crossing_time(t, s, 0.8));
  EXPECT_EQ(summary.t90_raw_s, crossing_time(t, s, 0.9));
  ASSERT_TRUE(summary.weibull && summary.logistic);
  EXPECT_TRUE(summary.message.empty());
  const CurveFit weibull = fit_curve(t, s, CurveModel::weibull);
  const CurveFit logistic = fit_curve(t, s, CurveModel::logistic);
  EXPECT_EQ(summary.weibull->model, CurveModel::weibull);
  EXPECT_EQ(summary.weibull->a, weibull.a);
  EXPECT_EQ(summary.weibull->b, weibull.b);
  EXPECT_EQ(summary.logistic->model, CurveModel::logistic);
  EXPECT_EQ(summary.logistic->a, logistic.a);
  EXPECT_EQ(summary.logistic->b, logistic.b);
  EXPECT_NEAR(summary.weibull->a, 0.27, 1e-9);
}

TEST(CurveSummary, TooShortCurveKeepsRawTimesAndSaysWhy) {
  const std::vector<double> t{0.0, 1.0}, s{0.0, 0.9};
  const CurveSummary summary = summarize_curve(t, s);
  EXPECT_FALSE(summary.weibull.has_value());
  EXPECT_FALSE(summary.logistic.has_value());
  ASSERT_TRUE(summary.t80_raw_s.has_value());
  EXPECT_NEAR(*summary.t80_raw_s, 0.8 / 0.9, 1e-12);
  EXPECT_NE(summary.message.find("at least 3"), std::string::npos) << summary.message;
}

TEST(CurveSummary, NegativeTimeStillHasTheLogisticFit) {
  std::vector<double> t, s;
  for (int i = -50; i <= 300; ++i) {
    t.push_back(0.01 * i);
    s.push_back(1.0 / (1.0 + std::exp(-3.0 * (t.back() - 1.0))));
  }
  const CurveSummary summary = summarize_curve(t, s);
  EXPECT_FALSE(summary.weibull.has_value());
  ASSERT_TRUE(summary.logistic.has_value());
  EXPECT_NEAR(summary.logistic->a, 3.0, 1e-6);
  EXPECT_NE(summary.message.find("Weibull"), std::string::npos) << summary.message;
}

TEST(CurveSummary, MismatchedLengthsThrow) {
  const std::vector<double> t{0.0, 1.0, 2.0}, s{0.0, 0.5};
  EXPECT_THROW((void)summarize_curve(t, s), std::invalid_argument);
}

}  // namespace
}  // namespace winnow::analysis
