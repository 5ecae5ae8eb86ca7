// SPDX-License-Identifier: MIT
// One straw against beam theory (DESIGN §6): cantilever and three-point-bending deflection,
// the first free-vibration frequency, and the axial stiffness E_e A / L.
#include "scenes.hpp"
#include "winnow/engine/straw.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace winnow::engine {
namespace {

constexpr double length = 0.1;

struct Geometry {
  double bending_modulus_pa;
  double radius_m;
  double wall_m;
};
// Three different E_b and R (and walls): soft and thin to stiff and thick.
const Geometry geometries[] = {{2e9, 0.0015, 0.00025}, {5e9, 0.002, 0.0003}, {8e9, 0.0025, 0.0004}};

StrawProperties properties(const Geometry& g) {
  StrawProperties p;
  p.bending_modulus_pa = g.bending_modulus_pa;
  p.outer_radius_m = g.radius_m;
  p.wall_m = g.wall_m;
  return p;
}

// A horizontal straw along x at mid-height of a still, gravity-free box.
SimulationConfig straw_scene(const StrawProperties& p, int segments) {
  SimulationConfig c = test::empty_box(0.2);
  c.straws.push_back(test::straight_straw({0.05, 0.1, 0.1}, Vec3(1, 0, 0), length, segments, p));
  c.integration.dt_s = 1.0;
  c.integration.dt_s = 0.9 * c.integration.dt_safety_factor * critical_time_step_s(c);
  return c;
}

double ei(const StrawProperties& p) { return p.bending_modulus_pa * straw_second_moment_m4(p); }

// Runs until the watched coordinate changes by less than 1e-9 relative over one period of ω.
double settle(Simulation& sim, std::size_t node, int axis, double omega) {
  const auto chunk = static_cast<std::uint64_t>(1.0 / (omega * sim.dt_s())) + 1;
  const double x0 = sim.straw_node_positions()[node][axis];
  double previous = 0.0;
  Observer none;
  for (int k = 0; k < 1000; ++k) {
    sim.run(chunk, none);
    const double d = sim.straw_node_positions()[node][axis] - x0;
    if (k > 4 && std::abs(d - previous) <= 1e-9 * std::abs(d)) return d;
    previous = d;
  }
  ADD_FAILURE() << "did not settle";
  return previous;
}

TEST(Straw, CantileverTipDeflectionWithinTwoPercentOfEulerBernoulli) {
  for (const Geometry& g : geometries) {
    for (int n : {8, 12}) {
      const StrawProperties p = properties(g);
      Simulation sim(straw_scene(p, n));
      sim.clamp_straw_end(0, false);
      const double delta_eb_target = 1e-4 * length;  // small: linear beam theory
      const double force = 3.0 * ei(p) * delta_eb_target / std::pow(length, 3);
      sim.set_node_external_force(static_cast<std::size_t>(n), Vec3(0, 0, -force));
      const double w1 = 1.875 * 1.875 * std::sqrt(ei(p) / (p.unit_mass_kg_per_m * std::pow(length, 4)));
      sim.set_background_damping(w1);  // ζ = 1/2 on the first mode: quasi-static
      const double delta = -settle(sim, static_cast<std::size_t>(n), 2, w1);
      const double delta_eb = force * std::pow(length, 3) / (3.0 * ei(p));
      // 2 % (DESIGN §6); the chain with a half-stiffness wall joint is 1 + 1/(2N²) soft (0.8 % at 8).
      EXPECT_NEAR(delta / delta_eb, 1.0, 0.02) << "E_b " << g.bending_modulus_pa << " R " << g.radius_m << " N " << n;
      // And it is the documented discretisation, to 0.1 % (what is left: geometric nonlinearity).
      EXPECT_NEAR(delta / delta_eb, 1.0 + 1.0 / (2.0 * n * n), 1e-3);
    }
  }
}

TEST(Straw, ThreePointBendingWithinTwoPercentOfEulerBernoulli) {
  for (const Geometry& g : geometries) {
    for (int n : {12, 16}) {
      const StrawProperties p = properties(g);
      Simulation sim(straw_scene(p, n));
      sim.set_node_fixed(0, true);  // pinned supports at both ends: span = length
      sim.set_node_fixed(static_cast<std::size_t>(n), true);
      const double force = 48.0 * ei(p) * 1e-4 * length / std::pow(length, 3);
      const auto centre = static_cast<std::size_t>(n / 2);
      sim.set_node_external_force(centre, Vec3(0, 0, -force));
      const double w1 = std::pow(std::numbers::pi / length, 2) * std::sqrt(ei(p) / p.unit_mass_kg_per_m);
      sim.set_background_damping(w1);
      const double delta = -settle(sim, centre, 2, w1);
      const double delta_eb = force * std::pow(length, 3) / (48.0 * ei(p));
      const double m = n / 2.0;
      // 2 % (DESIGN §6); the chain is 1 + 1/(2m²) soft for 2m segments (1.4 % at 12).
      EXPECT_NEAR(delta / delta_eb, 1.0, 0.02) << "E_b " << g.bending_modulus_pa << " R " << g.radius_m << " N " << n;
      EXPECT_NEAR(delta / delta_eb, 1.0 + 1.0 / (2.0 * m * m), 1e-3);  // the documented discretisation
    }
  }
}

// Pinned–pinned straw set vibrating in its first mode (initial velocity ∝ sin(π x/L), an exact
// eigenvector of the discrete chain); the frequency from the zero crossings of the centre node.
// 8 segments: the lumped chain's first frequency is [2 sin(π/2N)/(π/N)]² of the beam's, 1.3 % low
// at N = 8 (5 % at N = 4), inside the 5 % tolerance with margin; more segments only cost time.
TEST(Straw, FirstFreeVibrationFrequencyWithinFivePercentOfBeamTheory) {
  for (const Geometry& g : geometries) {
    const int n = 8;
    StrawProperties p = properties(g);
    p.damping_ratio = 0.0;
    SimulationConfig c = straw_scene(p, n);
    c.straws[0].velocities.resize(n + 1);
    for (int j = 0; j <= n; ++j) c.straws[0].velocities[static_cast<std::size_t>(j)] = Vec3(0, 0, 1e-3 * std::sin(std::numbers::pi * j / n));
    Simulation sim(c);
    sim.set_node_fixed(0, true);
    sim.set_node_fixed(static_cast<std::size_t>(n), true);
    const std::size_t centre = n / 2;
    const double z0 = sim.straw_node_positions()[centre].z();
    const double w_beam = std::pow(std::numbers::pi / length, 2) * std::sqrt(ei(p) / p.unit_mass_kg_per_m);
    std::vector<double> crossings;
    double previous = 0.0;
    const double dt = sim.dt_s();
    while (crossings.size() < 11 && sim.time_s() < 40.0 * 2 * std::numbers::pi / w_beam) {
      sim.step(dt);
      const double z = sim.straw_node_positions()[centre].z() - z0;
      if (sim.step_count() > 1 && ((previous < 0.0 && z >= 0.0) || (previous > 0.0 && z <= 0.0))) {
        crossings.push_back(sim.time_s() - dt * z / (z - previous));
      }
      previous = z;
    }
    ASSERT_GE(crossings.size(), 11u);
    const double half_period = (crossings.back() - crossings.front()) / 10.0;
    const double w = std::numbers::pi / half_period;
    EXPECT_NEAR(w / w_beam, 1.0, 0.05) << "E_b " << g.bending_modulus_pa;  // 5 % (DESIGN §6)
    const double discrete = std::pow(2.0 * std::sin(std::numbers::pi / (2.0 * n)) / (std::numbers::pi / n), 2);
    EXPECT_NEAR(w / w_beam, discrete, 2e-3);  // the documented lumped-mass chain, to 0.2 %
  }
}

TEST(Straw, AxialStiffnessIsTensileModulusTimesAreaOverLength) {
  for (const Geometry& g : geometries) {
    const int n = 8;
    StrawProperties p = properties(g);
    Simulation sim(straw_scene(p, n));
    sim.set_node_fixed(0, true);
    const double k = p.tensile_modulus_pa * straw_wall_area_m2(p) / length;
    const double force = k * 1e-5 * length;
    sim.set_node_external_force(static_cast<std::size_t>(n), Vec3(force, 0, 0));
    const double w1 = std::numbers::pi / 2.0 * std::sqrt(k * length / (p.unit_mass_kg_per_m * length * length));
    sim.set_background_damping(w1);
    const double extension = settle(sim, static_cast<std::size_t>(n), 0, w1);
    // Springs k_e = E_e A / l in series are exactly E_e A / L; 1e-4 covers the settling residue.
    EXPECT_NEAR(force / extension / k, 1.0, 1e-4);
  }
}

}  // namespace
}  // namespace winnow::engine
