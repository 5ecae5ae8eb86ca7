// SPDX-License-Identifier: MIT
#include "obstacles.hpp"

#include "straw_store.hpp"

#include <algorithm>
#include <cmath>

namespace winnow::engine {

namespace {

// Whether point x lies over bar b's section, across its width.
bool over_bar(const Vec3& x, const Bar& b) {
  const int across = b.axis == 0 ? 1 : 0;
  return std::abs(x[across] - b.centre) <= 0.5 * b.width;
}

// Where an x-bar and a y-bar cross, their top faces are one surface, and a body there finds a
// contact with each (same normal, same place). Contact b is such a duplicate of contact a when
// a's bar crosses b's, the normals agree and b's point lies over a's bar; it is dropped, unless
// a's point lies over b's bar too (both on the crossing) and b is the deeper of the two. Bar
// contacts with the same normal elsewhere are separate supports (a segment across two parallel
// bars, or across an x-bar and a y-bar away from their crossing) and are all kept: dropping one
// let a segment rest on one support at a time, the ends swapping and each swap resetting the
// tangential history (issue 9).
int drop_crossing_duplicates(ObstacleContacts& c, int n) {
  auto duplicate_of = [&c](int b, int a) {
    const ObstacleContact& ca = c[static_cast<std::size_t>(a)];
    const ObstacleContact& cb = c[static_cast<std::size_t>(b)];
    if (!ca.bar || !cb.bar || ca.bar->axis == cb.bar->axis) return false;
    if (ca.geometry.normal.dot(cb.geometry.normal) <= 0.999) return false;
    if (!over_bar(cb.geometry.point, *ca.bar)) return false;
    if (!over_bar(ca.geometry.point, *cb.bar)) return true;
    return ca.geometry.overlap > cb.geometry.overlap || (ca.geometry.overlap == cb.geometry.overlap && a < b);
  };
  unsigned dropped = 0;  // decided on the whole list first, then compacted
  for (int b = 0; b < n; ++b) {
    for (int a = 0; a < n; ++a) {
      if (a != b && duplicate_of(b, a)) {
        dropped |= 1u << b;
        break;
      }
    }
  }
  int kept = 0;
  for (int b = 0; b < n; ++b) {
    if (!(dropped & (1u << b))) c[static_cast<std::size_t>(kept++)] = c[static_cast<std::size_t>(b)];
  }
  return kept;
}

}  // namespace

int sphere_obstacles(const Box& box, const Vec3& x, double r, ObstacleContacts& out) {
  int n = 0;
  for (const Box::Wall& w : box.walls()) {
    if (auto g = sphere_plane_contact(x, r, w.point, w.normal)) out[static_cast<std::size_t>(n++)] = {*g, w.key, {}};
  }
  const GratingSettings& gr = box.settings().grating;
  if (gr.enabled && x.z() - r < 0.0 && x.z() + r > -gr.bar_width_m) {
    for (int axis = 0; axis < 2; ++axis) {
      const double u = axis == 0 ? x.y() : x.x();
      long k0 = 0, k1 = 0;
      box.bar_range(axis, u, r, k0, k1);
      for (long k = k0; k <= k1 && n < max_obstacle_contacts; ++k) {
        const Bar bar = box.bar(axis, k);
        if (auto g = sphere_bar_contact(x, r, bar)) out[static_cast<std::size_t>(n++)] = {*g, box.bar_key(axis, k), bar};
      }
    }
    n = drop_crossing_duplicates(out, n);
  }
  return n;
}

int segment_obstacles(const Box& box, const StrawStore& straws, std::uint32_t seg, double force_exponent,
                      ObstacleContacts& out) {
  const std::uint32_t a = straws.seg_node[seg];
  const Vec3& p0 = straws.x[a];
  const Vec3& p1 = straws.x[a + 1];
  const double R = straws.segment_radius_m(seg);
  int n = 0;
  // Both ends on a wall, each its own contact and slot; the joint rule gives an interior joint's
  // contact to the segment that starts there, so the joint is pushed once.
  for (const Box::Wall& w : box.walls()) {
    for (int end = 0; end < 2; ++end) {
      if (auto g = segment_plane_contact(p0, p1, R, w.point, w.normal, end); g && straws.owns_contact(seg, g->t_a)) {
        out[static_cast<std::size_t>(n++)] = {*g, end == 0 ? w.key : w.key | far_end_bit, {}};
      }
    }
  }
  const GratingSettings& gr = box.settings().grating;
  if (gr.enabled && std::min(p0.z(), p1.z()) - R < 0.0 && std::max(p0.z(), p1.z()) + R > -gr.bar_width_m) {
    for (int axis = 0; axis < 2; ++axis) {
      const int across = axis == 0 ? 1 : 0;
      const double u = 0.5 * (p0[across] + p1[across]);
      const double reach = 0.5 * std::abs(p1[across] - p0[across]) + R;
      long k0 = 0, k1 = 0;
      box.bar_range(axis, u, reach, k0, k1);
      for (long k = k0; k <= k1; ++k) {
        const Bar bar = box.bar(axis, k);
        const ObstacleKey key = box.bar_key(axis, k);
        const SegmentBarContacts bc = segment_bar_contacts(p0, p1, R, bar, force_exponent);
        // The ends as on a wall (an interior joint's is the next segment's), then the crossing.
        auto add = [&](const std::optional<ContactGeometry>& g, ObstacleKey k_key) {
          if (g && straws.owns_contact(seg, g->t_a) && n < max_obstacle_contacts) {
            out[static_cast<std::size_t>(n++)] = {*g, k_key, bar};
          }
        };
        add(bc.end[0], key | near_end_bit);
        add(bc.end[1], key | far_end_bit);
        add(bc.crossing, key);
      }
    }
    n = drop_crossing_duplicates(out, n);
  }
  return n;
}

}  // namespace winnow::engine
