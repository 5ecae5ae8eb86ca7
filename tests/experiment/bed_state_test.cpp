// SPDX-License-Identifier: MIT
// The bed at release (experiment::bed_state) against figures worked out by hand for straws laid at
// known heights and angles: bed height, solid fraction, kinetic energy, orientation.
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace winnow::experiment {
namespace {

using engine::Vec3;

// Straw i along `direction` with its centre at (x, y, heights[i]), the small preset's crop.
std::vector<Vec3> laid(const CropParameters& c, const std::vector<double>& heights, const Vec3& direction) {
  std::vector<Vec3> nodes;
  const double l = c.straw_length_m / c.straw_segments;
  for (double z : heights) {
    const Vec3 start = Vec3(0.05, 0.05, z) - 0.5 * c.straw_length_m * direction;
    for (int k = 0; k <= c.straw_segments; ++k) nodes.push_back(start + (k * l) * direction);
  }
  return nodes;
}

TEST(BedState, StrawsLaidFlatInAStack) {
  const ExperimentConfig config = *preset("small");
  const auto& c = config.crop;
  const double r = c.straw_radius_m;
  // 20 straws flat, one on another: straw i's axis at R + 2R i.
  std::vector<double> heights;
  for (int i = 0; i < 20; ++i) heights.push_back(r + 2.0 * r * i);
  const auto nodes = laid(c, heights, Vec3::UnitX());
  const std::vector<Vec3> velocities(nodes.size(), Vec3(0.0, 0.0, 0.1));
  const BedState bed = bed_state(config, nodes, velocities, -0.02);
  // Equal straws: 95 % of the mass lies at or below straw 18 (19 of 20); its top is 2R · 19.
  EXPECT_NEAR(bed.height_m, 2.0 * r * 19, 1e-12);
  const double area = config.settings.box_length_x_m * config.settings.box_length_y_m;
  const double envelope = 20 * std::numbers::pi * r * r * c.straw_length_m;
  EXPECT_NEAR(bed.solid_fraction, 0.95 * envelope / (area * 2.0 * r * 19), 1e-12);
  // All the straw mass (20 L ML) moving at 0.1 m/s.
  EXPECT_NEAR(bed.kinetic_energy_j, 0.5 * 20 * c.straw_length_m * c.straw_unit_mass_kg_per_m * 0.01, 1e-15);
  EXPECT_NEAR(bed.mean_abs_cos_vertical, 0.0, 1e-12);
  EXPECT_EQ(bed.box_z_m, -0.02);
}

TEST(BedState, OneLayerOnTheGratingIsTwoRadiiHigh) {
  const ExperimentConfig config = *preset("small");
  const double r = config.crop.straw_radius_m;
  const auto nodes = laid(config.crop, {r, r, r}, Vec3::UnitY());
  const BedState bed = bed_state(config, nodes, std::vector<Vec3>(nodes.size(), Vec3::Zero()), 0.0);
  EXPECT_NEAR(bed.height_m, 2.0 * r, 1e-15);
  EXPECT_EQ(bed.kinetic_energy_j, 0.0);
}

TEST(BedState, OrientationIsTheMeanAbsoluteCosineToTheVertical) {
  const ExperimentConfig config = *preset("small");
  const double tilt = std::numbers::pi / 3.0;  // 60° from the vertical: |cos| = 1/2
  const Vec3 up(std::sin(tilt), 0.0, std::cos(tilt)), down(0.0, std::sin(tilt), -std::cos(tilt));
  auto nodes = laid(config.crop, {0.05, 0.06}, up);
  const auto more = laid(config.crop, {0.07}, down);
  nodes.insert(nodes.end(), more.begin(), more.end());
  const auto upright = laid(config.crop, {0.08}, Vec3::UnitZ());  // |cos| = 1
  nodes.insert(nodes.end(), upright.begin(), upright.end());
  const BedState bed = bed_state(config, nodes, std::vector<Vec3>(nodes.size(), Vec3::Zero()), 0.0);
  EXPECT_NEAR(bed.mean_abs_cos_vertical, (3 * 0.5 + 1.0) / 4.0, 1e-12);
  // The upright straw's nodes are the highest: its top node (an end node, 1/24 of the mass of the
  // 4 straws) lies above the 95 % level; the node below it, with 23/24 at or below, is the level.
  const double l = config.crop.straw_length_m / config.crop.straw_segments;
  EXPECT_NEAR(bed.height_m, 0.08 + 0.5 * config.crop.straw_length_m - l + config.crop.straw_radius_m, 1e-12);
}

}  // namespace
}  // namespace winnow::experiment
