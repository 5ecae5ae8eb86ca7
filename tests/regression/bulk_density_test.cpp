// SPDX-License-Identifier: MIT
// The virtual bulk density test pours a random bed whose solid fraction lies in the published
// range of random packings of frictional spheres, and the range moves with friction as it should.
//
// References: random close packing of frictionless spheres φ_RCP ≈ 0.64 (Scott & Kilgour 1969;
// 0.634 in Song, Wang & Makse, Nature 453, 629, 2008); random loose packing φ_RLP ≈ 0.55 for
// frictional spheres in the limit of vanishing gravity (Onoda & Liniger, PRL 64, 2727, 1990),
// 0.536 as μ → ∞ in Song et al.; poured frictional beds (μ ≈ 0.5) lie in between, near 0.58–0.60
// (Song et al. Fig. 3; Silbert, Soft Matter 6, 2918, 2010).
//
// 500 kernels in a periodic patch (no side walls, so no wall margin is needed and the whole
// footprint is sampled; ~160 kernels centred in the region) instead of the tool's 2 000: the
// 2 000-kernel bed with walls gives the same φ within the seed scatter (0.584–0.591 over seeds 1–3
// for both), and the test runs in seconds on one core.
#include "winnow/experiment/bulk_density_test.hpp"

#include <gtest/gtest.h>

namespace winnow::experiment {
namespace {

BulkDensityTestResult pour(double friction) {
  CropParameters crop;  // the default kernel: r = 2 mm, 45 mg, monodisperse
  crop.grain_grain_friction = friction;
  crop.grain_steel_friction = friction;
  BulkDensityTestSettings settings;
  settings.kernel_count = 500;
  settings.lateral = engine::LateralBoundary::periodic;
  return bulk_density_test(crop, engine::NormalModel::hertz, settings);
}

TEST(BulkDensityTest, FrictionalSpheresSettleInTheRandomPackingRange) {
  const BulkDensityTestResult r = pour(0.5);
  EXPECT_FALSE(r.hit_cap);
  // Between random loose (0.55, Onoda & Liniger) and random close packing (0.64): the range itself
  // is the tolerance, since where in it a pour lands depends on friction and the pour.
  EXPECT_GT(r.solid_fraction, 0.55);
  EXPECT_LT(r.solid_fraction, 0.64);
  EXPECT_NEAR(r.bulk_density_kg_per_m3, r.solid_fraction * r.kernel_density_kg_per_m3, 1e-9);
  EXPECT_GT(r.kernels_centred_in_region, 100u);
}

TEST(BulkDensityTest, FrictionlessSpheresReachRandomClosePacking) {
  const BulkDensityTestResult smooth = pour(0.0);
  const BulkDensityTestResult rough = pour(0.5);
  EXPECT_FALSE(smooth.hit_cap);
  // φ_RCP = 0.634–0.64 for frictionless spheres; ±0.015 for the finite bed (~130 kernels in the
  // region: the seed scatter of φ is ~0.004 at μ = 0.5) and the grid's 0.15 %.
  EXPECT_NEAR(smooth.solid_fraction, 0.637, 0.015);
  // Friction loosens the packing (Song et al.: φ falls from 0.634 at μ = 0 towards 0.55).
  EXPECT_GT(smooth.solid_fraction, rough.solid_fraction + 0.02);
}

}  // namespace
}  // namespace winnow::experiment
