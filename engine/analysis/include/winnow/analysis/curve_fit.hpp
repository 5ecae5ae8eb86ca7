// SPDX-License-Identifier: MIT
#pragma once
// Separation-curve models and their least-squares fits (DESIGN §2.3 step 5).
//   Weibull:  S(t) = 1 − exp(−a · t^b),          t_x = (−ln(1 − x) / a)^(1/b), t_0.8 = (ln 5 / a)^(1/b)
//   logistic: S(t) = 1 / (1 + exp(−a · (t − b))), t_x = b − ln(1/x − 1) / a
// Fitted by Levenberg–Marquardt (Eigen unsupported/NonLinearOptimization).

#include <optional>
#include <span>
#include <string>

namespace winnow::analysis {

enum class CurveModel { weibull, logistic };

struct CurveFit {
  CurveModel model = CurveModel::weibull;
  double a = 0.0, b = 0.0;
  double a_stderr = 0.0, b_stderr = 0.0;
  double r2 = 0.0;
  double rmse = 0.0;
  std::optional<double> t50_fit_s, t80_fit_s, t90_fit_s;  ///< from the model
  bool converged = false;
  std::string message;  ///< why it did not converge, or empty
};

/// Fits the model to (t, S). Throws std::invalid_argument naming the problem for mismatched
/// lengths, fewer than 3 points, or non-finite values.
[[nodiscard]] CurveFit fit_curve(std::span<const double> t_s, std::span<const double> fraction,
                                 CurveModel model = CurveModel::weibull);

/// Time at which the raw curve first reaches `level`, by linear interpolation between samples;
/// empty when it never does.
[[nodiscard]] std::optional<double> crossing_time(std::span<const double> t_s,
                                                  std::span<const double> fraction, double level);

/// Model value and time of a level for a fitted model.
[[nodiscard]] double model_value(CurveModel model, double a, double b, double t_s);
[[nodiscard]] std::optional<double> model_time(CurveModel model, double a, double b, double level);

}  // namespace winnow::analysis
