// SPDX-License-Identifier: MIT
// Bit-for-bit repeatability: the same config and thread count give the same trajectory, and
// (by the per-pair buffer design, simulation.hpp) 1 and 2 threads give the same one too.
#include "scenes.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace winnow::engine {
namespace {

// A shaken grating box with a straw layer and grain on top: every kind of contact, passing bodies.
SimulationConfig shaken_mixture(int threads) {
  SimulationConfig c;
  c.box.length_x_m = 0.06;
  c.box.length_y_m = 0.06;
  c.box.height_m = 0.1;
  c.box.oscillation = {0.01, 5.0, 0.0, true};
  c.integration.threads = threads;
  c.integration.dt_s = 5e-6;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StrawProperties p;
  p.bending_modulus_pa = 1e9;
  for (int k = 0; k < 12; ++k) {
    const double y = 0.005 + 0.05 * u(rng);
    const double z = 0.004 + 0.0041 * k;
    c.straws.push_back(test::straight_straw({0.005 + 0.01 * u(rng), y, z}, Vec3(1, 0, 0), 0.04, 4, p));
  }
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      for (int k = 0; k < 4; ++k) {
        const Vec3 x(0.005 + 0.01 * i + 0.001 * u(rng), 0.005 + 0.01 * j + 0.001 * u(rng), 0.0535 + 0.0045 * k);
        SphereSpec s = test::sphere(x, Vec3(0.1 * u(rng), 0.1 * u(rng), 0.0));
        s.radius_m = 0.0015 + 0.0007 * u(rng);
        c.spheres.push_back(s);
      }
    }
  }
  c.integration.dt_s = std::min(c.integration.dt_s, 0.9 * 0.5 * critical_time_step_s(c));
  return c;
}

struct Trace {
  std::vector<Vec3> spheres, nodes;
  std::vector<std::uint32_t> ids;
  std::vector<PassedBody> passed;
  std::size_t grain_on_straw = 0;  // sphere–segment pairs within the skin at the end
};

Trace run(int threads, int steps) {
  struct Rec : Observer {
    std::vector<PassedBody>* out;
    void on_passed(const PassedBody& b) override { out->push_back(b); }
  } rec;
  Trace t;
  rec.out = &t.passed;
  const SimulationConfig c = shaken_mixture(threads);
  Simulation sim(c);
  for (int s = 0; s < steps; ++s) sim.step(c.integration.dt_s, &rec);
  t.spheres.assign(sim.sphere_positions().begin(), sim.sphere_positions().end());
  t.nodes.assign(sim.straw_node_positions().begin(), sim.straw_node_positions().end());
  t.ids.assign(sim.sphere_ids().begin(), sim.sphere_ids().end());
  t.grain_on_straw = sim.neighbour_pairs(false).sphere_segment.size();
  return t;
}

bool bitwise_equal(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

TEST(Determinism, SameConfigSameThreadsSameBits) {
  const Trace a = run(1, 6000);
  const Trace b = run(1, 6000);
  EXPECT_TRUE(bitwise_equal(a.spheres, b.spheres));
  EXPECT_TRUE(bitwise_equal(a.nodes, b.nodes));
  EXPECT_EQ(a.ids, b.ids);
  ASSERT_EQ(a.passed.size(), b.passed.size());
}

TEST(Determinism, OneAndTwoThreadsGiveTheSameBits) {
  const Trace a = run(1, 6000);
  const Trace b = run(2, 6000);
  EXPECT_TRUE(bitwise_equal(a.spheres, b.spheres));
  EXPECT_TRUE(bitwise_equal(a.nodes, b.nodes));
  EXPECT_EQ(a.ids, b.ids);
  // The grain really landed on the straw (contacts of every kind took place).
  EXPECT_GT(a.grain_on_straw, 0u);
  EXPECT_EQ(a.passed.size(), b.passed.size());
}

}  // namespace
}  // namespace winnow::engine
