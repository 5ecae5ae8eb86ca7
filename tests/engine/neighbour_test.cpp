// SPDX-License-Identifier: MIT
// The cell-grid + skin neighbour search against brute force over all pairs, on random scenes of
// spheres and straws, with walls and with periodic sides (HOOMD's list-vs-brute-force test), on
// 1, 2 and 3 threads (the parallel search); the grid's parallel binning against a serial
// stable sort; and the cells its stencil visits against their definition.
#include "scenes.hpp"

#include "winnow/engine/neighbour_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <numbers>
#include <random>

namespace winnow::engine {
namespace {

SimulationConfig random_scene(std::uint64_t seed, LateralBoundary lateral, int spheres, int straws, int threads = 1) {
  SimulationConfig c = test::empty_box(0.12);
  c.integration.threads = threads;
  c.box.lateral = lateral;
  c.box.grating.enabled = true;
  c.box.height_m = 0.2;
  c.integration.neighbour_skin_m = 0.001;
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < spheres; ++i) {
    const double r = 0.001 + 0.002 * u(rng);
    c.spheres.push_back(test::sphere({0.12 * u(rng), 0.12 * u(rng), 0.06 * u(rng)}, Vec3::Zero(), r, 1e-5 + 4e-5 * u(rng)));
  }
  for (int k = 0; k < straws; ++k) {
    StrawProperties p;
    p.outer_radius_m = 0.001 + 0.0015 * u(rng);
    p.wall_m = 0.3 * p.outer_radius_m;
    p.bending_modulus_pa = 1e8;
    const double phi = 2 * std::numbers::pi * u(rng);
    const double tilt = 0.4 * (u(rng) - 0.5);
    const Vec3 d(std::cos(phi) * std::cos(tilt), std::sin(phi) * std::cos(tilt), std::sin(tilt));
    const double length = 0.02 + 0.03 * u(rng);
    Vec3 start(0.12 * u(rng), 0.12 * u(rng), 0.06 * u(rng));
    if (lateral == LateralBoundary::walls) {
      // Keep the whole straw inside the footprint.
      for (int a = 0; a < 2; ++a) start[a] = std::clamp(start[a], 0.0, 0.12) * 0.5 + 0.03 - 0.5 * length * d[a];
    }
    c.straws.push_back(test::straight_straw(start, d, length, 2 + static_cast<int>(6 * u(rng)), p));
  }
  c.integration.dt_s = 1e-7;
  return c;
}

void expect_same_pairs(const Simulation& sim) {
  const auto grid = sim.neighbour_pairs(false);
  const auto brute = sim.neighbour_pairs(true);
  // Every pair once (both lists are sorted; brute force finds each pair once by construction).
  EXPECT_EQ(std::adjacent_find(grid.sphere_sphere.begin(), grid.sphere_sphere.end()), grid.sphere_sphere.end());
  EXPECT_EQ(std::adjacent_find(grid.sphere_segment.begin(), grid.sphere_segment.end()), grid.sphere_segment.end());
  EXPECT_EQ(std::adjacent_find(grid.segment_segment.begin(), grid.segment_segment.end()), grid.segment_segment.end());
  EXPECT_EQ(grid.sphere_sphere, brute.sphere_sphere);
  EXPECT_EQ(grid.sphere_segment, brute.sphere_segment);
  EXPECT_EQ(grid.segment_segment, brute.segment_segment);
  // The scenes are dense enough for every kind of pair to occur.
  EXPECT_GT(brute.sphere_sphere.size(), 10u);
  EXPECT_GT(brute.sphere_segment.size(), 5u);
  EXPECT_GT(brute.segment_segment.size(), 2u);
}

// The search on 1, 2 and 3 threads (3: blocks of rows and of items of unequal size).
constexpr int thread_counts[] = {1, 2, 3};

TEST(NeighbourSearch, EqualsBruteForceWithWalls) {
  for (int threads : thread_counts) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      SCOPED_TRACE(testing::Message() << "threads " << threads << ", seed " << seed);
      Simulation sim(random_scene(seed, LateralBoundary::walls, 600, 40, threads));
      expect_same_pairs(sim);
    }
  }
}

