// SPDX-License-Identifier: MIT
// When the neighbour lists are rebuilt (engine/src/skin_trigger.hpp), against what a Verlet list
// must guarantee: lists built with skin s are kept only while no two bodies can have closed in by
// more than s (every pair's |Δ_i − Δ_j| ≤ s, checked by brute force over random displacements),
// and in a moving scene the lists as held (read from Simulation::state(), the record a
// checkpoint writes) contain every pair in contact at every step; and what the trigger is for:
// a motion common to all bodies costs no rebuild, where a body moving half the skin did.
#include "scenes.hpp"
#include "skin_trigger.hpp"

#include "winnow/engine/contact_geometry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <utility>

namespace winnow::engine {
namespace {

double largest_closing(const std::vector<Vec3>& d) {
  double most = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::size_t j = i + 1; j < d.size(); ++j) most = std::max(most, (d[i] - d[j]).norm());
  }
  return most;
}

TEST(SkinTrigger, KeepsTheListsOnlyWhileNoTwoBodiesCanHaveClosedInByTheSkin) {
  constexpr double skin = 4e-4;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int kept = 0, kept_past_half_skin = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    // A common motion of up to 10 skins, each body's own of up to 0.05–1 skin, 2–40 bodies.
    const Vec3 common = 10.0 * skin * Vec3(u(rng), u(rng), u(rng));
    const double own = skin * (0.05 + 0.95 * 0.5 * (1.0 + u(rng)));
    const int n = 2 + static_cast<int>(19.0 * (1.0 + u(rng)));
    std::vector<Vec3> d;
    DriftSinceBuild drift;
    for (int i = 0; i < n; ++i) {
      d.push_back(common + own * Vec3(u(rng), u(rng), u(rng)));
      drift.add(d.back());
    }
    if (!drift.lists_hold(skin)) continue;
    ++kept;
    ASSERT_LE(largest_closing(d), skin) << "trial " << trial;
    if (drift.max_d2 > 0.25 * skin * skin) ++kept_past_half_skin;
  }
  EXPECT_GT(kept, 200);                 // the sample reaches both sides of the bound
  EXPECT_GT(kept_past_half_skin, 100);  // lists a half-skin trigger would have thrown away
}

TEST(SkinTrigger, MergedSharesEqualTheWhole) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1e-4);
  DriftSinceBuild whole, first, second;
  for (int i = 0; i < 50; ++i) {
    const Vec3 d(g(rng), g(rng), g(rng));
    whole.add(d);
    (i < 20 ? first : second).add(d);
  }
  DriftSinceBuild merged;  // empty, as a thread with no bodies leaves its slot
  merged.merge(first);
  merged.merge(DriftSinceBuild{});
  merged.merge(second);
  EXPECT_EQ(merged.max_d2, whole.max_d2);
  EXPECT_EQ(merged.lo, whole.lo);
  EXPECT_EQ(merged.hi, whole.hi);
}

TEST(SkinTrigger, NoBodiesKeepTheLists) {
  EXPECT_TRUE(DriftSinceBuild{}.lists_hold(4e-4));
}

// The pairs of the lists as held, read from the state record (engine.pairs.*: rows of spheres in
// the storage order of the last build, their ids, the segment indices).
struct HeldPairs {
  std::set<std::pair<std::uint32_t, std::uint32_t>> sphere_sphere, sphere_segment, segment_segment;
};

HeldPairs held_pairs(const Simulation& sim) {
  const StateRecord r = sim.state();
  const auto& id = r.get<std::uint32_t>("engine.pairs.list_sphere_id", 1);
  const auto& ss_start = r.get<std::uint32_t>("engine.pairs.ss_start", 1);
  const auto& ss_j = r.get<std::uint32_t>("engine.pairs.ss_j", 1);
  const auto& sg_start = r.get<std::uint32_t>("engine.pairs.sg_start", 1);
  const auto& sg_seg = r.get<std::uint32_t>("engine.pairs.sg_seg", 1);
  const auto& gg_a = r.get<std::uint32_t>("engine.pairs.gg_a", 1);
  const auto& gg_b = r.get<std::uint32_t>("engine.pairs.gg_b", 1);
  HeldPairs out;
  for (std::size_t row = 0; row + 1 < ss_start.size(); ++row) {
    for (std::uint32_t p = ss_start[row]; p < ss_start[row + 1]; ++p) {
      out.sphere_sphere.insert(std::minmax(id[row], id[ss_j[p]]));
    }
    for (std::uint32_t p = sg_start[row]; p < sg_start[row + 1]; ++p) out.sphere_segment.insert({id[row], sg_seg[p]});
  }
  for (std::size_t p = 0; p < gg_a.size(); ++p) out.segment_segment.insert(std::minmax(gg_a[p], gg_b[p]));
  return out;
}

