// SPDX-License-Identifier: MIT
// A loaded bed of straw must not make energy (issue 9). Without dampers (restitution 1, straw
// damping ratio 0) the only forces that are not springs are the Coulomb caps of the tangential
// springs, which take energy out; the tangential springs' own energy is ≥ 0 and is 0 when no two
// bodies touch. So a scene that starts with every body apart and at rest can never have more
// kinetic + gravitational + normal-contact + straw-spring energy (Simulation::potential_energy_j,
// which leaves the tangential springs out) than it started with. The scene is a log-cabin stack:
// layers of parallel straws, each layer crossed at 90° with the one below, on the solid floor,
// every contact a crossing, with the default experiment's straw (0.15 m of 8 segments, torsion
// from straw_shear_modulus_pa), friction and time step. Before the contacts saw the spin a
// segment turned with over the drift (straw.hpp), this stack gained 1.6 µJ (0.7 % of its
// energy) in 0.3 s, and damped stacks 10 and 30 layers deep gained kinetic energy without end.
#include "scenes.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

namespace winnow::engine {
namespace {

SimulationConfig undamped_stack(int layers) {
  const experiment::ExperimentConfig preset = *experiment::preset("default");
  const SimulationConfig scene = experiment::initial_scene(experiment::validate(preset).value());
  SimulationConfig c = test::empty_box(0.16);
  c.box.height_m = 0.2;
  c.gravity_m_per_s2 = Vec3(0.0, 0.0, -9.81);
  c.contact = scene.contact;  // the experiment's materials and friction
  for (auto& row : c.contact.pairs) {
    for (auto& p : row) p.restitution = 1.0;
  }
  c.integration.dt_s = scene.integration.dt_s;
  StrawProperties straw = experiment::straw_properties(preset.crop);
  straw.damping_ratio = 0.0;
  const double r = straw.outer_radius_m;
  const double length = preset.crop.straw_length_m;
  const int segments = preset.crop.straw_segments;
  for (int k = 0; k < layers; ++k) {
    const double z = r * (1.0 + 2.0 * k) + 2e-6 * (k + 1);  // 2 µm apart: nothing touches at t = 0
    for (int i = 0; i < 12; ++i) {
      const double across = 0.0125 + 0.0125 * i;
      if (k % 2 == 1) {
        c.straws.push_back(test::straight_straw({across, 0.005, z}, Vec3(0, 1, 0), length, segments, straw));
      } else {
        c.straws.push_back(test::straight_straw({0.005, across, z}, Vec3(1, 0, 0), length, segments, straw));
      }
    }
  }
  return c;
}

TEST(StrawStack, UndampedFrictionalStackMakesNoEnergy) {
  const SimulationConfig stack = undamped_stack(4);
  ASSERT_GT(stack.straws.front().properties.shear_modulus_pa, 0.0) << "the stack needs torsion";
  const double dt = stack.integration.dt_s;
  Simulation sim(stack);
  const double e0 = sim.kinetic_energy_j() + sim.potential_energy_j();
  const int per_sample = static_cast<int>(0.01 / dt + 0.5);
  double highest = e0;
  double lowest = e0;
  for (int sample = 0; sample < 30; ++sample) {
    for (int n = 0; n < per_sample; ++n) sim.step(dt);
    const double e = sim.kinetic_energy_j() + sim.potential_energy_j();
    highest = std::max(highest, e);
    lowest = std::min(lowest, e);
  }
  // The stack settles (it falls by its sag and the 2 µm gaps): it lost energy to sliding.
  EXPECT_LT(lowest, e0);
  // Tolerance 1e-9 of E: far above the rounding of the energy sums (~1e-15 of E), far below
  // what the stack gained before the fix (7e-3 of E). (With friction off the same stack's E
  // stays at or below E0 too: the integrator takes 2e-6 of it in 0.3 s.)
  EXPECT_LE(highest - e0, 1e-9 * std::abs(e0)) << "E0 " << e0 << " J, highest " << highest << " J";
}

}  // namespace
}  // namespace winnow::engine