TEST(NeighbourSearch, EqualsBruteForcePeriodic) {
  for (int threads : thread_counts) {
    for (std::uint64_t seed = 11; seed <= 14; ++seed) {
      SCOPED_TRACE(testing::Message() << "threads " << threads << ", seed " << seed);
      Simulation sim(random_scene(seed, LateralBoundary::periodic, 600, 40, threads));
      expect_same_pairs(sim);
    }
  }
}

TEST(NeighbourSearch, EqualsBruteForceAfterMotion) {
  for (int threads : {1, 2}) {  // (3 threads over many steps: the straw bed of determinism_test)
    SCOPED_TRACE(threads);
    SimulationConfig c = random_scene(21, LateralBoundary::periodic, 400, 30, threads);
    for (auto& m : c.contact.materials) m.youngs_modulus_pa = 1e6;  // soft: the random overlaps stay tame
    for (SphereSpec& s : c.spheres) s.velocity = Vec3(0.3, -0.2, 0.1);
    c.integration.dt_s = 0.9 * c.integration.dt_safety_factor * critical_time_step_s(c);
    Simulation sim(c);
    while (sim.time_s() < 0.02) sim.step(c.integration.dt_s);  // bodies cross the periodic sides
    EXPECT_GT(sim.neighbour_rebuild_count(), 5u);  // the lists of the step were rebuilt as the bodies moved
    expect_same_pairs(sim);
  }
}

// The grid's binning (a stable counting sort in parallel blocks) lists each cell's items in
// ascending order, the cells in order: the result of a serial stable sort by cell, for any
// thread count, with cells left empty, crowded cells and fewer items than threads.
TEST(NeighbourGrid, BinningEqualsAStableSortByCellOnAnyThreadCount) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t count : {0u, 1u, 2u, 7u, 1000u, 20000u}) {
    std::vector<Eigen::Vector3d> points(count);
    for (auto& p : points) {
      // Half the points in one corner cell: crowded cells beside empty ones.
      p = u(rng) < 0.5 ? Eigen::Vector3d(0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng))
                       : Eigen::Vector3d(u(rng), u(rng), u(rng));
    }
    NeighbourGrid reference_grid;
    reference_grid.setup(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {false, false, false}, 0.05, 100000);
    std::vector<std::uint32_t> expected(count);
    std::iota(expected.begin(), expected.end(), 0u);
    std::stable_sort(expected.begin(), expected.end(), [&](std::uint32_t a, std::uint32_t b) {
      return reference_grid.cell_of(points[a]) < reference_grid.cell_of(points[b]);
    });
    for (int threads : {1, 2, 3, 5}) {
      SCOPED_TRACE(testing::Message() << count << " points, threads " << threads);
      NeighbourGrid grid;
      grid.setup(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {false, false, false}, 0.05, 100000);
      grid.bin(points.data(), count, threads);
      EXPECT_EQ(grid.items(), expected);
      ASSERT_EQ(grid.cell_count(), 20u * 20u * 20u);
      EXPECT_EQ(grid.begin(0), 0u);
      EXPECT_EQ(grid.end(static_cast<std::uint32_t>(grid.cell_count() - 1)), count);
      for (std::uint32_t cell = 0; cell < grid.cell_count(); ++cell) {
        for (std::uint32_t k = grid.begin(cell); k < grid.end(cell); ++k) ASSERT_EQ(grid.cell_of(points[grid.items()[k]]), cell);
      }
    }
  }
}

