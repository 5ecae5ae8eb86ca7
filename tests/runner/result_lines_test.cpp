// SPDX-License-Identifier: MIT
// winnow-run's JSON lines (runner.hpp): every straw that passed the grating has its line with
// time, centre of mass, axis, tilt, bend and class, and the result line says how many passed and
// how, with the threshold θ* of the run's grating (straw_pass.hpp); a resumed run's rate counts the steps it ran.
#include "winnow/runner/runner.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>
#include <sstream>

namespace winnow::runner {
namespace {

using nlohmann::json;

std::vector<json> parse_lines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

TEST(ResultLines, SayWhichStrawsPassedTheGratingAndHow) {
  const experiment::ExperimentConfig config = *experiment::preset("small");
  const auto& s = config.settings;
  const double limit = experiment::end_on_max_tilt_rad(s.aperture_m, s.bar_width_m, config.crop.straw_radius_m);
  // Two engine records as the experiment turns them into passes: one straw upright, one leaning
  // 70° (beyond θ* = 57.1°) and bent 20° at a joint.
  engine::PassedBody upright;
  upright.kind = engine::BodyKind::straw;
  upright.time_s = 1.25;
  upright.mass_kg = 3.2e-5;
  upright.position_m = {0.0525, 0.0375, -0.041};
  upright.end_to_end_m = {0.0, 0.0, -0.08};
  engine::PassedBody leaning = upright;
  leaning.time_s = 2.0;
  leaning.end_to_end_m = 0.08 * engine::Vec3(std::sin(70 * std::numbers::pi / 180), 0.0, std::cos(70 * std::numbers::pi / 180));
  leaning.max_bend_rad = 20 * std::numbers::pi / 180;
  experiment::ExperimentResult result;
  result.curve = {{0.0, 0.0}, {0.01, 0.1}};
  result.straw_passed = {experiment::straw_pass(upright, 1.0, limit), experiment::straw_pass(leaning, 1.0, limit)};
  result.straw_passage = experiment::straw_passage(result.straw_passed, limit);
  result.straw_count = 50;

  const std::vector<json> lines = parse_lines(result_lines(config, result, 2.0));
  ASSERT_EQ(lines.size(), 5u);  // 2 samples, 2 straws, the result
  const json& first = lines[2];
  EXPECT_EQ(first["type"], "straw_passed");
  EXPECT_DOUBLE_EQ(first["t_s"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(first["mass_kg"].get<double>(), 3.2e-5);
  EXPECT_EQ(first["position_m"], json::array({0.0525, 0.0375, -0.041}));
  EXPECT_EQ(first["axis"], json::array({0.0, 0.0, 1.0}));  // pointing up, whichever end led
  EXPECT_DOUBLE_EQ(first["tilt_rad"].get<double>(), 0.0);
  EXPECT_EQ(first["end_on"], true);
  const json& second = lines[3];
  EXPECT_NEAR(second["tilt_rad"].get<double>(), 70 * std::numbers::pi / 180, 1e-12);
  EXPECT_DOUBLE_EQ(second["max_bend_rad"].get<double>(), 20 * std::numbers::pi / 180);
  EXPECT_EQ(second["end_on"], false);

  const json& summary = lines[4];
  EXPECT_EQ(summary["type"], "result");
  EXPECT_EQ(summary["straw_count"], 50);
  EXPECT_EQ(summary["straw_passed_count"], 2);
  EXPECT_EQ(summary["straw_passed_end_on"], 1);
  EXPECT_EQ(summary["straw_passed_tilted"], 1);
  // θ* of the small preset's grating and straw: 12 mm openings, 3 mm bars, R = 2 mm.
  EXPECT_NEAR(summary["straw_end_on_max_tilt_rad"].get<double>(), 57.096 * std::numbers::pi / 180, 1e-5);
  EXPECT_EQ(summary["resumed_at_step"], 0);
}

TEST(ResultLines, AResumedRunsRateCountsOnlyTheStepsItRan) {
  // A run resumed at step 600 of 1 000 ran 400 steps in this process's 2 s: 200 steps/s, not 500.
  experiment::ExperimentResult result;
  result.curve = {{0.0, 0.0}};
  result.steps = 1000;
  const std::vector<json> lines = parse_lines(result_lines(*experiment::preset("small"), result, 2.0, 600));
  const json& summary = lines.back();
  EXPECT_EQ(summary["steps"], 1000);
  EXPECT_EQ(summary["resumed_at_step"], 600);
  EXPECT_DOUBLE_EQ(summary["wall_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(summary["steps_per_s"].get<double>(), 200.0);
}

}  // namespace
}  // namespace winnow::runner
