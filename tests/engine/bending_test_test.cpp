// SPDX-License-Identifier: MIT
// The virtual three-point bending test recovers the bending modulus it was given.
#include "winnow/experiment/bending_test.hpp"

#include <gtest/gtest.h>

namespace winnow::experiment {
namespace {

TEST(BendingTest, RecoversTheBendingModulusWithinTwoPercent) {
  struct Case {
    double e_b, r, wall, length;
  };
  for (const Case& c : {Case{2e9, 0.0015, 0.0002, 0.08}, Case{5e9, 0.002, 0.0003, 0.1}, Case{8e9, 0.0025, 0.0005, 0.12}}) {
    engine::StrawProperties p;
    p.bending_modulus_pa = c.e_b;
    p.outer_radius_m = c.r;
    p.wall_m = c.wall;
    const double load = 1e-3;
    const BendingTestResult r = three_point_bending_test(p, c.length, 16, c.length, load);
    EXPECT_TRUE(r.converged);
    // 2 % (the calibration's requirement); 16 segments: the chain is 0.8 % soft.
    EXPECT_NEAR(r.implied_bending_modulus_pa / c.e_b, 1.0, 0.02) << "E_b " << c.e_b;
    EXPECT_NEAR(r.slope_n_per_m / r.theory_slope_n_per_m, 1.0, 0.02);
    EXPECT_NEAR(r.slope_n_per_m, load / r.deflection_m, 1e-12 * r.slope_n_per_m);
  }
}

TEST(BendingTest, ShorterSpanOnALongerStraw) {
  engine::StrawProperties p;
  const BendingTestResult r = three_point_bending_test(p, 0.15, 24, 0.1, 1e-3);
  EXPECT_NEAR(r.span_m, 0.1, 1e-12);  // 8 of 12 half-segments each side: a whole number
  EXPECT_NEAR(r.implied_bending_modulus_pa / p.bending_modulus_pa, 1.0, 0.02);  // 16 segments in the span
}

TEST(BendingTest, RejectsBadArguments) {
  engine::StrawProperties p;
  EXPECT_THROW((void)three_point_bending_test(p, 0.1, 7, 0.1, 1e-3), std::invalid_argument);
  EXPECT_THROW((void)three_point_bending_test(p, 0.1, 8, 0.2, 1e-3), std::invalid_argument);
  EXPECT_THROW((void)three_point_bending_test(p, 0.1, 8, 0.1, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace winnow::experiment
