// SPDX-License-Identifier: MIT
#pragma once
// Small scenes shared by the engine tests.

#include "winnow/engine/config.hpp"
#include "winnow/engine/simulation.hpp"

#include <cmath>

namespace winnow::engine::test {

/// A still, gravity-free box 0.1 m cube with a solid floor, Hertz, defaults elsewhere.
inline SimulationConfig empty_box(double size_m = 0.1) {
  SimulationConfig c;
  c.gravity_m_per_s2 = Vec3::Zero();
  c.box.length_x_m = size_m;
  c.box.length_y_m = size_m;
  c.box.height_m = size_m;
  c.box.oscillation.enabled = false;
  c.box.grating.enabled = false;
  c.integration.dt_s = 1e-6;
  return c;
}

inline void set_all_pairs(SimulationConfig& c, double friction, double restitution, double rolling = 0.0) {
  for (auto& row : c.contact.pairs) {
    for (auto& p : row) {
      p.friction = friction;
      p.restitution = restitution;
      p.rolling_friction = rolling;
    }
  }
}

inline SphereSpec sphere(const Vec3& x, const Vec3& v = Vec3::Zero(), double r = 0.002, double m = 4.5e-5) {
  SphereSpec s;
  s.position = x;
  s.velocity = v;
  s.radius_m = r;
  s.mass_kg = m;
  return s;
}

/// A straight straw from `start` along `direction` (unit) of `segments` segments.
inline StrawSpec straight_straw(const Vec3& start, const Vec3& direction, double length, int segments,
                                const StrawProperties& p = {}) {
  StrawSpec s;
  s.properties = p;
  for (int j = 0; j <= segments; ++j) s.nodes.push_back(start + direction * (length * j / segments));
  return s;
}

}  // namespace winnow::engine::test
