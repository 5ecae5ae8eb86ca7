// SPDX-License-Identifier: MIT
// Rolling resistance on grain–straw contacts (contact_law.hpp, rolling_torque; straw.hpp): a
// kernel rolling along a straw lying on the floor decelerates as the constant-torque model says,
// and keeps rolling without it; its rolling history survives neighbour-list rebuilds.
#include "scenes.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace winnow::engine {
namespace {

constexpr double g = 9.81;

// The small experiment's contact settings with the crop's grain rolling friction μ_r, which the
// experiment gives every grain pair, grain–straw included (E = 1e7 Pa, e = 0.4 grain–straw).
struct Scene {
  SimulationConfig config;
  double kernel_radius_m, kernel_mass_kg, straw_radius_m;
};

Scene kernel_on_straw(double rolling_friction, double skin_m = 0.0004) {
  experiment::ExperimentConfig experiment = *experiment::preset("small");
  experiment.crop.grain_rolling_friction = rolling_friction;
  const experiment::CropParameters& crop = experiment.crop;
  const SimulationConfig small = experiment::initial_scene(experiment::validate(experiment).value());
  Scene s{test::empty_box(0.1), crop.grain_radius_m, crop.grain_mass_kg, crop.straw_radius_m};
  SimulationConfig& c = s.config;
  c.contact = small.contact;
  c.gravity_m_per_s2 = Vec3(0, 0, -g);
  c.integration.dt_s = 2e-6;
  c.integration.neighbour_skin_m = skin_m;
  // The straw along x on the floor, its nodes held (it is a support here, not under test).
  const double R = crop.straw_radius_m;
  c.straws = {test::straight_straw({0.01, 0.05, R}, Vec3::UnitX(), crop.straw_length_m, crop.straw_segments,
                                   experiment::straw_properties(crop))};
  // The kernel on top of the middle segment (x from 36.7 to 63.3 mm), exactly above the axis so
  // that it stays in the x–z plane; it rolls about 4–7 mm within that segment.
  c.spheres = {test::sphere({0.045, 0.05, 2.0 * R + crop.grain_radius_m}, Vec3::Zero(), crop.grain_radius_m,
                            crop.grain_mass_kg)};
  return s;
}

struct Rolling {
  double deceleration_m_per_s2;
  double start_speed_m_per_s;
  Vec3 end_velocity, end_angular_velocity;
};

// Settles the kernel on the straw (50 ms), sets it rolling along x at v0 (ω = v0/r about y),
// lets the rolling spring load (10 ms), and measures the deceleration over the next 80 ms.
Rolling roll_along_straw(const Scene& s, double v0 = 0.1) {
  Simulation sim(s.config);
  for (std::size_t j = 0; j < sim.straw_node_positions().size(); ++j) sim.set_node_fixed(j, true);
  const double dt = s.config.integration.dt_s;
  for (int i = 0; i < 25000; ++i) sim.step(dt);
  sim.set_sphere_velocity(0, Vec3(v0, 0, 0), Vec3(0, v0 / s.kernel_radius_m, 0));
  for (int i = 0; i < 5000; ++i) sim.step(dt);
  const double v1 = sim.sphere_velocities()[0].x();
  constexpr int steps = 40000;
  for (int i = 0; i < steps; ++i) sim.step(dt);
  const double v2 = sim.sphere_velocities()[0].x();
  return {(v1 - v2) / (steps * dt), v1, sim.sphere_velocities()[0], sim.sphere_angular_velocities()[0]};
}

// Rolling without slip against the constant torque M = μ_r R* F_n, R* = r R/(r + R), F_n = m g on
// top of the straw, lever a = r (less half the overlap, 1e-3 r here), I = 2/5 m r²:
//   m v̇ = F_t,  I ω̇ = −a F_t − M,  v = a ω  ⇒  v̇ = −M a/(I + m a²) = −(5/7) μ_r R* g / r.
TEST(GrainStrawRolling, KernelOnAStrawDeceleratesAsTheConstantTorqueModel) {
  for (double mu_r : {0.05, 0.2}) {
    const Scene s = kernel_on_straw(mu_r);
    const double r = s.kernel_radius_m, R = s.straw_radius_m;
    const double r_eff = r * R / (r + R);
    const double expected = 5.0 / 7.0 * mu_r * r_eff * g / r;
    const Rolling run = roll_along_straw(s);
    // 1 % (measured: 0.02 %): the lever arm is r and the normal force m g to 1e-3.
    EXPECT_NEAR(run.deceleration_m_per_s2, expected, 0.01 * expected) << "mu_r " << mu_r;
    EXPECT_GT(run.end_velocity.x(), 0.0) << "still rolling at the end of the window";
    EXPECT_EQ(run.end_velocity.y(), 0.0);  // it stayed on the ridge, in the x–z plane
  }
}

TEST(GrainStrawRolling, WithoutRollingFrictionItKeepsRolling) {
  const Rolling run = roll_along_straw(kernel_on_straw(0.0));
  // Nothing brakes a kernel rolling on a level straw: its speed stays within 0.1 % (the
  // tangential spring's start-up only), where μ_r = 0.05 loses 6 % over the same 80 ms.
  EXPECT_NEAR(run.end_velocity.x(), run.start_speed_m_per_s, 1e-3 * run.start_speed_m_per_s);
  EXPECT_LT(std::abs(run.deceleration_m_per_s2), 1e-3);
}

// A rebuild never changes a contact: with a skin so small that the lists are rebuilt every few
// steps, the kernel rolls bit for bit as with a skin so large that they never are (the rolling
// and tangential histories are carried over by stable ids).
TEST(GrainStrawRolling, RollingHistorySurvivesNeighbourRebuilds) {
  const Rolling often = roll_along_straw(kernel_on_straw(0.2, 2e-6));
  const Rolling never = roll_along_straw(kernel_on_straw(0.2, 0.03));
  EXPECT_EQ(often.end_velocity, never.end_velocity);
  EXPECT_EQ(often.end_angular_velocity, never.end_angular_velocity);
}

}  // namespace
}  // namespace winnow::engine
