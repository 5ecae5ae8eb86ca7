// SPDX-License-Identifier: MIT
// The cell-grid + skin neighbour search against brute force over all pairs, on random scenes of
// spheres and straws, with walls and with periodic sides (HOOMD's list-vs-brute-force test).
#include "scenes.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

namespace winnow::engine {
namespace {

SimulationConfig random_scene(std::uint64_t seed, LateralBoundary lateral, int spheres, int straws) {
  SimulationConfig c = test::empty_box(0.12);
  c.box.lateral = lateral;
  c.box.grating.enabled = true;
  c.box.height_m = 0.2;
  c.integration.neighbour_skin_m = 0.001;
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < spheres; ++i) {
    const double r = 0.001 + 0.002 * u(rng);
    c.spheres.push_back(test::sphere({0.12 * u(rng), 0.12 * u(rng), 0.06 * u(rng)}, Vec3::Zero(), r, 1e-5 + 4e-5 * u(rng)));
  }
  for (int k = 0; k < straws; ++k) {
    StrawProperties p;
    p.outer_radius_m = 0.001 + 0.0015 * u(rng);
    p.wall_m = 0.3 * p.outer_radius_m;
    p.bending_modulus_pa = 1e8;
    const double phi = 2 * std::numbers::pi * u(rng);
    const double tilt = 0.4 * (u(rng) - 0.5);
    const Vec3 d(std::cos(phi) * std::cos(tilt), std::sin(phi) * std::cos(tilt), std::sin(tilt));
    const double length = 0.02 + 0.03 * u(rng);
    Vec3 start(0.12 * u(rng), 0.12 * u(rng), 0.06 * u(rng));
    if (lateral == LateralBoundary::walls) {
      // Keep the whole straw inside the footprint.
      for (int a = 0; a < 2; ++a) start[a] = std::clamp(start[a], 0.0, 0.12) * 0.5 + 0.03 - 0.5 * length * d[a];
    }
    c.straws.push_back(test::straight_straw(start, d, length, 2 + static_cast<int>(6 * u(rng)), p));
  }
  c.integration.dt_s = 1e-7;
  return c;
}

void expect_same_pairs(const Simulation& sim) {
  const auto grid = sim.neighbour_pairs(false);
  const auto brute = sim.neighbour_pairs(true);
  EXPECT_EQ(grid.sphere_sphere, brute.sphere_sphere);
  EXPECT_EQ(grid.sphere_segment, brute.sphere_segment);
  EXPECT_EQ(grid.segment_segment, brute.segment_segment);
  // The scenes are dense enough for every kind of pair to occur.
  EXPECT_GT(brute.sphere_sphere.size(), 10u);
  EXPECT_GT(brute.sphere_segment.size(), 5u);
  EXPECT_GT(brute.segment_segment.size(), 2u);
}

TEST(NeighbourSearch, EqualsBruteForceWithWalls) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    Simulation sim(random_scene(seed, LateralBoundary::walls, 600, 40));
    expect_same_pairs(sim);
  }
}

TEST(NeighbourSearch, EqualsBruteForcePeriodic) {
  for (std::uint64_t seed = 11; seed <= 14; ++seed) {
    Simulation sim(random_scene(seed, LateralBoundary::periodic, 600, 40));
    expect_same_pairs(sim);
  }
}

TEST(NeighbourSearch, EqualsBruteForceAfterMotion) {
  SimulationConfig c = random_scene(21, LateralBoundary::periodic, 400, 30);
  for (auto& m : c.contact.materials) m.youngs_modulus_pa = 1e6;  // soft: the random overlaps stay tame
  for (SphereSpec& s : c.spheres) s.velocity = Vec3(0.3, -0.2, 0.1);
  c.integration.dt_s = 0.9 * c.integration.dt_safety_factor * critical_time_step_s(c);
  Simulation sim(c);
  while (sim.time_s() < 0.02) sim.step(c.integration.dt_s);  // bodies cross the periodic sides
  expect_same_pairs(sim);
}

TEST(NeighbourSearch, AdjacentSegmentsOfAStrawAreNeverPaired) {
  SimulationConfig c = test::empty_box(0.1);
  // A straw folded into a tight zig-zag: segments 0 and 2 touch, 0 and 1 share a node.
  StrawSpec s;
  s.properties.bending_modulus_pa = 1e8;
  s.nodes = {{0.02, 0.05, 0.05}, {0.04, 0.05, 0.05}, {0.02, 0.052, 0.05}, {0.04, 0.054, 0.05}};
  for (std::size_t j = 1; j < s.nodes.size(); ++j) {
    // Equal segment lengths (validate checks them): scale each to 20 mm.
    const Vec3 d = (s.nodes[j] - s.nodes[j - 1]).normalized();
    s.nodes[j] = s.nodes[j - 1] + 0.02 * d;
  }
  c.straws.push_back(s);
  c.integration.dt_s = 1e-7;
  Simulation sim(c);
  const auto pairs = sim.neighbour_pairs(false);
  for (const auto& [a, b] : pairs.segment_segment) EXPECT_GE(b - a, 2u);
  EXPECT_EQ(pairs.segment_segment, sim.neighbour_pairs(true).segment_segment);
  EXPECT_FALSE(pairs.segment_segment.empty());  // 0–2 and 1–3 are two apart and close
}

}  // namespace
}  // namespace winnow::engine
