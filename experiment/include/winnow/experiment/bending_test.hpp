// SPDX-License-Identifier: MIT
#pragma once
// The virtual three-point bending test: the calibration experiment for a straw's bending
// modulus, run in the engine as a lab would run it on a real straw.
//
// A straight straw of `segments` segments (an even number) lies on two supports `span_m` apart,
// placed symmetrically (pinned nodes: fixed position, free rotation; the span is rounded to the
// nearest whole number of segments on each side), and is loaded at mid-span by `load_n` on the
// centre node. Gravity is off; the straw is damped to rest (its own internal damping plus a
// mass-proportional drag at half the critical damping of the first mode), quasi-statically.
// Measured: the mid-span deflection δ, the slope F/δ, and the modulus that Euler–Bernoulli theory
// δ = F s³ / (48 E_b I_b) implies. The chain's discretisation makes δ larger than the beam's by
// 1 + 1/(2 m²) for 2m segments in the span (3.1 % at 8, 1.4 % at 12, 0.8 % at 16), so use ≥ 12
// segments in the span for a calibration within 2 %.

#include "winnow/engine/config.hpp"

namespace winnow::experiment {

struct BendingTestResult {
  double deflection_m = 0.0;                ///< δ at mid-span (along the load)
  double slope_n_per_m = 0.0;               ///< F / δ
  double theory_slope_n_per_m = 0.0;        ///< 48 E_b I_b / s³
  double implied_bending_modulus_pa = 0.0;  ///< F s³ / (48 δ I_b)
  double span_m = 0.0;                      ///< the span actually used (whole segments)
  double second_moment_m4 = 0.0;            ///< I_b
  std::uint64_t steps = 0;                  ///< engine steps to rest
  bool converged = false;                   ///< the deflection settled to 1e-6 relative
};

/// Runs the test. Throws std::invalid_argument for odd/too few segments, a span longer than the
/// straw, a non-positive load, or invalid straw properties (engine::InvalidConfig).
[[nodiscard]] BendingTestResult three_point_bending_test(const engine::StrawProperties& properties, double length_m,
                                                         int segments, double span_m, double load_n);

}  // namespace winnow::experiment
