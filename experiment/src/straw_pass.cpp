// SPDX-License-Identifier: MIT
#include "winnow/experiment/straw_pass.hpp"

#include <cmath>

namespace winnow::experiment {

double end_on_max_tilt_rad(double aperture_m, double bar_width_m, double straw_radius_m, engine::BarShape bar_shape) {
  if (2.0 * straw_radius_m >= aperture_m) return 0.0;
  // Round rods: (a + w)/2 · cos θ = w/2 + R (straw_pass.hpp).
  if (bar_shape == engine::BarShape::round) return std::acos((bar_width_m + 2.0 * straw_radius_m) / (aperture_m + bar_width_m));
  // a cos θ − w sin θ = √(a² + w²) cos(θ + arctan(w/a)) = 2R.
  const double reach = std::hypot(aperture_m, bar_width_m);
  return std::acos(2.0 * straw_radius_m / reach) - std::atan2(bar_width_m, aperture_m);
}

StrawPass straw_pass(const engine::PassedBody& body, double release_time_s, double end_on_max_tilt_rad) {
  StrawPass pass;
  pass.t_s = body.time_s - release_time_s;
  pass.mass_kg = body.mass_kg;
  pass.position_m = body.position_m;
  pass.max_bend_rad = body.max_bend_rad;
  const engine::Vec3 d = body.end_to_end_m.z() < 0.0 ? engine::Vec3(-body.end_to_end_m) : body.end_to_end_m;
  if (d.norm() > 0.0) pass.axis = d.normalized();
  pass.tilt_rad = std::atan2(std::hypot(d.x(), d.y()), d.z());
  pass.end_on = pass.tilt_rad <= end_on_max_tilt_rad;
  return pass;
}

StrawPassage straw_passage(std::span<const StrawPass> passes, double end_on_max_tilt_rad) {
  StrawPassage out;
  out.end_on_max_tilt_rad = end_on_max_tilt_rad;
  out.passed = passes.size();
  for (const StrawPass& p : passes) (p.end_on ? out.end_on : out.tilted) += 1;
  return out;
}

}  // namespace winnow::experiment
