// SPDX-License-Identifier: MIT
#pragma once
// Comparison of a measured separation curve (a user's lab data) with simulated ones
// (DESIGN §2.4).
//
// CSV. Text of lines "t,S": t in seconds after the release, S the separated fraction in [0, 1].
// Fields are separated by ',' (spaces around a field are ignored; the decimal mark is '.');
// blank lines and lines starting with '#' are skipped; the first remaining line is a header when
// it is not numeric. Times must be ≥ 0 and strictly increasing. Every problem is reported with
// its line number, all in one InputError. The caller reads the file; this takes its text.
//
// Deviation. The simulated curve is interpolated linearly at each measured time and held at its
// first/last value outside its time span (a run stops at stop_fraction, after which S is
// flat); such measured points are counted in points_outside_simulated_span.
//   RMSE = sqrt(mean_i (S_meas(t_i) − S_sim(t_i))²),  max deviation = max_i |…|,
//   Δt_0.8 = t_0.8,sim − t_0.8,meas (both by crossing_time on the raw curves).
// Envelope. At each measured time, lower/upper = min/max over the simulated curves (each
// interpolated as above); a point is inside when lower − tolerance ≤ S ≤ upper + tolerance.

#include <cstddef>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace winnow::analysis {

struct SampledCurve {
  std::vector<double> t_s;       ///< seconds after release, strictly increasing
  std::vector<double> fraction;  ///< separated fraction S in [0, 1]
};

/// Parses "t,S" CSV text: the first two columns, or the columns a header names (t, t_s, time;
/// S, fraction, separated_fraction; any case, any position, other columns ignored), separated by
/// ',' or by ';' (then decimal commas are read too). Throws InputError naming each bad line:
/// non-numeric or non-finite field, wrong field count, t < 0, time not increasing, S outside
/// [0, 1], fewer than 2 rows.
[[nodiscard]] SampledCurve parse_curve_csv(std::string_view text);

/// Throws InputError unless `curve` has ≥ 2 points, equal lengths, finite values and strictly
/// increasing time; `name` ("simulated[2]") starts each message.
void check_curve(const SampledCurve& curve, std::string_view name);

/// S of `curve` at t_s by linear interpolation, held constant outside its span.
[[nodiscard]] double interpolate(const SampledCurve& curve, double t_s);

struct CurveComparison {
  std::size_t points = 0;                         ///< measured points compared
  std::size_t points_outside_simulated_span = 0;  ///< of those, beyond the simulated times
  double rmse = 0.0;
  double max_abs_deviation = 0.0;
  double t_at_max_deviation_s = 0.0;
  std::optional<double> t80_measured_s, t80_simulated_s;
  std::optional<double> t80_difference_s;  ///< simulated − measured; empty if either is empty
};

/// Deviation of one simulated curve from the measured one. Throws InputError for bad curves.
[[nodiscard]] CurveComparison compare_curves(const SampledCurve& measured,
                                             const SampledCurve& simulated);

struct EnvelopeCheck {
  bool inside = false;            ///< every measured point inside the envelope
  std::size_t points = 0;
  std::size_t points_inside = 0;
  double fraction_inside = 0.0;   ///< points_inside / points
  std::optional<std::size_t> first_outside;  ///< index of the first measured point outside
  std::vector<double> lower, upper;          ///< envelope at the measured times
};

/// Whether the measured curve lies inside the pointwise min/max of the simulated curves, with
/// an absolute `tolerance` in S (default 0). Throws InputError for bad curves, no simulated
/// curve, or a negative tolerance.
[[nodiscard]] EnvelopeCheck envelope_check(const SampledCurve& measured,
                                           std::span<const SampledCurve> simulated,
                                           double tolerance = 0.0);

}  // namespace winnow::analysis
