// SPDX-License-Identifier: MIT
// Stability of the validated time step in the straw bed's worst moment, and loud failure when a
// simulation blows up anyway.
//
// The NaN of the small preset with soft straw (E_e = 1e7 Pa, 3 segments, issue of the bed under
// agitation): the whole bed lands on the grating at ~2.5 m/s in the box frame, and the light end
// nodes (half a segment's mass) of criss-crossed straws are pressed between a bar and the straws
// above, several contacts at once. The old critical step took one undamped end-node contact with
// steel at a reference speed without the box speed (the box was still when the step was
// chosen), which left dt·ω of the real contacts above the damped Verlet limit: a period-2
// oscillation of the overlaps grew within ~50 steps into NaN, and straws flung out of the box
// were reported "passed" on the way.

#include "scenes.hpp"
#include "winnow/engine/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace winnow::engine {
namespace {

struct CountPassed : Observer {
  int passed = 0;
  void on_passed(const PassedBody&) override { ++passed; }
};

// The crop of the report: soft axial modulus, 3 segments, the small preset's contact table.
SimulationConfig soft_straw_box() {
  SimulationConfig c;
  c.box.length_x_m = 0.15;
  c.box.length_y_m = 0.15;
  c.box.height_m = 0.2;
  c.box.oscillation.enabled = false;  // still, as while the experiment settles (A, f as agitated)
  for (auto& m : c.contact.materials) m.youngs_modulus_pa = 5e7;
  auto set = [&c](Material a, Material b, double mu, double e) {
    c.contact.pairs[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] = {mu, e, 0.0};
    c.contact.pairs[static_cast<std::size_t>(b)][static_cast<std::size_t>(a)] = {mu, e, 0.0};
  };
  set(Material::straw, Material::straw, 0.6, 0.3);
  set(Material::straw, Material::steel, 0.4, 0.4);
  set(Material::grain, Material::straw, 0.5, 0.4);
  return c;
}

StrawProperties soft_straw() {
  StrawProperties p;
  p.tensile_modulus_pa = 1e7;
  return p;
}

// `count` straws, alternately along x and y, stacked so that their first (end) nodes form one
// column over the bar crossing at (0.03, 0.03), all falling at `speed`.
void add_end_node_column(SimulationConfig& c, int count, double speed) {
  const double r = soft_straw().outer_radius_m;
  for (int k = 0; k < count; ++k) {
    const double z = r + 2.0 * r * k + 1e-4 * (k + 1);
    const Vec3 dir = k % 2 == 0 ? Vec3::UnitX() : Vec3::UnitY();
    StrawSpec s = test::straight_straw(Vec3(0.03, 0.03, z), dir, 0.08, 3, soft_straw());
    s.velocities.assign(s.nodes.size(), Vec3(0.0, 0.0, -speed));
    c.straws.push_back(std::move(s));
  }
}

// The soft box with such a column, stepped at the validated step, with `threads` engine threads.
SimulationConfig column_at_validated_step(int count, double speed, int threads = 1) {
  SimulationConfig c = soft_straw_box();
  add_end_node_column(c, count, speed);
  c.integration.dt_s = c.integration.dt_safety_factor * critical_time_step_s(c);
  c.integration.threads = threads;
  return c;
}

TEST(Stability, EndNodeColumnLandingOnABarCrossingStaysBoundedAtTheValidatedStep) {
  const SimulationConfig c = column_at_validated_step(10, 2.5);
  Simulation sim(c);
  CountPassed passed;
  double fastest = 0.0;
  const auto steps = static_cast<int>(0.01 / c.integration.dt_s);
  for (int i = 0; i < steps; ++i) {
    ASSERT_NO_THROW(sim.step(c.integration.dt_s, &passed)) << "step " << i;
    for (const Vec3& v : sim.straw_node_velocities()) fastest = std::max(fastest, v.norm());
  }
  // An end node can rebound at about twice the landing speed (a light node between two
  // contacts); a blow-up goes far beyond, or to NaN.
  EXPECT_TRUE(std::isfinite(fastest) && fastest < 3.0 * 2.5) << "fastest node " << fastest << " m/s";
  EXPECT_EQ(passed.passed, 0);
  EXPECT_EQ(sim.straw_count(), 10u);
}

TEST(Stability, CriticalStepCountsTheBoxSpeedWhileTheBoxIsStill) {
  SimulationConfig c = soft_straw_box();
  add_end_node_column(c, 1, 0.0);
  const double still = critical_time_step_s(c);
  c.box.oscillation.enabled = true;
  EXPECT_EQ(critical_time_step_s(c), still);
}

TEST(Stability, CriticalStepCoversTwoStrawEndNodes) {
  // The contact of two end nodes (m* = m_end/2, R* = R/2) is stiffer than an end node on steel:
  // with the straws' springs made very soft, it is what limits the step.
  SimulationConfig c = soft_straw_box();
  add_end_node_column(c, 1, 0.0);
  c.straws[0].properties.bending_modulus_pa = 1e6;
  c.straws[0].properties.tensile_modulus_pa = 1e5;
  const std::vector<ConfigError> errors = [&] {
    SimulationConfig too_large = c;
    too_large.integration.dt_safety_factor = 1.0;
    too_large.integration.dt_s = 2.0 * critical_time_step_s(c);
    return validate(too_large);
  }();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].expected.find("two straws' end nodes"), std::string::npos) << errors[0].message();
}

TEST(Stability, SetOscillationRejectsAStepTooLargeForTheNewMotion) {
  const SimulationConfig c = column_at_validated_step(1, 0.0);
  Simulation sim(c);
  OscillationSettings violent;
  violent.amplitude_m = 0.5;
  violent.frequency_hz = 20.0;  // 63 m/s box speed
  EXPECT_THROW(sim.set_oscillation(violent), InvalidConfig);
  OscillationSettings agitation = c.box.oscillation;
  agitation.enabled = true;
  EXPECT_NO_THROW(sim.set_oscillation(agitation));
}

// Both run with 1 and 2 threads: the step is one parallel region whose threads must all leave
// it on a run-away (found by the drift, before the forces, or by the second half kick).
TEST(Stability, NonFiniteStateThrowsNamingTheBodyAndIsNeverReportedPassed) {
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    const SimulationConfig c = column_at_validated_step(2, 0.0, threads);
    Simulation sim(c);
    CountPassed passed;
    sim.step(c.integration.dt_s, &passed);
    sim.set_node_external_force(sim.straw_first_node(1) + 2, Vec3(0.0, 0.0, std::nan("")));
    try {
      sim.step(c.integration.dt_s, &passed);
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("straw id 1 node 2"), std::string::npos) << what;
      EXPECT_NE(what.find("step 2"), std::string::npos) << what;
    }
    EXPECT_EQ(passed.passed, 0);
  }
}

TEST(Stability, RunawayBodyThrowsBeforeItLeavesTheBox) {
  // A body moving more than the smallest radius per step is a blow-up, not a passing body.
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    const SimulationConfig c = column_at_validated_step(1, 0.0, threads);
    Simulation sim(c);
    CountPassed passed;
    const double too_fast = 1.5 * 0.002 / c.integration.dt_s;
    for (std::uint32_t j = 0; j < 4; ++j) sim.set_node_velocity(j, Vec3(0.0, 0.0, -too_fast));
    EXPECT_THROW(sim.step(c.integration.dt_s, &passed), std::runtime_error);
    EXPECT_EQ(passed.passed, 0);
  }
}

}  // namespace
}  // namespace winnow::engine
