// SPDX-License-Identifier: MIT
// The text forms the commands print: numbers, fit summaries, status lines.
#include "text_format.hpp"

#include "winnow/analysis/replicates.hpp"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>

namespace winnow::client {

using nlohmann::json;

std::string number(double x, int precision) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream s;
  s << std::setprecision(precision) << x;
  return s.str();
}

std::string fit_summary(const json& result) {
  const json& f = result["fit"];
  auto value = [&](const char* key) { return f[key].is_number() ? number(f[key].get<double>()) : std::string("-"); };
  std::ostringstream out;
  out << "fit (" << f.value("model", "weibull") << ", S = 1 - exp(-a t^b)): a = " << value("a") << " ± "
      << value("a_stderr") << ", b = " << value("b") << " ± " << value("b_stderr") << ", R² = " << value("r2")
      << ", RMSE = " << value("rmse") << "\n"
      << "  (± is the fit's standard error on this one curve, not the run-to-run uncertainty: the samples of a\n"
      << "   cumulative curve are correlated; run seed replicates for an interval, README \"Seed replicates\")\n"
      << "t_0.8 = " << value("t80_fit_s") << " s (fit), " << value("t80_raw_s") << " s (raw curve); "
      << result.value("points", 0) << " points; archive " << result.value("archive_path", "") << "\n";
  // A fit that did not converge has no meaning, whatever numbers it holds: say why (a flat curve:
  // "no separation: S stayed at …", analysis/curve_fit.hpp).
  if (f.contains("converged") && f["converged"] == false) {
    out << "fit not converged: " << (f["message"].is_string() ? f["message"].get<std::string>() : std::string("?")) << "\n";
  }
  // A server before the counts sends 0 for θ* (straw_end_on_max_tilt_rad); only a straw as thick
  // as the opening has θ* = 0, and none of those passes a grating.
  const double limit = result.value("straw_end_on_max_tilt_rad", 0.0);
  if (limit > 0.0) {
    out << "straw through the grating: " << result.value("straw_passed_count", 0) << " ("
        << result.value("straw_passed_end_on", 0) << " end-on, " << result.value("straw_passed_tilted", 0)
        << " tilted more than " << number(limit * 180.0 / std::numbers::pi, 3) << "° from the vertical), "
        << number(1e3 * result.value("straw_passed_mass_kg", 0.0), 3) << " g\n";
  } else {
    out << "straw through the grating: " << number(1e3 * result.value("straw_passed_mass_kg", 0.0), 3)
        << " g (this server does not count them)\n";
  }
  return out.str();
}

json replicate_json(std::span<const double> values) {
  const auto r = analysis::summarize_replicates(values);
  auto finite = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  return {{"n", r.n}, {"missing", r.missing}, {"mean", finite(r.mean)}, {"sd", finite(r.sd)},
          {"half_width_95", finite(r.half_width_95)}};
}

std::string replicate_text(const json& summary, int precision) {
  const auto n = summary.value("n", std::size_t{0});
  if (n == 0) return "-";
  const std::string mean = number(summary["mean"].get<double>(), precision);
  std::string text = n < 2 ? mean + " (1 seed)"
                           : mean + " ± " + number(summary["half_width_95"].get<double>(), 2) + " (95 %, " +
                                 std::to_string(n) + " seeds)";
  const auto missing = summary.value("missing", std::size_t{0});
  if (missing > 0) text += ", " + std::to_string(missing) + " without";
  return text;
}

void print_status_line(const json& s) {
  std::cout << std::left << std::setw(38) << s.value("job_id", "") << std::setw(10) << s.value("state", "")
            << std::setw(11) << s.value("phase", "") << std::right << std::setw(5)
            << static_cast<int>(std::lround(100 * s.value("progress", 0.0))) << "%  sim " << std::setw(6)
            << number(s.value("simulated_s", 0.0), 3) << " s  wall " << std::setw(6) << number(s.value("wall_s", 0.0), 3)
            << " s  S " << std::setw(5) << number(s.value("S", 0.0), 3) << "  " << s.value("server_id", "");
  const std::string reason = s.value("reason", "");
  if (!reason.empty()) std::cout << "  (" << reason << ")";
  std::cout << "\n";
}

}  // namespace winnow::client
