// SPDX-License-Identifier: MIT
// validate() is the only way to a ValidExperiment (what run_experiment takes), every error names
// its field; the body count, the phase names and the number text the errors use.
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <type_traits>

namespace winnow::experiment {
namespace {

// Only validate() makes a ValidExperiment: it cannot be built from a config or default-built.
static_assert(!std::is_default_constructible_v<ValidExperiment>);
static_assert(!std::is_constructible_v<ValidExperiment, ExperimentConfig>);
static_assert(!std::is_convertible_v<ExperimentConfig, ValidExperiment>);
static_assert(!std::is_constructible_v<Validation, std::vector<ConfigError>>);
static_assert(std::is_convertible_v<const ValidExperiment&, const ExperimentConfig&>);

TEST(Validation, PresetsAreValidAndKeptAsGiven) {
  for (const auto& name : preset_names()) {
    const ExperimentConfig config = *preset(name);
    const Validation validation = validate(config);
    ASSERT_TRUE(validation.ok()) << name << ": " << validation.errors().front().message();
    EXPECT_TRUE(validation.errors().empty());
    const ValidExperiment& valid = validation.value();
    EXPECT_EQ(valid.crop().straw_length_m, config.crop.straw_length_m) << name;
    EXPECT_EQ(valid.settings().box_length_x_m, config.settings.box_length_x_m) << name;
    EXPECT_EQ(&valid.config().crop, &valid.crop());
  }
}

TEST(Validation, EveryProblemIsNamedAndNothingIsMade) {
  auto config = *preset("small");
  config.crop.straw_wall_m = 0.01;         // thicker than the radius
  config.settings.aperture_m = -1.0;
  const Validation validation = validate(config);
  EXPECT_FALSE(validation.ok());
  ASSERT_EQ(validation.errors().size(), 2u);
  EXPECT_EQ(validation.errors()[0].field, "crop.straw_wall_m");
  EXPECT_EQ(validation.errors()[0].value, "0.01");
  EXPECT_EQ(validation.errors()[1].field, "settings.aperture_m");
  try {
    (void)validation.value();
    FAIL() << "an invalid config gave a ValidExperiment";
  } catch (const engine::InvalidConfig& e) {
    EXPECT_EQ(e.errors().size(), 2u);
  }
  EXPECT_THROW((void)validate(config).value(), engine::InvalidConfig);
}

// The only error of `config` names `field`; empty when there is none or several.
std::string only_error_field(const ExperimentConfig& config) {
  const Validation validation = validate(config);
  return validation.errors().size() == 1 ? validation.errors()[0].field : std::string();
}

TEST(Validation, AgitationRampIsZeroOrHalfAPeriodAndEndsBeforeRelease) {
  auto config = *preset("small");  // 0.4 s of agitation at 3.5 Hz: at most 1.4 periods of ramp
  for (double ok : {0.0, 0.5, 1.0, 1.4}) {
    config.settings.agitation_ramp_periods = ok;
    EXPECT_TRUE(validate(config).ok()) << ok;
  }
  for (double bad : {-1.0, 0.2, 1.5, std::nan("")}) {
    config.settings.agitation_ramp_periods = bad;
    EXPECT_EQ(only_error_field(config), "settings.agitation_ramp_periods") << bad;
  }
}

TEST(Validation, PeriodicSidesNeedABoxTwiceTheStrawLength) {
  // The engine's check (one line per straw, at run time) comes first here, once, under the
  // settings field. Straws of 0.09 m, so that twice their length is a whole number of the 15 mm
  // bar pitches (12) that periodic sides need: 0.165 m (11 pitches) is too narrow.
  auto config = *preset("small");
  config.settings.lateral = engine::LateralBoundary::periodic;
  config.crop.straw_length_m = 0.09;
  config.settings.box_length_x_m = config.settings.box_length_y_m = 11 * 0.015;
  EXPECT_EQ(only_error_field(config), "settings.lateral");
  config.settings.box_length_x_m = config.settings.box_length_y_m = 2.0 * config.crop.straw_length_m;
  EXPECT_EQ(only_error_field(config), "settings.lateral");  // the engine refuses exactly two lengths (rounding)
  config.settings.box_length_x_m = config.settings.box_length_y_m = 13 * 0.015;  // 2.17 straw lengths
  EXPECT_TRUE(validate(config).ok()) << validate(config).errors().front().message();
}

TEST(Validation, PeriodicSidesHoldAWholeNumberOfBarPitches) {
  // The grating repeats with a periodic box only if each side is n (aperture + bar width): the
  // small preset's 15 mm pitch allows 0.165 and 0.18 m, not 0.17 m (11.33 pitches).
  auto config = *preset("small");
  config.settings.lateral = engine::LateralBoundary::periodic;
  config.settings.box_length_x_m = 0.17;
  config.settings.box_length_y_m = 0.18;
  EXPECT_EQ(only_error_field(config), "settings.box_length_x_m");
  config.settings.box_length_x_m = 0.18;
  config.settings.box_length_y_m = 0.17;
  EXPECT_EQ(only_error_field(config), "settings.box_length_y_m");
  config.settings.box_length_y_m = 0.18;
  EXPECT_TRUE(validate(config).ok()) << validate(config).errors().front().message();
  config.settings.lateral = engine::LateralBoundary::walls;  // walls: any box
  config.settings.box_length_x_m = config.settings.box_length_y_m = 0.17;
  EXPECT_TRUE(validate(config).ok());
}

TEST(Validation, BoxLowerThanTheRealFillIsRejected) {
  // The fill as initial_scene lays it, measured here: its highest point, plus the grain layer
  // (133 kernels of r = 2 mm fit in one lattice level of the 0.1 m box: 1.1 r + r above the straw).
  auto config = *preset("small");
  const engine::SimulationConfig scene = initial_scene(validate(config).value());
  double top = 0.0;
  for (const auto& straw : scene.straws) {
    for (const auto& node : straw.nodes) top = std::max(top, node.z());
  }
  const double needed = top + config.crop.straw_radius_m + 2.1 * config.crop.grain_radius_m;
  EXPECT_GT(needed, 0.09);  // the small fill stands about 0.1 m, far above a 35 %-coverage estimate (0.06 m)
  config.settings.box_height_m = needed + 1e-4;
  EXPECT_TRUE(validate(config).ok());
  config.settings.box_height_m = needed - 1e-4;
  const Validation low = validate(config);
  ASSERT_EQ(low.errors().size(), 1u);
  EXPECT_EQ(low.errors()[0].field, "settings.box_height_m");
  EXPECT_NE(low.errors()[0].message().find("the straw fill as laid stands"), std::string::npos) << low.errors()[0].message();
  // The default fill stands 0.46–0.48 m: the old 0.40 m box is too low.
  auto full = *preset("default");
  full.settings.box_height_m = 0.40;
  EXPECT_EQ(only_error_field(full), "settings.box_height_m");
}

// The grain layer is laid on a lattice of 2.3 r_max pitch across the box, every site held and
// shuffled whatever the kernel count: a 1 µm kernel in the small preset's 0.1 m box is 43 477²
// sites (15 GB), which stopped a server (test bus_fuzz, seed 1). Refused with its field, and the
// smallest radius the bound allows; a 20 µm kernel (2 173², under the 10⁷ bound) is not.
TEST(Validation, AKernelSoSmallThatItsLatticeFillsTheMemoryIsRejected) {
  auto config = *preset("small");
  config.crop.grain_radius_m = 1e-6;
  EXPECT_EQ(only_error_field(config), "crop.grain_radius_m");
  const std::string message = validate(config).errors()[0].message();
  EXPECT_NE(message.find("43477 × 43477"), std::string::npos) << message;
  // sqrt(0.1 · 0.1 / 10⁷) / 2.3 = 1.3749e-5 m: the radius named as the least accepted
  EXPECT_NE(message.find("1.3749e-05 m or more"), std::string::npos) << message;
  config.crop.grain_radius_m = 1e-5;  // (0.1 − 2e-5) / 2.3e-5 = 4 346 a side is 1.9·10⁷ sites
  EXPECT_EQ(only_error_field(config), "crop.grain_radius_m");
  config.crop.grain_radius_m = 2e-5;  // 2 173² = 4.7·10⁶ sites
  const Validation small_enough = validate(config);
  for (const auto& error : small_enough.errors()) EXPECT_NE(error.field, "crop.grain_radius_m") << error.message();
}

// The shortest contact of an experiment (issue 9, defect 4): two straw end nodes (m* = ML l/4,
// R* = R/2, E* = E/(2(1 − ν²)) of two straws) at the fastest impact the time-step rule allows,
// the box's peak speed plus a fall through the box height plus 0.5 m/s; elastic Hertz contact
// time t_c = 2.9432 (15 m*/(16 E* √R*))^{2/5} v^{−1/5} (Johnson 1985 §11.4).
double shortest_contact_s(const ExperimentConfig& config) {
  const auto& c = config.crop;
  const auto& s = config.settings;
  const double l = c.straw_length_m / c.straw_segments;
  const double m = 0.25 * c.straw_unit_mass_kg_per_m * l, r = 0.5 * c.straw_radius_m;
  const double e_star = c.straw_youngs_modulus_pa / (2.0 * (1.0 - 0.3 * 0.3));
  const double v = 2.0 * std::numbers::pi * s.frequency_hz * s.amplitude_m + std::sqrt(2.0 * 9.81 * s.box_height_m) + 0.5;
  return 2.9432 * std::pow(15.0 * m / (16.0 * e_star * std::sqrt(r)), 0.4) * std::pow(v, -0.2);
}

TEST(TimeStep, TheShortestContactHasAtLeastEightSteps) {
  // 8 = engine::min_steps_per_contact: the restitution of every pair within 3 % at every phase of
  // the step (tests/engine/restitution_test.cpp). The experiments chose 5.6 (default) and 6.2
  // (small) steps before (dt = 0.5 × the stable step alone).
  for (const char* name : {"small", "default"}) {
    const ExperimentConfig config = *preset(name);
    const ValidExperiment valid = validate(config).value();
    const double dt = initial_scene(valid).integration.dt_s;
    EXPECT_GE(shortest_contact_s(config) / dt, 8.0 - 1e-9) << name << ": dt = " << dt << " s";
    const TimeStep chosen = time_step(valid);
    EXPECT_EQ(chosen.dt_s, dt) << name;
    // The reported contact is the one computed here (same formula, other rounding).
    EXPECT_NEAR(chosen.limits.shortest_contact_s, shortest_contact_s(config), 1e-9 * shortest_contact_s(config)) << name;
    EXPECT_NE(chosen.limits.contact_limited_by.find("two straw end nodes"), std::string::npos)
        << chosen.limits.contact_limited_by;
  }
}

TEST(TimeStep, ARequestedStepAboveTheContactLimitIsRejected) {
  // Stable, but fewer than 8 steps in the shortest contact: rejected under settings.dt_s, naming it.
  auto config = *preset("default");
  config.settings.dt_s = 0.95 * time_step(validate(config).value()).limits.stable_dt_s;
  ASSERT_GT(config.settings.dt_s, shortest_contact_s(config) / 8.0);
  const Validation v = validate(config);
  ASSERT_EQ(v.errors().size(), 1u);
  EXPECT_EQ(v.errors()[0].field, "settings.dt_s");
  EXPECT_NE(v.errors()[0].message().find("shortest contact"), std::string::npos) << v.errors()[0].message();
  config.settings.dt_s = 0.99 * shortest_contact_s(config) / 8.0;
  EXPECT_TRUE(validate(config).ok());
}

TEST(BodyCount, IsWhatTheExperimentBuilds) {
  const auto config = *preset("small");
  const BodyCount count = body_count(config);
  EXPECT_EQ(count.nodes_per_straw, static_cast<std::size_t>(config.crop.straw_segments + 1));
  EXPECT_EQ(count.bodies(), count.straws * count.nodes_per_straw + count.kernels);
  // The small preset at release: 156 straws of 4 nodes and 133 kernels (README, winnow-run).
  EXPECT_EQ(count.straws, 156u);
  EXPECT_EQ(count.kernels, 133u);
  EXPECT_EQ(count.bodies(), 757u);
  const auto scene = initial_scene(validate(config).value());
  EXPECT_EQ(scene.straws.size(), count.straws);
  EXPECT_EQ(grain_release(config, 0.05).size(), count.kernels);
}

TEST(Phase, NamesAreTheEdgeNames) {
  EXPECT_STREQ(to_string(Phase::filling), "filling");
  EXPECT_STREQ(to_string(Phase::settling), "settling");
  EXPECT_STREQ(to_string(Phase::agitating), "agitating");
  EXPECT_STREQ(to_string(Phase::separating), "separating");
  EXPECT_STREQ(to_string(Phase::done), "done");
}

TEST(NumberText, SixSignificantDigitsAsTheEngineWrites) {
  EXPECT_EQ(number_text(0.003), "0.003");
  EXPECT_EQ(number_text(1.0 / 3.0), "0.333333");
  EXPECT_EQ(number_text(2.0e6), "2e+06");
  EXPECT_EQ(number_text(1234567.0), "1.23457e+06");
  EXPECT_EQ(number_text(-0.5), "-0.5");
}

}  // namespace
}  // namespace winnow::experiment
