// SPDX-License-Identifier: MIT
// The grating: a sphere smaller than the aperture falls through and is reported; a larger one
// rests on the bars. Straw that falls through is reported too. Plus the box's motion.
#include "scenes.hpp"

#include <gtest/gtest.h>

namespace winnow::engine {
namespace {

struct Recorder : Observer {
  std::vector<PassedBody> passed;
  void on_passed(const PassedBody& b) override { passed.push_back(b); }
};

SimulationConfig grating_box() {
  SimulationConfig c = test::empty_box(0.1);
  c.box.grating.enabled = true;
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  c.integration.dt_s = 5e-6;
  test::set_all_pairs(c, 0.5, 0.5);
  return c;
}

TEST(Grating, SphereSmallerThanApertureFallsThrough) {
  SimulationConfig c = grating_box();
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  // Slightly off the aperture's centre, so it brushes a bar on the way.
  const double r = 0.45 * c.box.grating.aperture_m;
  c.spheres = {test::sphere({2.5 * pitch + 0.0003, 3.5 * pitch, 0.02}, Vec3::Zero(), r, 1e-4)};
  Simulation sim(c);
  Recorder rec;
  for (int s = 0; s < 40000 && sim.sphere_count() > 0; ++s) sim.step(c.integration.dt_s, &rec);
  ASSERT_EQ(rec.passed.size(), 1u);
  EXPECT_EQ(rec.passed[0].kind, BodyKind::sphere);
  EXPECT_EQ(rec.passed[0].id, 0u);
  EXPECT_DOUBLE_EQ(rec.passed[0].mass_kg, 1e-4);
  // Free fall from 20 mm to −r: t = √(2 (0.02 + r)/g), give or take the brush with the bar.
  EXPECT_NEAR(rec.passed[0].time_s, std::sqrt(2 * (0.02 + r) / 9.81), 0.01);
  EXPECT_EQ(sim.sphere_count(), 0u);
}

TEST(Grating, SphereLargerThanApertureRestsOnTheBars) {
  SimulationConfig c = grating_box();
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  const double r = 0.58 * c.box.grating.aperture_m;  // diameter 1.16 apertures
  c.spheres = {test::sphere({2.5 * pitch, 3.5 * pitch, 0.02}, Vec3::Zero(), r, 1e-4)};
  Simulation sim(c);
  Recorder rec;
  for (int s = 0; s < 100000; ++s) sim.step(c.integration.dt_s, &rec);
  EXPECT_TRUE(rec.passed.empty());
  ASSERT_EQ(sim.sphere_count(), 1u);
  // At rest on the four bar edges at x, y = ±a/2 from its centre: z = √(r² − (a/2)²) (contact
  // overlap under its weight is microns: 2 % of that height).
  const double a = c.box.grating.aperture_m;
  const double z_rest = std::sqrt(r * r - 0.25 * a * a);
  EXPECT_NEAR(sim.sphere_positions()[0].z(), z_rest, 0.02 * z_rest);
  EXPECT_LT(sim.sphere_velocities()[0].norm(), 1e-3);
}

TEST(Grating, StrawAlongAnApertureFallsThroughAndIsReported) {
  SimulationConfig c = grating_box();
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  // A short straw vertical above the middle of an aperture.
  c.straws.push_back(test::straight_straw({2.5 * pitch, 2.5 * pitch, 0.01}, Vec3(0, 0, 1), 0.02, 2));
  c.integration.dt_s = 0.9 * 0.5 * critical_time_step_s(c);
  Simulation sim(c);
  Recorder rec;
  for (int s = 0; s < 400000 && sim.straw_count() > 0; ++s) sim.step(sim.dt_s(), &rec);
  ASSERT_EQ(rec.passed.size(), 1u);
  EXPECT_EQ(rec.passed[0].kind, BodyKind::straw);
  EXPECT_NEAR(rec.passed[0].mass_kg, 0.02 * StrawProperties{}.unit_mass_kg_per_m, 1e-12);
}

TEST(Grating, LyingStrawRestsOnTheBars) {
  SimulationConfig c = grating_box();
  c.straws.push_back(test::straight_straw({0.02, 0.0337, 0.01}, Vec3(1, 0, 0), 0.06, 4));
  c.integration.dt_s = 0.9 * 0.5 * critical_time_step_s(c);
  Simulation sim(c);
  Recorder rec;
  while (sim.time_s() < 0.3) sim.step(sim.dt_s(), &rec);
  EXPECT_TRUE(rec.passed.empty());
  // Resting across the bars: node heights ≈ R above the bar tops (sagging between bars is tiny).
  for (const Vec3& x : sim.straw_node_positions()) EXPECT_NEAR(x.z(), 0.002, 2e-4);
}

TEST(Box, OscillatesSinusoidally) {
  SimulationConfig c = grating_box();
  c.box.oscillation = {0.05, 3.5, 0.3, true};
  c.spheres = {test::sphere({0.05, 0.05, 0.05})};
  Simulation sim(c);
  for (int s = 0; s < 1000; ++s) sim.step(c.integration.dt_s);
  const double t = sim.time_s();
  EXPECT_NEAR(sim.box_z_m(), 0.05 * std::sin(2 * std::numbers::pi * 3.5 * t + 0.3), 1e-12);
  // A free sphere, at rest in the box frame at t = 0, moves in the world as a projectile.
  const double v0 = 0.05 * 2 * std::numbers::pi * 3.5 * std::cos(0.3);
  const double world_z = sim.snapshot().sphere_positions[0].z();
  EXPECT_NEAR(world_z, 0.05 + 0.05 * std::sin(0.3) + v0 * t - 0.5 * 9.81 * t * t, 1e-9);
}

}  // namespace
}  // namespace winnow::engine
