// SPDX-License-Identifier: MIT
// Local non-viscous damping (config.hpp, DampingSettings; Cundall 1987, Yade, PFC): the rebound
// of a linear contact, gravity and the box's inertia left alone, the torque damped against ω.
#include "scenes.hpp"
#include "winnow/engine/contact_law.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace winnow::engine {
namespace {

using test::empty_box;
using test::set_all_pairs;
using test::sphere;

// A sphere hits the solid floor of a still box head on: linear contact without dashpot (e = 1),
// no gravity, no friction. k_n = 1e4 N/m, m = 45 mg: half period π √(m/k) = 0.21 ms, 420 steps.
double local_damping_bounce(double lambda, double speed) {
  SimulationConfig c = empty_box(0.1);
  c.contact.normal_model = NormalModel::linear;
  set_all_pairs(c, 0.0, 1.0);
  c.damping.model = DampingModel::local;
  c.damping.local_coefficient = lambda;
  c.integration.dt_s = 5e-7;
  c.spheres = {sphere({0.05, 0.05, 0.0021}, {0, 0, -speed})};
  Simulation sim(c);
  bool touched = false;
  for (int i = 0; i < 400000; ++i) {
    sim.step(c.integration.dt_s);
    const double z = sim.sphere_positions()[0].z();
    if (z < 0.002) touched = true;
    if (touched && z > 0.002) return sim.sphere_velocities()[0].z() / speed;
  }
  return -1.0;
}

// The force is (1 + λ) k δ while the sphere goes in and (1 − λ) k δ while it comes out, so
// e = √((1 − λ)/(1 + λ)), whatever the speed.
TEST(LocalDamping, LinearBounceHasTheRestitutionOfTheScheme) {
  for (double lambda : {0.0, 0.1, 0.3, 0.5, 0.8}) {
    const double expected = std::sqrt((1.0 - lambda) / (1.0 + lambda));
    for (double speed : {0.1, 1.0}) {
      // 2 %: the result is exact in continuous time; the residue is the step's (the switch from
      // 1 + λ to 1 − λ falls between two steps).
      EXPECT_NEAR(local_damping_bounce(lambda, speed), expected, 0.02 * expected)
          << "lambda " << lambda << " speed " << speed;
    }
  }
}

// Gravity and the box's inertial force are never damped: with λ = 0.8, spheres falling (and
// spinning) in the oscillating box without touching anything move bit for bit as without.
TEST(LocalDamping, GravityAndTheBoxInertiaAreNotDamped) {
  SimulationConfig c = empty_box(0.2);
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  c.box.height_m = 0.4;
  c.box.oscillation.enabled = true;
  c.integration.dt_s = 1e-5;
  c.spheres = {sphere({0.1, 0.1, 0.3}, {0.3, 0.2, 0.0}), sphere({0.05, 0.05, 0.3})};
  c.spheres[1].angular_velocity = Vec3(10.0, 0.0, -5.0);
  SimulationConfig damped = c;
  damped.damping.model = DampingModel::local;
  damped.damping.local_coefficient = 0.8;
  Simulation plain(c), local(damped);
  for (int i = 0; i < 15000; ++i) {  // 0.15 s; the spheres fall 0.06-0.2 m in the box frame
    plain.step(c.integration.dt_s);
    local.step(c.integration.dt_s);
  }
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(local.sphere_positions()[k], plain.sphere_positions()[k]);
    EXPECT_EQ(local.sphere_velocities()[k], plain.sphere_velocities()[k]);
    EXPECT_EQ(local.sphere_angular_velocities()[k], plain.sphere_angular_velocities()[k]);
  }
  EXPECT_GT(std::abs(plain.sphere_positions()[0].z() - 0.3), 0.01);  // it moved
}

// A kernel resting on the floor (gravity along −z, Hertz, E = 5e7 Pa): its contact force from the
// overlap, F_n = (4/3) E* √r δ^{3/2} (R* = r on a wall).
double resting_contact_force_n(const Simulation& sim, double r) {
  const MaterialProperties grain{}, steel{};  // the defaults empty_box keeps
  const double overlap = r - sim.sphere_positions()[0].z();
  return 4.0 / 3.0 * effective_modulus_pa(grain, steel) * std::sqrt(r) * std::pow(overlap, 1.5);
}

struct FloorRolling {
  double deceleration_m_per_s2;
  double normal_force_n;  ///< while rolling
};

