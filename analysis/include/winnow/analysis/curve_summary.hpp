// SPDX-License-Identifier: MIT
#pragma once
// The summary of one separation curve, as winnow-run and winnowd both report a run (DESIGN §2.3
// step 5): the times at which the raw curve reaches 0.5, 0.8 and 0.9 (crossing_time), and the
// least-squares fits of both models (fit_curve), the Weibull model S = 1 − exp(−a t^b) first,
// the logistic S = 1/(1 + exp(−a (t − b))) beside it.

#include "winnow/analysis/curve_fit.hpp"

#include <optional>
#include <span>
#include <string>

namespace winnow::analysis {

struct CurveSummary {
  std::optional<double> t50_raw_s, t80_raw_s, t90_raw_s;  ///< empty: the raw curve never gets there
  /// Empty when the curve cannot be fitted (fewer than 3 points, non-finite values); `message`
  /// then says why. A fit that did not converge is present, with converged = false.
  std::optional<CurveFit> weibull, logistic;
  std::string message;
};

/// Never throws for a curve that can be summarised at all; throws std::invalid_argument only for
/// mismatched lengths of t_s and fraction.
[[nodiscard]] CurveSummary summarize_curve(std::span<const double> t_s, std::span<const double> fraction);

}  // namespace winnow::analysis
