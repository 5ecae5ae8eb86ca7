// SPDX-License-Identifier: MIT
#include "winnow/analysis/curve_summary.hpp"

#include <stdexcept>
#include <utility>

namespace winnow::analysis {

CurveSummary summarize_curve(std::span<const double> t_s, std::span<const double> fraction) {
  CurveSummary summary;
  summary.t50_raw_s = crossing_time(t_s, fraction, 0.5);
  summary.t80_raw_s = crossing_time(t_s, fraction, 0.8);
  summary.t90_raw_s = crossing_time(t_s, fraction, 0.9);
  for (auto [model, fit] : {std::pair{CurveModel::weibull, &summary.weibull},
                            std::pair{CurveModel::logistic, &summary.logistic}}) {
    try {
      *fit = fit_curve(t_s, fraction, model);
    } catch (const std::invalid_argument& e) {
      // What fit_curve cannot fit (fewer than 3 points, non-finite values, negative times for
      // the Weibull model): no fit, and the first reason.
      if (summary.message.empty()) summary.message = e.what();
    }
  }
  return summary;
}

}  // namespace winnow::analysis
