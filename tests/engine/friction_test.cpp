// SPDX-License-Identifier: MIT
// A block of spheres on an incline either side of the friction angle (DESIGN §6). The incline is
// made by tilting gravity over a solid floor. Rolling resistance μ_r = 1 (≥ tan α) keeps the
// spheres from rolling, so the block slides as a block once tan α > μ.
#include "scenes.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace winnow::engine {
namespace {

constexpr double mu = 0.5;

struct InclineResult {
  double mean_displacement_m;
  double elapsed_s;
};

InclineResult run_incline(double angle_rad, double seconds) {
  SimulationConfig c = test::empty_box(0.2);
  test::set_all_pairs(c, mu, 0.3, 1.0);
  c.integration.dt_s = 5e-6;
  // Settle straight down first (gravity along −z), then tilt.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c.spheres.push_back(test::sphere({0.05 + 0.004 * i, 0.05 + 0.004 * j, 0.002}));
  }
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  Simulation sim(c);
  for (int s = 0; s < 20000; ++s) sim.step(c.integration.dt_s);
  auto mean_x = [&] {
    double x = 0;
    for (const Vec3& p : sim.sphere_positions()) x += p.x();
    return x / static_cast<double>(sim.sphere_count());
  };
  const double x0 = mean_x();
  // Tilt gravity to g (sin α, 0, −cos α): the difference from the settling gravity is added as a
  // constant body force m Δg on each sphere.
  for (std::size_t i = 0; i < sim.sphere_count(); ++i) {
    const double m = 4.5e-5;
    sim.set_sphere_external_force(i, Vec3(m * 9.81 * std::sin(angle_rad), 0, m * 9.81 * (1.0 - std::cos(angle_rad))));
  }
  const auto steps = static_cast<int>(seconds / c.integration.dt_s);
  for (int s = 0; s < steps; ++s) sim.step(c.integration.dt_s);
  return {mean_x() - x0, seconds};
}

TEST(Incline, SticksBelowTheFrictionAngle) {
  const double angle = 0.9 * std::atan(mu);
  const InclineResult r = run_incline(angle, 0.2);
  // Sticking: only the elastic give of the tangential springs, micrometres (a sliding block
  // would have moved ½ g (sin α − μ cos α)… > 0 or, frictionless, 4 cm).
  EXPECT_LT(std::abs(r.mean_displacement_m), 5e-6);
}

TEST(Incline, SlidesAboveTheFrictionAngleWithCoulombAcceleration) {
  const double angle = 1.15 * std::atan(mu);
  const InclineResult r = run_incline(angle, 0.2);
  const double a = 9.81 * (std::sin(angle) - mu * std::cos(angle));
  const double expected = 0.5 * a * r.elapsed_s * r.elapsed_s;
  // 3 %: the tangential spring's start-up and the rolling spring's give before the block slides.
  EXPECT_NEAR(r.mean_displacement_m, expected, 0.03 * expected);
}

}  // namespace
}  // namespace winnow::engine
