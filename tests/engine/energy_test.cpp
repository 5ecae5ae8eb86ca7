// SPDX-License-Identifier: MIT
// Energy conservation of an undamped (e = 1), frictionless system over 10⁵ steps, and time
// reversibility of the velocity-Verlet integrator (DESIGN §6).
#include "scenes.hpp"

#include <gtest/gtest.h>

#include <random>

namespace winnow::engine {
namespace {

// A closed box with gravity, a few dozen spheres on a jittered lattice with random velocities,
// and two undamped straws: sphere–sphere, sphere–wall, sphere–segment, segment–wall and bending.
SimulationConfig elastic_scene(NormalModel model) {
  SimulationConfig c = test::empty_box(0.05);
  c.box.closed_top = true;
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  c.contact.normal_model = model;
  c.contact.linear_normal_stiffness_n_per_m = 2e4;
  test::set_all_pairs(c, 0.0, 1.0);
  c.integration.dt_s = 2e-6;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.0005, 0.0005), vel(-0.3, 0.3);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      for (int k = 0; k < 3; ++k) {
        const Vec3 x(0.01 + 0.01 * i + jitter(rng), 0.01 + 0.01 * j + jitter(rng), 0.006 + 0.008 * k);
        c.spheres.push_back(test::sphere(x, Vec3(vel(rng), vel(rng), vel(rng))));
      }
    }
  }
  StrawProperties p;
  p.damping_ratio = 0.0;
  c.straws.push_back(test::straight_straw({0.005, 0.012, 0.035}, Vec3(1, 0, 0), 0.04, 4, p));
  c.straws.push_back(test::straight_straw({0.045, 0.038, 0.042}, Vec3(-1, 0, 0), 0.04, 4, p));
  c.straws[1].velocities.assign(5, Vec3(0.1, -0.2, -0.3));
  return c;
}

class Energy : public ::testing::TestWithParam<NormalModel> {};

TEST_P(Energy, ConservedWithinATenthOfAPercentOver1e5Steps) {
  const SimulationConfig c = elastic_scene(GetParam());
  Simulation sim(c);
  const double e0 = sim.kinetic_energy_j() + sim.potential_energy_j();
  const double ke0 = sim.kinetic_energy_j();
  double worst = 0.0;
  for (int s = 1; s <= 100000; ++s) {
    sim.step(c.integration.dt_s);
    if (s % 1000 == 0) worst = std::max(worst, std::abs(sim.kinetic_energy_j() + sim.potential_energy_j() - e0));
  }
  // 0.1 % of the total (DESIGN §6); velocity Verlet's energy error is bounded, O(dt²), not drifting.
  EXPECT_LT(worst, 1e-3 * std::abs(e0));
  EXPECT_EQ(sim.sphere_count(), c.spheres.size());
  // Something happened: kinetic energy was exchanged, not just carried.
  EXPECT_NE(sim.kinetic_energy_j(), ke0);
}

INSTANTIATE_TEST_SUITE_P(HertzAndLinear, Energy, ::testing::Values(NormalModel::hertz, NormalModel::linear));

TEST(Integrator, TimeReversible) {
  SimulationConfig c = elastic_scene(NormalModel::hertz);
  Simulation sim(c);
  std::vector<std::pair<std::uint32_t, Vec3>> start;
  for (std::size_t i = 0; i < sim.sphere_count(); ++i) start.emplace_back(sim.sphere_ids()[i], sim.sphere_positions()[i]);
  const std::vector<Vec3> nodes0(sim.straw_node_positions().begin(), sim.straw_node_positions().end());
  const int steps = 5000;
  for (int s = 0; s < steps; ++s) sim.step(c.integration.dt_s);
  double moved = 0.0;
  for (std::size_t j = 0; j < nodes0.size(); ++j) moved = std::max(moved, (sim.straw_node_positions()[j] - nodes0[j]).norm());
  for (std::size_t i = 0; i < sim.sphere_count(); ++i) {
    sim.set_sphere_velocity(i, -sim.sphere_velocities()[i], -sim.sphere_angular_velocities()[i]);
  }
  for (std::size_t j = 0; j < sim.straw_node_velocities().size(); ++j) sim.set_node_velocity(j, -sim.straw_node_velocities()[j]);
  for (int s = 0; s < steps; ++s) sim.step(c.integration.dt_s);
  double back = 0.0;
  for (std::size_t i = 0; i < sim.sphere_count(); ++i) {
    for (const auto& [id, x] : start) {
      if (id == sim.sphere_ids()[i]) back = std::max(back, (sim.sphere_positions()[i] - x).norm());
    }
  }
  for (std::size_t j = 0; j < nodes0.size(); ++j) back = std::max(back, (sim.straw_node_positions()[j] - nodes0[j]).norm());
  EXPECT_GT(moved, 1e-3);  // the bodies really moved (and collided) before coming back
  // Velocity Verlet is exactly reversible; what is left is round-off, amplified by collisions.
  EXPECT_LT(back, 1e-9);
}

}  // namespace
}  // namespace winnow::engine
