// SPDX-License-Identifier: MIT
// validate(): every bad field is named, with its value and the allowed range; nothing clamped.
#include "scenes.hpp"

#include <gtest/gtest.h>

namespace winnow::engine {
namespace {

SimulationConfig good() {
  SimulationConfig c;
  c.spheres.push_back(test::sphere({0.1, 0.1, 0.05}));
  c.straws.push_back(test::straight_straw({0.05, 0.2, 0.05}, Vec3(1, 0, 0), 0.15, 8));
  c.integration.dt_s = 5e-6;
  return c;
}

// The one error validate() reports for `c`, which must name `field`.
void expect_error(const SimulationConfig& c, const std::string& field) {
  const auto errors = validate(c);
  ASSERT_FALSE(errors.empty()) << "expected an error on " << field;
  bool found = false;
  for (const ConfigError& e : errors) {
    if (e.field == field) {
      found = true;
      EXPECT_FALSE(e.value.empty());
      EXPECT_FALSE(e.expected.empty());
    }
  }
  EXPECT_TRUE(found) << field << " not named; first error: " << errors.front().message();
  EXPECT_THROW(Simulation{c}, InvalidConfig);
}

TEST(Config, DefaultsWithBodiesAreValid) {
  EXPECT_TRUE(validate(good()).empty()) << validate(good()).front().message();
  EXPECT_NO_THROW(Simulation{good()});
}

TEST(Config, NegativeAndZeroValuesAreNamed) {
  SimulationConfig c = good();
  c.spheres[0].radius_m = -0.001;
  expect_error(c, "spheres[0].radius_m");
  c = good();
  c.spheres[0].mass_kg = 0.0;
  expect_error(c, "spheres[0].mass_kg");
  c = good();
  c.box.grating.aperture_m = 0.0;
  expect_error(c, "box.grating.aperture_m");
  c = good();
  c.integration.dt_s = 0.0;
  expect_error(c, "integration.dt_s");
  c = good();
  c.straws[0].properties.bending_modulus_pa = -1.0;
  expect_error(c, "straws[0].properties.bending_modulus_pa");
  c = good();
  c.contact.pairs[0][1].restitution = 0.0;
  c.contact.pairs[1][0].restitution = 0.0;
  expect_error(c, "contact.pairs[0][1].restitution");
  c = good();
  c.integration.threads = 0;
  expect_error(c, "integration.threads");
}

TEST(Config, WallThickerThanStrawRadiusIsRejected) {
  SimulationConfig c = good();
  c.straws[0].properties.wall_m = 0.003;  // R = 2 mm
  expect_error(c, "straws[0].properties.wall_m");
  EXPECT_NE(validate(c).front().expected.find("outer_radius_m"), std::string::npos);
}

TEST(Config, MissingBodyDataIsRejected) {
  SimulationConfig c = good();
  c.straws[0].nodes.resize(1);  // a straw needs two nodes
  expect_error(c, "straws[0].nodes");
  c = good();
  c.straws[0].velocities.resize(3);  // none or one per node
  expect_error(c, "straws[0].velocities");
}

TEST(Config, TooLargeTimeStepNamesTheLargestStableStep) {
  SimulationConfig c = good();
  const double limit = c.integration.dt_safety_factor * critical_time_step_s(c);
  c.integration.dt_s = 1.5 * limit;
  expect_error(c, "integration.dt_s");
  const std::string expected = validate(c).front().expected;
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", limit);
  EXPECT_NE(expected.find(text), std::string::npos) << expected;
  c.integration.dt_s = 0.99 * limit;
  EXPECT_TRUE(validate(c).empty());
}

TEST(Config, LocalDampingCoefficientIsCheckedAndShrinksTheStableStep) {
  SimulationConfig c = good();
  c.damping.model = DampingModel::local;
  for (double lambda : {-0.1, 1.0, 1.5}) {
    c.damping.local_coefficient = lambda;
    expect_error(c, "damping.local_coefficient");
  }
  // The coefficient acts only with the local model: set alone, it is an error, not ignored.
  c = good();
  c.damping.local_coefficient = 0.3;
  expect_error(c, "damping.local_coefficient");
  // Forces up to (1 + λ) times the springs': every critical step / √(1 + λ) (config.hpp).
  c = good();
  const double plain = critical_time_step_s(c);
  c.damping.model = DampingModel::local;
  c.damping.local_coefficient = 0.44;
  EXPECT_NEAR(critical_time_step_s(c), plain / 1.2, 1e-12 * plain);
  c.damping.local_coefficient = 0.0;
  EXPECT_EQ(critical_time_step_s(c), plain);
}

TEST(Config, BoxSmallerThanAStrawIsRejected) {
  SimulationConfig c = good();
  c.box.length_x_m = 0.1;
  c.box.length_y_m = 0.1;
  c.box.height_m = 0.1;  // space diagonal 0.17 m
  c.spheres.clear();
  c.straws[0] = test::straight_straw({0.01, 0.01, 0.01}, Vec3(1, 1, 1).normalized(), 0.25, 8);
  expect_error(c, "box.length_x_m");
}

TEST(Config, BodiesOutsideTheBoxAndBadTorsionAreRejected) {
  SimulationConfig c = good();
  c.spheres[0].position.x() = 0.5;
  expect_error(c, "spheres[0].position.x");
  c = good();
  c.straws[0].properties.shear_modulus_pa = -1e8;  // a shear modulus is ≥ 0 (0: no torsion)
  expect_error(c, "straws[0].properties.shear_modulus_pa");
  c = good();
  c.straws[0].spins_rad_per_s = {1.0};  // one per segment, or none
  expect_error(c, "straws[0].spins_rad_per_s");
  c = good();
  c.contact.pairs[0][2].friction = 0.3;  // asymmetric pair table
  expect_error(c, "contact.pairs[2][0].friction");
}

// Torsion (straw.hpp) is valid at any G ≥ 0 and sets no time step (the spins go through the
// torsion springs implicitly): the critical step is the same with and without it.
TEST(Config, TorsionIsValidAndSetsNoTimeStep) {
  SimulationConfig c = good();
  const double without = critical_time_step_s(c);
  c.straws[0].properties.shear_modulus_pa = 4e8;
  EXPECT_TRUE(validate(c).empty()) << validate(c).front().message();
  EXPECT_EQ(critical_time_step_s(c), without);
}

TEST(Config, AddedBodiesAreValidatedToo) {
  Simulation sim(good());
  SphereSpec bad = test::sphere({0.1, 0.1, 0.1});
  bad.radius_m = -1.0;
  const std::vector<SphereSpec> spheres{bad};
  EXPECT_THROW(sim.add_spheres(spheres), InvalidConfig);
  EXPECT_EQ(sim.sphere_count(), 1u);
  const std::vector<SphereSpec> ok{test::sphere({0.2, 0.1, 0.1})};
  const auto ids = sim.add_spheres(ok);
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_EQ(ids[0], 1u);
  EXPECT_EQ(sim.sphere_count(), 2u);
}

TEST(Config, PeriodicSidesMustHoldAWholeNumberOfBarPitches) {
  // Bars at k·p for every k (box.hpp): only a side of n·p repeats the grating with the box. The
  // 0.30 m default box is 20 pitches of 15 mm; 0.17 m (the convergence study's first periodic box)
  // is 11.33 pitches.
  SimulationConfig c = good();
  c.box.lateral = LateralBoundary::periodic;
  c.straws[0] = test::straight_straw({0.05, 0.2, 0.05}, Vec3(1, 0, 0), 0.06, 4);  // under half the box
  EXPECT_TRUE(validate(c).empty()) << validate(c).front().message();
  c.box.length_x_m = 0.17;
  expect_error(c, "box.length_x_m");
  const auto errors = validate(c);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].expected.find("0.165 or 0.18 m"), std::string::npos) << errors[0].message();
  c.box.length_x_m = 12 * 0.015;  // not exactly 0.18 in binary: the rule allows rounding
  EXPECT_TRUE(validate(c).empty()) << validate(c).front().message();
  c.box.length_y_m = 0.2951;
  expect_error(c, "box.length_y_m");
  c.box.grating.enabled = false;  // a closed floor has no lattice to repeat
  EXPECT_TRUE(validate(c).empty());
  c.box.grating.enabled = true;
  c.box.lateral = LateralBoundary::walls;  // walls: a partial aperture at a wall is a real box's
  EXPECT_TRUE(validate(c).empty());
}

}  // namespace
}  // namespace winnow::engine
