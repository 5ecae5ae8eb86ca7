// SPDX-License-Identifier: MIT
// Bit-for-bit repeatability: the same config and thread count give the same trajectory, and
// (by the per-pair buffer design and the ordered parallel rebuild, simulation.hpp) 1, 2 and 3
// threads give the same one too.
#include "scenes.hpp"

#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace winnow::engine {
namespace {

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
  const SimulationConfig c = test::shaken_mixture(threads);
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

// The default experiment's straw (8 segments, its materials, dt and skin; taken from
// experiment::initial_scene) as a dense bed: 0.05 m straws in crossed layers in a 0.06 m grating
// box, each layer pressed 2 % of a diameter into the one below, so that from the first step
// every segment touches several others (force sums whose order matters to the bit) and the floor;
// shaken, then the experiment's grain layer released on top. Every part of the rebuild
// (binning, the three searches, history carry-over, reverse indices) runs on each thread count
// over many rebuilds, with contacts of every pair type and histories carried across.
struct BedTrace {
  std::vector<Vec3> nodes, node_velocities, spheres;
  std::vector<double> spins;
  std::uint64_t rebuilds = 0;
  std::size_t straws = 0, segment_pairs = 0, grain_on_straw = 0, spheres_released = 0;
};

BedTrace shaken_bed(int threads, int steps_per_phase) {
  experiment::ExperimentConfig config = *experiment::preset("default");
  config.crop.straw_length_m = 0.05;
  config.settings.box_length_x_m = 0.06;
  config.settings.box_length_y_m = 0.06;
  config.settings.threads = threads;
  SimulationConfig scene = experiment::initial_scene(experiment::validate(config).value());
  const StrawProperties straw = scene.straws.at(0).properties;
  const double d = 2.0 * straw.outer_radius_m;
  const double length = config.crop.straw_length_m;
  const double side = config.settings.box_length_x_m;
  scene.straws.clear();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int layer = 0; layer < 6; ++layer) {
    const double z = 0.5 * d + layer * 0.98 * d;
    for (double across = 0.6 * d; across < side - 0.6 * d; across += 1.25 * d) {
      const double along = 0.1 * d + (side - length - 0.2 * d) * u(rng);  // staggered ends
      const Vec3 start = layer % 2 == 0 ? Vec3(along, across, z) : Vec3(across, along, z);
      const Vec3 dir = layer % 2 == 0 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
      scene.straws.push_back(test::straight_straw(start, dir, length, config.crop.straw_segments, straw));
    }
  }
  scene.box.oscillation = {config.settings.amplitude_m, config.settings.frequency_hz, 0.0, true};
  Simulation sim(scene);
  for (int k = 0; k < steps_per_phase; ++k) sim.step(sim.dt_s());
  const auto grain = experiment::grain_release(config, sim.highest_straw_point_m(), sim.box_velocity_m_per_s());
  sim.add_spheres(grain);
  for (int k = 0; k < steps_per_phase; ++k) sim.step(sim.dt_s());
  BedTrace t;
  t.nodes.assign(sim.straw_node_positions().begin(), sim.straw_node_positions().end());
  t.node_velocities.assign(sim.straw_node_velocities().begin(), sim.straw_node_velocities().end());
  t.spins.assign(sim.straw_spins().begin(), sim.straw_spins().end());
  t.spheres.assign(sim.sphere_positions().begin(), sim.sphere_positions().end());
  t.rebuilds = sim.neighbour_rebuild_count();
  t.straws = sim.straw_count();
  const auto pairs = sim.neighbour_pairs(false);
  t.segment_pairs = pairs.segment_segment.size();
  t.grain_on_straw = pairs.sphere_segment.size();
  t.spheres_released = grain.size();
  return t;
}

TEST(Determinism, StrawBedAndMixtureGiveTheSameBitsOnOneTwoAndThreeThreads) {
  constexpr int steps = 1500;  // per phase: 12 ms of shaking (dt 8.2 µs), then 12 ms with grain
  const BedTrace one = shaken_bed(1, steps);
  // The scene is what the test claims (as written: 72 straws, 648 nodes, 89 rebuilds, 1 620
  // segment pairs within the skin, 16 kernels, 35 kernel–segment pairs at the end; with the
  // engine's 0.4 mm skin before the experiment's 1.2 mm, 261 rebuilds, 417 and 6 pairs): many
  // rebuilds, straw on straw and grain on straw.
  EXPECT_EQ(one.straws, 72u);
  EXPECT_GT(one.rebuilds, 50u);
  EXPECT_GT(one.segment_pairs, 300u);
  EXPECT_GT(one.spheres_released, 10u);
  EXPECT_GT(one.grain_on_straw, 0u);
  for (int threads : {2, 3}) {  // 3: blocks of unequal size
    SCOPED_TRACE(threads);
    const BedTrace many = shaken_bed(threads, steps);
    EXPECT_EQ(many.rebuilds, one.rebuilds);
    EXPECT_TRUE(bitwise_equal(many.nodes, one.nodes));
    EXPECT_TRUE(bitwise_equal(many.node_velocities, one.node_velocities));
    EXPECT_TRUE(bitwise_equal(many.spheres, one.spheres));
    EXPECT_TRUE(many.spins.size() == one.spins.size() &&
                std::memcmp(many.spins.data(), one.spins.data(), one.spins.size() * sizeof(double)) == 0);
  }
}

}  // namespace
}  // namespace winnow::engine
