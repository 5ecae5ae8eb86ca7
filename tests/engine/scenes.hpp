// SPDX-License-Identifier: MIT
#pragma once
// Small scenes shared by the engine tests.

#include "winnow/engine/config.hpp"
#include "winnow/engine/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <random>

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

/// A shaken grating box with a straw layer and grain on top: every kind of contact, passing bodies.
inline SimulationConfig shaken_mixture(int threads) {
  SimulationConfig c;
  c.box.length_x_m = 0.06;
  c.box.length_y_m = 0.06;
  c.box.height_m = 0.1;
  c.box.oscillation = {0.01, 5.0, 0.0, true};
  c.integration.threads = threads;
  c.integration.dt_s = 5e-6;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StrawProperties p;
  p.bending_modulus_pa = 1e9;
  for (int k = 0; k < 12; ++k) {
    const double y = 0.005 + 0.05 * u(rng);
    const double z = 0.004 + 0.0041 * k;
    c.straws.push_back(straight_straw({0.005 + 0.01 * u(rng), y, z}, Vec3(1, 0, 0), 0.04, 4, p));
  }
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      for (int k = 0; k < 4; ++k) {
        const Vec3 x(0.005 + 0.01 * i + 0.001 * u(rng), 0.005 + 0.01 * j + 0.001 * u(rng), 0.0535 + 0.0045 * k);
        SphereSpec s = sphere(x, Vec3(0.1 * u(rng), 0.1 * u(rng), 0.0));
        s.radius_m = 0.0015 + 0.0007 * u(rng);
        c.spheres.push_back(s);
      }
    }
  }
  c.integration.dt_s = std::min(c.integration.dt_s, 0.9 * 0.5 * critical_time_step_s(c));
  return c;
}

}  // namespace winnow::engine::test
