// SPDX-License-Identifier: MIT
#pragma once
// The fit object: how every output writes a curve's summary (issue 12: one shape across
// winnow-run's result line, the bus result of `winnow result`/`watch`, each `eval` line and
// `winnow export`; README "The fit object"):
//   {"model": "weibull", <the Weibull fit's model keys, as the headline>,
//    "t50_raw_s", "t80_raw_s", "t90_raw_s",            the raw curve's crossing times [s]
//    "weibull": {<model keys>}, "logistic": {<model keys>}}
// model keys: a, b, a_stderr, b_stderr, r2, rmse, t50_fit_s, t80_fit_s, t90_fit_s [s], converged,
// message. Weibull S = 1 − exp(−a t^b): a [s^−b], b [1]; logistic S = 1/(1 + exp(−a (t − b))):
// a [1/s], b [s]; r2, rmse [1]. Every key is always there. A number that is not defined (NaN: a
// time the model or the curve does not reach, every number of a "no separation" curve) is null;
// a model that could not be fitted at all (CurveSummary without it) has every number null,
// converged false and the summary's message.

#include "winnow/analysis/curve_summary.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <optional>
#include <string>

namespace winnow::analysis {

/// The keys of one model's object, in the order written.
inline constexpr std::array<const char*, 11> model_fit_keys = {
    "a", "b", "a_stderr", "b_stderr", "r2", "rmse", "t50_fit_s", "t80_fit_s", "t90_fit_s", "converged", "message"};
/// The fit object's own keys besides the model keys of the headline (Weibull) fit.
inline constexpr std::array<const char*, 6> fit_summary_keys = {"model",     "t50_raw_s", "t80_raw_s",
                                                                "t90_raw_s", "weibull",   "logistic"};

[[nodiscard]] nlohmann::json fit_json(const CurveSummary& summary);

/// A stored number that may be undefined (NaN, as the archive and the bus keep it).
[[nodiscard]] inline std::optional<double> defined(double x) {
  return std::isfinite(x) ? std::optional<double>(x) : std::nullopt;
}

/// One model's fit from a stored summary of it — the archive's ModelFitRecord, the bus's
/// CurveFitResult: the same fields, NaN where not defined — and its message.
template <class Stored>
[[nodiscard]] CurveFit curve_fit_of(const Stored& fit, CurveModel model, std::string message) {
  CurveFit f;
  f.model = model;
  f.a = fit.a;
  f.b = fit.b;
  f.a_stderr = fit.a_stderr;
  f.b_stderr = fit.b_stderr;
  f.r2 = fit.r2;
  f.rmse = fit.rmse;
  f.t50_fit_s = defined(fit.t50_fit_s);
  f.t80_fit_s = defined(fit.t80_fit_s);
  f.t90_fit_s = defined(fit.t90_fit_s);
  f.converged = fit.converged;
  f.message = std::move(message);
  return f;
}

}  // namespace winnow::analysis
