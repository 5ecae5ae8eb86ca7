// SPDX-License-Identifier: MIT
#include "winnow/analysis/fit_json.hpp"

#include <cmath>
#include <optional>

namespace winnow::analysis {

namespace {

using nlohmann::json;

json number(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json number(const std::optional<double>& x) { return x ? number(*x) : json(nullptr); }

json model_fit_json(const std::optional<CurveFit>& fit, const std::string& why_none) {
  if (!fit) {
    json out = json::object();
    for (const char* key : model_fit_keys) out[key] = nullptr;
    out["converged"] = false;
    out["message"] = why_none;
    return out;
  }
  const CurveFit& f = *fit;
  return json{{"a", number(f.a)},
              {"b", number(f.b)},
              {"a_stderr", number(f.a_stderr)},
              {"b_stderr", number(f.b_stderr)},
              {"r2", number(f.r2)},
              {"rmse", number(f.rmse)},
              {"t50_fit_s", number(f.t50_fit_s)},
              {"t80_fit_s", number(f.t80_fit_s)},
              {"t90_fit_s", number(f.t90_fit_s)},
              {"converged", f.converged},
              {"message", f.message}};
}

}  // namespace

json fit_json(const CurveSummary& summary) {
  const json weibull = model_fit_json(summary.weibull, summary.message);
  json out = weibull;  // the headline: the Weibull fit, the model of the paper
  out["model"] = "weibull";
  out["t50_raw_s"] = number(summary.t50_raw_s);
  out["t80_raw_s"] = number(summary.t80_raw_s);
  out["t90_raw_s"] = number(summary.t90_raw_s);
  out["weibull"] = weibull;
  out["logistic"] = model_fit_json(summary.logistic, summary.message);
  return out;
}

}  // namespace winnow::analysis
