// SPDX-License-Identifier: MIT
#include "winnow/experiment/bending_test.hpp"

#include "winnow/engine/simulation.hpp"
#include "winnow/engine/straw.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace winnow::experiment {

BendingTestResult three_point_bending_test(const engine::StrawProperties& properties, double length_m, int segments,
                                           double span_m, double load_n) {
  if (segments < 2 || segments % 2 != 0) throw std::invalid_argument("segments must be even and >= 2");
  if (!(length_m > 0.0) || !(span_m > 0.0) || span_m > length_m * (1.0 + 1e-9)) {
    throw std::invalid_argument("need 0 < span_m <= length_m");
  }
  if (!(load_n > 0.0)) throw std::invalid_argument("load_n must be > 0");
  const double l = length_m / segments;
  const int centre = segments / 2;
  const int half = std::max(1, std::min(centre, static_cast<int>(std::lround(span_m / (2.0 * l)))));

  engine::SimulationConfig config;
  config.gravity_m_per_s2 = engine::Vec3::Zero();
  config.box.length_x_m = length_m + 0.02;
  config.box.length_y_m = 0.02 + 2.0 * properties.outer_radius_m;
  config.box.height_m = 0.1;
  config.box.oscillation.enabled = false;
  engine::StrawSpec straw;
  straw.properties = properties;
  const double y = 0.5 * config.box.length_y_m;
  for (int j = 0; j <= segments; ++j) straw.nodes.emplace_back(0.01 + j * l, y, 0.05);
  config.straws.push_back(straw);
  config.integration.dt_s = 1.0;  // replaced below by a stable step
  config.integration.dt_s = 0.95 * config.integration.dt_safety_factor * engine::critical_time_step_s(config);

  engine::Simulation sim(config);
  const std::size_t c = static_cast<std::size_t>(centre);
  sim.set_node_fixed(c - static_cast<std::size_t>(half), true);
  sim.set_node_fixed(c + static_cast<std::size_t>(half), true);
  sim.set_node_external_force(c, engine::Vec3(0.0, 0.0, -load_n));

  BendingTestResult r;
  r.span_m = 2.0 * half * l;
  r.second_moment_m4 = engine::straw_second_moment_m4(properties);
  const double ei = properties.bending_modulus_pa * r.second_moment_m4;
  const double w1 = std::pow(std::numbers::pi / r.span_m, 2) * std::sqrt(ei / properties.unit_mass_kg_per_m);
  sim.set_background_damping(w1);  // ζ = 1/2 for the first mode

  const double dt = sim.dt_s();
  const auto chunk = static_cast<std::uint64_t>(std::ceil(1.0 / (w1 * dt))) + 1;
  const std::uint64_t max_steps = 400 * chunk;
  const double z0 = 0.05;
  double previous = 0.0;
  engine::Observer none;
  while (r.steps < max_steps) {
    r.steps += sim.run(chunk, none);
    const double delta = z0 - sim.straw_node_positions()[c].z();
    if (r.steps > 4 * chunk && std::abs(delta - previous) <= 1e-7 * std::abs(delta)) {
      r.converged = true;
      previous = delta;
      break;
    }
    previous = delta;
  }
  r.deflection_m = previous;
  r.slope_n_per_m = load_n / r.deflection_m;
  r.theory_slope_n_per_m = 48.0 * ei / std::pow(r.span_m, 3);
  r.implied_bending_modulus_pa = load_n * std::pow(r.span_m, 3) / (48.0 * r.deflection_m * r.second_moment_m4);
  return r;
}

}  // namespace winnow::experiment