// The stencil's runs of items against its definition: for every cell, the cells whose index
// differs by at most `stencil` along each axis (by the shorter way round on a periodic axis),
// each once. One point at the centre of every cell, so an item is a cell. Grids of bounded and
// periodic axes, with cell counts below, at and above 2·stencil + 1 (a periodic axis with fewer
// becomes one cell: no cell may be visited twice through the wrap).
TEST(NeighbourGrid, TheStencilsRunsVisitEveryCellWithinReachOnce) {
  for (int stencil : {1, 2, 3}) {
    for (const std::array<bool, 3> periodic : {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, true, false}}) {
      // Multiples of the cell width 0.125 (exact in binary): 8, 5, 3 cells along x, 4, 6, 4 along y.
      for (const Eigen::Vector3d& extent : {Eigen::Vector3d(1.0, 0.5, 0.25), Eigen::Vector3d(0.625, 0.75, 1.125), Eigen::Vector3d(0.375, 0.5, 0.125)}) {
        SCOPED_TRACE(testing::Message() << "stencil " << stencil << ", periodic " << periodic[0] << ", extent "
                                        << extent.transpose());
        NeighbourGrid grid;
        grid.setup(Eigen::Vector3d::Zero(), extent, periodic, 0.125 * stencil, 100000, stencil);
        std::array<int, 3> n{};
        for (int a = 0; a < 3; ++a) {
          n[static_cast<std::size_t>(a)] = grid.axis(a).cells;
          // Cells reach / stencil = 0.125 wide; a periodic axis too short for the stencil is one cell.
          const int full = static_cast<int>(extent[a] / 0.125);
          const bool collapsed = periodic[static_cast<std::size_t>(a)] && full < 2 * stencil + 1;
          EXPECT_EQ(n[static_cast<std::size_t>(a)], collapsed ? 1 : std::max(1, full)) << "axis " << a;
        }
        std::vector<Eigen::Vector3d> centres;
        std::vector<std::array<int, 3>> index;
        for (int z = 0; z < n[2]; ++z) {
          for (int y = 0; y < n[1]; ++y) {
            for (int x = 0; x < n[0]; ++x) {
              const std::array<int, 3> c{x, y, z};
              Eigen::Vector3d p;
              for (int a = 0; a < 3; ++a) p[a] = (c[static_cast<std::size_t>(a)] + 0.5) * extent[a] / n[static_cast<std::size_t>(a)];
              centres.push_back(p);
              index.push_back(c);
            }
          }
        }
        grid.bin(centres.data(), centres.size(), 1);
        for (std::uint32_t cell = 0; cell < grid.cell_count(); ++cell) {
          std::vector<int> visits(centres.size(), 0);
          grid.for_each_neighbour_run(cell, [&](std::uint32_t begin, std::uint32_t end) {
            for (std::uint32_t k = begin; k < end; ++k) ++visits[grid.items()[k]];
          });
          for (std::size_t other = 0; other < centres.size(); ++other) {
            bool within = true;
            for (int a = 0; a < 3; ++a) {
              const auto ua = static_cast<std::size_t>(a);
              int d = std::abs(index[cell][ua] - index[other][ua]);
              if (periodic[ua]) d = std::min(d, n[ua] - d);
              within = within && d <= stencil;
            }
            ASSERT_EQ(visits[other], within ? 1 : 0) << "cell " << cell << ", other " << other;
          }
        }
      }
    }
  }
}

TEST(NeighbourSearch, AdjacentSegmentsOfAStrawAreNeverPaired) {
  SimulationConfig c = test::empty_box(0.1);
  // A straw folded into a tight zig-zag: segments 0 and 2 touch, 0 and 1 share a node.
  StrawSpec s;
  s.properties.bending_modulus_pa = 1e8;
  s.nodes = {{0.02, 0.05, 0.05}, {0.04, 0.05, 0.05}, {0.02, 0.052, 0.05}, {0.04, 0.054, 0.05}};
  for (std::size_t j = 1; j < s.nodes.size(); ++j) {
    // Equal segment lengths (validate checks them): scale each to 20 mm.
    const Vec3 d = (s.nodes[j] - s.nodes[j - 1]).normalized();
    s.nodes[j] = s.nodes[j - 1] + 0.02 * d;
  }
  c.straws.push_back(s);
  c.integration.dt_s = 1e-7;
  Simulation sim(c);
  const auto pairs = sim.neighbour_pairs(false);
  for (const auto& [a, b] : pairs.segment_segment) EXPECT_GE(b - a, 2u);
  EXPECT_EQ(pairs.segment_segment, sim.neighbour_pairs(true).segment_segment);
  EXPECT_FALSE(pairs.segment_segment.empty());  // 0–2 and 1–3 are two apart and close
}

}  // namespace
}  // namespace winnow::engine