// A cloud of kernels with straws on it, all moving upward at 1 m/s, each body with a velocity of
// its own (below): contacts open and close while the cloud travels 50 skins. At every step every
// pair in contact (by brute force over the positions) is in the lists.
TEST(SkinTrigger, TheHeldListsHoldEveryContactWhileTheBodiesMoveTogether) {
  constexpr int segments = 4;
  constexpr double r = 0.002, straw_r = 0.0015, straw_length = 0.024, skin = 4e-4;
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    SimulationConfig c = test::empty_box(0.1);
    c.box.height_m = 0.2;
    c.integration.threads = threads;
    c.integration.neighbour_skin_m = skin;
    for (auto& m : c.contact.materials) m.youngs_modulus_pa = 1e6;  // soft: a long time step
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Vec3 common(0.0, 0.0, 1.0);
    // Each body's own velocity is 0.15 m/s along x, of random sign: neighbours along x close in
    // at 0.3 m/s, the rate the displacements spread at, so the trigger's bound is tight (a
    // trigger lenient by 1.5× lets pairs from beyond the skin touch unlisted).
    auto own = [&]() -> Vec3 { return Vec3(u(rng) < 0.0 ? -0.15 : 0.15, 0.0, 0.0); };
    std::vector<double> radius;
    for (int i = 0; i < 5; ++i) {
      for (int j = 0; j < 5; ++j) {
        for (int k = 0; k < 4; ++k) {
          const Vec3 x(0.04 + 0.0045 * i, 0.04 + 0.0045 * j, 0.02 + 0.0045 * k);
          c.spheres.push_back(test::sphere(x, common + own(), r));
          radius.push_back(r);
        }
      }
    }
    StrawProperties p;
    p.outer_radius_m = straw_r;
    p.wall_m = 0.0004;
    p.bending_modulus_pa = 1e8;
    for (int k = 0; k < 6; ++k) {
      // Straws in layers on the cloud (its top kernels' centres at z = 0.0335 m), alternately
      // along x and y, every gap 0.5 mm: beyond the skin, as between the kernels.
      const Vec3 dir = k % 2 == 0 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
      const Vec3 across = k % 2 == 0 ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
      const Vec3 start = Vec3(0.04, 0.04, 0.0375 + 0.0035 * k) + across * (0.00225 + 0.0045 * (k % 3));
      StrawSpec s = test::straight_straw(start, dir, straw_length, segments, p);
      const Vec3 v = common + own();
      s.velocities.assign(s.nodes.size(), v);
      c.straws.push_back(s);
    }
    c.integration.dt_s = 0.9 * c.integration.dt_safety_factor * critical_time_step_s(c);
    Simulation sim(c);
    const std::uint64_t built = sim.neighbour_rebuild_count();
    std::size_t contacts_seen = 0;
    while (sim.time_s() < 0.02) {  // 20 mm up: 100 half-skins
      sim.step(c.integration.dt_s);
      const HeldPairs held = held_pairs(sim);
      const auto x = sim.sphere_positions();
      const auto ids = sim.sphere_ids();
      const auto nodes = sim.straw_node_positions();
      const auto seg_p0 = [&](std::uint32_t g) -> Vec3 { return nodes[g / segments * (segments + 1) + g % segments]; };
      const auto seg_d = [&](std::uint32_t g) -> Vec3 { return nodes[g / segments * (segments + 1) + g % segments + 1] - seg_p0(g); };
      const auto ns = static_cast<std::uint32_t>(c.straws.size() * segments);
      for (std::size_t a = 0; a < x.size(); ++a) {
        for (std::size_t b = a + 1; b < x.size(); ++b) {
          if ((x[a] - x[b]).norm() < radius[ids[a]] + radius[ids[b]]) {
            ++contacts_seen;
            ASSERT_TRUE(held.sphere_sphere.count(std::minmax(ids[a], ids[b]))) << "t = " << sim.time_s();
          }
        }
        for (std::uint32_t g = 0; g < ns; ++g) {
          const double t = closest_parameter_on_segment(x[a], seg_p0(g), seg_d(g));
          if ((x[a] - (seg_p0(g) + t * seg_d(g))).norm() < radius[ids[a]] + straw_r) {
            ++contacts_seen;
            ASSERT_TRUE(held.sphere_segment.count({ids[a], g})) << "t = " << sim.time_s();
          }
        }
      }
      for (std::uint32_t g = 0; g < ns; ++g) {
        for (std::uint32_t h = g + 1; h < ns; ++h) {
          if (g / segments == h / segments && h - g < 2) continue;  // a joint, not a contact
          const SegmentClosestPoints cp = segment_closest_points(seg_p0(g), seg_d(g), seg_p0(h), seg_d(h));
          if (((seg_p0(g) + cp.s * seg_d(g)) - (seg_p0(h) + cp.t * seg_d(h))).norm() < 2.0 * straw_r) {
            ++contacts_seen;
            ASSERT_TRUE(held.segment_segment.count({g, h})) << "t = " << sim.time_s();
          }
        }
      }
    }
    EXPECT_GT(contacts_seen, 1000u);  // contacts were there to be missed
    // A half-skin trigger rebuilds at least every 0.2 mm of the cloud's travel: 100 times (100
    // measured with it). The bodies' own motions spread at 0.3 m/s, a rebuild in every 1.3 ms until the
    // contacts slow them: about 15 (14 measured).
    EXPECT_LT(sim.neighbour_rebuild_count() - built, 30u);
    EXPECT_GE(sim.neighbour_rebuild_count() - built, 8u);  // and the lists were rebuilt as the bodies spread
  }
}

}  // namespace
}  // namespace winnow::engine