// A kernel settles on the floor, then rolls along x at v0 with ω = v0/r; the deceleration is
// measured over 80 ms after 10 ms in which the rolling spring loads to its cap.
FloorRolling floor_rolling(double lambda) {
  constexpr double mu_r = 0.1, r = 0.002, v0 = 0.2;
  SimulationConfig c = empty_box(0.2);
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  set_all_pairs(c, 0.5, 0.5, mu_r);
  c.integration.dt_s = 2e-6;
  if (lambda > 0.0) {
    c.damping.model = DampingModel::local;
    c.damping.local_coefficient = lambda;
  }
  c.spheres = {sphere({0.05, 0.1, r})};
  Simulation sim(c);
  for (int i = 0; i < 25000; ++i) sim.step(c.integration.dt_s);  // 50 ms: settle on the floor
  sim.set_sphere_velocity(0, Vec3(v0, 0, 0), Vec3(0, v0 / r, 0));
  for (int i = 0; i < 5000; ++i) sim.step(c.integration.dt_s);
  const double v1 = sim.sphere_velocities()[0].x();
  constexpr int steps = 40000;
  for (int i = 0; i < steps; ++i) sim.step(c.integration.dt_s);
  const double v2 = sim.sphere_velocities()[0].x();
  return {(v1 - v2) / (steps * c.integration.dt_s), resting_contact_force_n(sim, r)};
}

// Rolling against the constant torque M = μ_r R* F_n (R* = r) without slip, I = 2/5 m r²: the
// kernel decelerates at 5 M / (7 m r) = (5/7) μ_r F_n / m. With local damping the friction force
// (against v) and the torque (against ω) both grow by 1 + λ, and so does the deceleration.
TEST(LocalDamping, TorqueIsDampedAgainstTheAngularVelocity) {
  constexpr double mu_r = 0.1, m = 4.5e-5;
  for (double lambda : {0.0, 0.3}) {
    const FloorRolling run = floor_rolling(lambda);
    const double expected = (1.0 + lambda) * 5.0 / 7.0 * mu_r * run.normal_force_n / m;
    // 1 %: the lever arm is r less half the overlap (1e-4 r).
    EXPECT_NEAR(run.deceleration_m_per_s2, expected, 0.01 * expected) << "lambda " << lambda;
  }
}

// With gravity left undamped the scheme has no single rest state: a body whose contact force F
// lies in [W/(1 + λ), W/(1 − λ)] (W its weight) is held by damping of at most λ F, as by static
// friction. The implicit sign keeps such a body still: it neither chatters nor creeps deeper.
TEST(LocalDamping, ABodyAtRestStaysStillWithinTheBandOfTheScheme) {
  constexpr double lambda = 0.3, r = 0.002, weight = 4.5e-5 * 9.81;
  SimulationConfig c = empty_box(0.2);
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  set_all_pairs(c, 0.5, 0.5);
  c.integration.dt_s = 2e-6;
  c.damping.model = DampingModel::local;
  c.damping.local_coefficient = lambda;
  c.spheres = {sphere({0.05, 0.1, r})};
  Simulation sim(c);
  for (int i = 0; i < 25000; ++i) sim.step(c.integration.dt_s);  // 50 ms
  const double z = sim.sphere_positions()[0].z();
  for (int i = 0; i < 50000; ++i) sim.step(c.integration.dt_s);  // 0.1 s more
  EXPECT_EQ(sim.sphere_positions()[0].z(), z);
  EXPECT_LT(std::abs(sim.sphere_velocities()[0].z()), 1e-15);
  const double f = resting_contact_force_n(sim, r);
  EXPECT_GE(f, weight / (1.0 + lambda));
  EXPECT_LE(f, weight / (1.0 - lambda));
}

// The straw's internal springs are damped too: a free one-segment straw (no internal viscous
// damping, no gravity, no contact) whose ends fly apart oscillates axially, and each extreme of
// its stretch is √((1 − λ)/(1 + λ)) times the one before, as for the bounce (one spring, m*).
TEST(LocalDamping, StrawSpringsAreDamped) {
  constexpr double lambda = 0.4;
  StrawProperties p;
  p.damping_ratio = 0.0;
  SimulationConfig c = empty_box(0.1);
  c.damping.model = DampingModel::local;
  c.damping.local_coefficient = lambda;
  c.integration.dt_s = 1e-7;  // the axial period is 67 µs
  StrawSpec straw = test::straight_straw({0.04, 0.05, 0.05}, Vec3::UnitX(), 0.02, 1, p);
  straw.velocities = {Vec3(-0.01, 0, 0), Vec3(0.01, 0, 0)};
  c.straws = {straw};
  Simulation sim(c);
  std::vector<double> extremes;
  double previous = 0.0, before = 0.0;
  for (int i = 0; i < 4000 && extremes.size() < 4; ++i) {
    sim.step(c.integration.dt_s);
    const auto x = sim.straw_node_positions();
    const double stretch = (x[1] - x[0]).norm() - 0.02;
    if (i > 1 && std::abs(previous) > std::abs(before) && std::abs(previous) >= std::abs(stretch)) {
      extremes.push_back(std::abs(previous));
    }
    before = previous;
    previous = stretch;
  }
  ASSERT_EQ(extremes.size(), 4u);
  const double expected = std::sqrt((1.0 - lambda) / (1.0 + lambda));
  for (std::size_t k = 1; k < extremes.size(); ++k) {
    EXPECT_NEAR(extremes[k] / extremes[k - 1], expected, 0.02 * expected) << "extreme " << k;  // 2 %, as the bounce
  }
}

}  // namespace
}  // namespace winnow::engine
