// SPDX-License-Identifier: MIT
// The bulk density test's measurement against lattices of known solid fraction (no dynamics).
#include "winnow/experiment/bulk_density_test.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace winnow::experiment {
namespace {

using engine::Vec3;

struct Packing {
  std::vector<Vec3> centres;
  std::vector<double> radii;
};

// n³ simple cubic cells of pitch 2r (spheres touching), the first centre at (r, r, r).
Packing simple_cubic(int n, double r) {
  Packing p;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        p.centres.emplace_back((2 * i + 1) * r, (2 * j + 1) * r, (2 * k + 1) * r);
        p.radii.push_back(r);
      }
    }
  }
  return p;
}

// n³ FCC cubic cells of side a = 2√2 r (touching along the face diagonals), shifted by r so the
// lowest spheres rest on z = 0 and the sides at x, y = 0.
Packing face_centred_cubic(int n, double r) {
  const double a = 2.0 * std::numbers::sqrt2 * r;
  const std::array<Vec3, 4> basis{Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
  Packing p;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        for (const Vec3& b : basis) {
          p.centres.push_back((Vec3(i, j, k) + b) * a + Vec3(r, r, r));
          p.radii.push_back(r);
        }
      }
    }
  }
  return p;
}

constexpr double r = 0.002;
constexpr double sc_fraction = std::numbers::pi / 6.0;                          // 0.5236
constexpr double fcc_fraction = std::numbers::pi / (3.0 * std::numbers::sqrt2);  // 0.7405

TEST(BulkDensityMeasurement, SimpleCubicRegionOfWholeCells) {
  // A region of whole lattice periods (any offset) holds exactly π/6; the grid's own counting
  // error is what is left: at the default spacing d/40, 0.12 % where the lattice is aligned with
  // the grid (the worst case: every sphere sampled at the same offsets), 0.05 % elsewhere; 0.3 %.
  const Packing p = simple_cubic(10, r);
  const double d = 2 * r;
  for (const Vec3& offset : {Vec3(2 * d, 2 * d, 2 * d), Vec3(2.37 * d, 2.11 * d, 1.73 * d)}) {
    const SamplingRegion region{offset, offset + Vec3(5 * d, 5 * d, 6 * d)};
    const double phi = solid_fraction_in_region(p.centres, p.radii, region, d / 40.0);
    EXPECT_NEAR(phi / sc_fraction, 1.0, 3e-3) << "offset " << offset.transpose();
  }
}

TEST(BulkDensityMeasurement, FaceCentredCubicRegionOfWholeCells) {
  const Packing p = face_centred_cubic(8, r);
  const double a = 2.0 * std::numbers::sqrt2 * r;
  const Vec3 offset(1.6 * a, 2.3 * a, 2.05 * a);
  const SamplingRegion region{offset, offset + Vec3(4 * a, 3 * a, 3 * a)};
  const double phi = solid_fraction_in_region(p.centres, p.radii, region, r / 20.0);
  EXPECT_NEAR(phi / fcc_fraction, 1.0, 3e-3);  // as above
}

TEST(BulkDensityMeasurement, RegionThatCutsCellsIsWithinTheLatticesOwnFluctuation) {
  // A region whose sides are not whole periods differs from the mean by the partial cells it
  // cuts: at most ~(period / side) × the within-cell variation, 1.5 % for 9–10 periods.
  const Packing p = face_centred_cubic(12, r);
  const double a = 2.0 * std::numbers::sqrt2 * r;
  const SamplingRegion region{Vec3(1.3 * a, 1.45 * a, 1.21 * a), Vec3(10.77 * a, 10.6 * a, 10.9 * a)};
  EXPECT_NEAR(solid_fraction_in_region(p.centres, p.radii, region, r / 8.0) / fcc_fraction, 1.0, 0.015);
}

TEST(BulkDensityMeasurement, PeriodicImagesAreCounted) {
  // One sphere centred on the corner of a periodic 4r × 4r cell: its four quarters at the four
  // corners are inside, each by its image, so the region holds the whole sphere.
  const std::vector<Vec3> centres{Vec3(0.0, 0.0, 2 * r)};
  const std::vector<double> radii{r};
  const SamplingRegion region{Vec3(0, 0, 0), Vec3(4 * r, 4 * r, 4 * r)};
  const double sphere = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(solid_fraction_in_region(centres, radii, region, r / 20.0, 4 * r, 4 * r) * region.volume_m3() / sphere,
              1.0, 5e-3);
  EXPECT_NEAR(solid_fraction_in_region(centres, radii, region, r / 20.0) * region.volume_m3() / sphere, 0.25, 2e-3);
}

TEST(BulkDensityMeasurement, SurfaceHeightOfOneSphere) {
  // Over the disk under a sphere the mean cap height is z + 2r/3; the square [−r, r]² around it
  // is π/4 disk, the rest bare floor (0).
  const std::vector<Vec3> centres{Vec3(0.0, 0.0, 3 * r)};
  const std::vector<double> radii{r};
  const double h = mean_surface_height_m(centres, radii, -r, r, -r, r, r / 200.0);
  EXPECT_NEAR(h / (std::numbers::pi / 4.0 * (3 * r + 2.0 * r / 3.0)), 1.0, 2e-3);
}

TEST(BulkDensityMeasurement, MeasureBedPlacesTheRegionByTheMargins) {
  const Packing p = face_centred_cubic(10, r);
  const double a = 2.0 * std::numbers::sqrt2 * r;
  const double side = 10 * a;  // the lattice fills [0, 10a] (plus r) laterally
  MeasurementSettings settings;
  const BedMeasurement m = measure_bed(p.centres, p.radii, side, side, false, settings);
  const double d = 2 * r;
  const double top_centre = 9.5 * a + r;
  EXPECT_GT(m.bed_height_m, top_centre);
  EXPECT_LT(m.bed_height_m, top_centre + r);
  EXPECT_NEAR(m.region.lower.x(), 3 * d, 1e-12);
  EXPECT_NEAR(m.region.upper.y(), side - 3 * d, 1e-12);
  EXPECT_NEAR(m.region.lower.z(), 3 * d, 1e-12);
  EXPECT_NEAR(m.region.upper.z(), m.bed_height_m - 2 * d, 1e-12);
  // The region is ~8 by 8 by 7 cells and cuts them anywhere: the lattice's own 2 %.
  EXPECT_NEAR(m.solid_fraction / fcc_fraction, 1.0, 0.02);
  EXPECT_GT(m.kernels_centred_in_region, 800u);  // 8 × 8 × 7 cells of 4 kernels, less the cut ones
}

TEST(BulkDensityMeasurement, RejectsABedTooThinForTheMargins) {
  const Packing p = simple_cubic(4, r);
  EXPECT_THROW((void)measure_bed(p.centres, p.radii, 8 * r, 8 * r, false, {}), std::invalid_argument);
}

}  // namespace
}  // namespace winnow::experiment
