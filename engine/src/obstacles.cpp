// SPDX-License-Identifier: MIT
#include "obstacles.hpp"

#include "straw_store.hpp"

#include <algorithm>
#include <cmath>

namespace winnow::engine {

namespace {

// Keeps the deeper of two bar contacts with the same normal (a body on a bar crossing).
int drop_duplicate_bar_contacts(ObstacleContacts& c, int n) {
  int kept = 0;
  for (int a = 0; a < n; ++a) {
    bool drop = false;
    if (c[static_cast<std::size_t>(a)].bar) {
      for (int b = 0; b < n && !drop; ++b) {
        if (b == a || !c[static_cast<std::size_t>(b)].bar) continue;
        const ContactGeometry& ga = c[static_cast<std::size_t>(a)].geometry;
        const ContactGeometry& gb = c[static_cast<std::size_t>(b)].geometry;
        if (ga.normal.dot(gb.normal) > 0.999) {
          drop = gb.overlap > ga.overlap || (gb.overlap == ga.overlap && b < a);
        }
      }
    }
    if (!drop) c[static_cast<std::size_t>(kept++)] = c[static_cast<std::size_t>(a)];
  }
  return kept;
}

}  // namespace

int sphere_obstacles(const Box& box, const Vec3& x, double r, ObstacleContacts& out) {
  int n = 0;
  for (const Box::Wall& w : box.walls()) {
    if (auto g = sphere_plane_contact(x, r, w.point, w.normal)) out[static_cast<std::size_t>(n++)] = {*g, w.key, false};
  }
  const GratingSettings& gr = box.settings().grating;
  if (gr.enabled && x.z() - r < 0.0 && x.z() + r > -gr.bar_width_m) {
    for (int axis = 0; axis < 2; ++axis) {
      const double u = axis == 0 ? x.y() : x.x();
      long k0 = 0, k1 = 0;
      box.bar_range(axis, u, r, k0, k1);
      for (long k = k0; k <= k1 && n < max_obstacle_contacts; ++k) {
        if (auto g = sphere_bar_contact(x, r, box.bar(axis, k))) {
          out[static_cast<std::size_t>(n++)] = {*g, Box::bar_key(axis, k), true};
        }
      }
    }
    n = drop_duplicate_bar_contacts(out, n);
  }
  return n;
}

int segment_obstacles(const Box& box, const StrawStore& straws, std::uint32_t seg, ObstacleContacts& out) {
  const std::uint32_t a = straws.seg_node[seg];
  const Vec3& p0 = straws.x[a];
  const Vec3& p1 = straws.x[a + 1];
  const double R = straws.segment_radius_m(seg);
  int n = 0;
  for (const Box::Wall& w : box.walls()) {
    if (auto g = segment_plane_contact(p0, p1, R, w.point, w.normal); g && straws.owns_contact(seg, g->t_a)) {
      out[static_cast<std::size_t>(n++)] = {*g, w.key, false};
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
      for (long k = k0; k <= k1 && n < max_obstacle_contacts; ++k) {
        if (auto g = segment_bar_contact(p0, p1, R, box.bar(axis, k)); g && straws.owns_contact(seg, g->t_a)) {
          out[static_cast<std::size_t>(n++)] = {*g, Box::bar_key(axis, k), true};
        }
      }
    }
    n = drop_duplicate_bar_contacts(out, n);
  }
  return n;
}

}  // namespace winnow::engine
