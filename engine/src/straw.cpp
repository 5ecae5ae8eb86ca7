// SPDX-License-Identifier: MIT
#include "winnow/engine/straw.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace winnow::engine {

double straw_second_moment_m4(const StrawProperties& p) {
  const double ri = p.outer_radius_m - p.wall_m;
  const double r = p.outer_radius_m;
  return std::numbers::pi / 4.0 * (r * r * r * r - ri * ri * ri * ri);
}

double straw_wall_area_m2(const StrawProperties& p) {
  const double ri = p.outer_radius_m - p.wall_m;
  const double r = p.outer_radius_m;
  return std::numbers::pi * (r * r - ri * ri);
}

StrawModel make_straw_model(const StrawProperties& p, double rest_length_m, std::uint32_t first_node,
                            std::uint32_t node_count) {
  StrawModel s;
  s.first_node = first_node;
  s.node_count = node_count;
  s.radius_m = p.outer_radius_m;
  s.rest_length_m = rest_length_m;
  s.node_mass_kg = p.unit_mass_kg_per_m * rest_length_m;
  s.axial_stiffness = p.tensile_modulus_pa * straw_wall_area_m2(p) / rest_length_m;
  s.axial_damping = 2.0 * p.damping_ratio * std::sqrt(s.axial_stiffness * 0.5 * s.node_mass_kg);
  s.bending_stiffness = p.bending_modulus_pa * straw_second_moment_m4(p) / rest_length_m;
  s.bending_damping = p.damping_ratio * rest_length_m * std::sqrt(s.bending_stiffness * s.node_mass_kg);
  return s;
}

double straw_critical_time_step_s(const StrawProperties& p, double rest_length_m) {
  const StrawModel s = make_straw_model(p, rest_length_m, 0, 2);
  const double w_axial = 2.0 * std::sqrt(s.axial_stiffness / s.node_mass_kg);
  const double w_bend = 4.0 * std::sqrt(s.bending_stiffness / s.node_mass_kg) / rest_length_m;
  const double w = std::max(w_axial, w_bend);
  const double z = p.damping_ratio;
  return 2.0 / w * (std::sqrt(1.0 + z * z) - z);
}

namespace {

// Wall joint: bending spring of stiffness k between a fixed direction d and the segment a → b
// (a is the clamped node). Adds forces to fa, fb.
void add_clamp_forces(const Vec3& d, double k, double c, const Vec3& xa, const Vec3& xb, const Vec3& va,
                      const Vec3& vb, Vec3& fa, Vec3& fb) {
  const Vec3 e = xb - xa;
  const double len = e.norm();
  if (len <= 0.0) return;
  const Vec3 u = e / len;
  const double cs = std::clamp(d.dot(u), -1.0, 1.0);
  const double sn = d.cross(u).norm();
  const double theta = std::atan2(sn, cs);
  const double ratio = sn > 1e-12 ? theta / sn : 1.0;
  Vec3 f = (k * ratio / len) * (d - cs * u);
  const Vec3 rate = (vb - va - (vb - va).dot(u) * u) / len;  // du/dt
  f -= (c / len) * rate;                                      // P rate = rate (already ⟂ u)
  fb += f;
  fa -= f;
}

}  // namespace

void add_straw_internal_forces(const StrawModel& s, const Vec3* x, const Vec3* v, Vec3* f) {
  const std::uint32_t n = s.node_count;
  if (n < 2) return;
  const double l0 = s.rest_length_m;
  const double ke = s.axial_stiffness;
  const double ce = s.axial_damping;
  const double kb = s.bending_stiffness;
  const double cb = s.bending_damping;
  Vec3 u_prev = Vec3::Zero();
  double len_prev = 0.0;
  Vec3 w_prev = Vec3::Zero();  // d(u_prev)/dt
  for (std::uint32_t i = 0; i + 1 < n; ++i) {
    const Vec3 d = x[i + 1] - x[i];
    const double len = d.norm();
    if (len <= 0.0) continue;
    const Vec3 u = d / len;
    const Vec3 dv = v[i + 1] - v[i];
    const double stretch_rate = dv.dot(u);
    const double fa = ke * (len - l0) + ce * stretch_rate;
    f[i] += fa * u;
    f[i + 1] -= fa * u;
    const Vec3 w = (dv - stretch_rate * u) / len;  // du/dt
    if (i > 0 && len_prev > 0.0) {
      // Joint at node i between segment i−1 (u_prev) and segment i (u).
      const double cs = std::clamp(u_prev.dot(u), -1.0, 1.0);
      const double sn = u_prev.cross(u).norm();
      const double theta = std::atan2(sn, cs);
      const double ratio = sn > 1e-12 ? theta / sn : 1.0;
      const Vec3 f_next = (kb * ratio / len) * (u_prev - cs * u);
      const Vec3 f_prev = (-kb * ratio / len_prev) * (u - cs * u_prev);
      // Damping of d(u2 − u1)/dt: projected onto each segment's normal plane.
      const Vec3 r = w - w_prev;
      const Vec3 d_next = (-cb / len) * (r - r.dot(u) * u);
      const Vec3 d_prev = (-cb / len_prev) * (r - r.dot(u_prev) * u_prev);
      f[i + 1] += f_next + d_next;
      f[i - 1] += f_prev + d_prev;
      f[i] -= f_next + f_prev + d_next + d_prev;
    }
    u_prev = u;
    len_prev = len;
    w_prev = w;
  }
  if (s.clamped_start) {
    add_clamp_forces(s.clamp_start_direction, 2.0 * kb, 2.0 * cb, x[0], x[1], v[0], v[1], f[0], f[1]);
  }
  if (s.clamped_end) {
    add_clamp_forces(-s.clamp_end_direction, 2.0 * kb, 2.0 * cb, x[n - 1], x[n - 2], v[n - 1], v[n - 2], f[n - 1],
                     f[n - 2]);
  }
}

double straw_internal_energy_j(const StrawModel& s, const Vec3* x) {
  const std::uint32_t n = s.node_count;
  double energy = 0.0;
  Vec3 u_prev = Vec3::Zero();
  auto angle = [](const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); };
  for (std::uint32_t i = 0; i + 1 < n; ++i) {
    const Vec3 d = x[i + 1] - x[i];
    const double len = d.norm();
    energy += 0.5 * s.axial_stiffness * (len - s.rest_length_m) * (len - s.rest_length_m);
    const Vec3 u = d / len;
    if (i > 0) {
      const double th = angle(u_prev, u);
      energy += 0.5 * s.bending_stiffness * th * th;
    }
    u_prev = u;
  }
  if (s.clamped_start && n >= 2) {
    const double th = angle(s.clamp_start_direction, (x[1] - x[0]).normalized());
    energy += s.bending_stiffness * th * th;
  }
  if (s.clamped_end && n >= 2) {
    const double th = angle(s.clamp_end_direction, (x[n - 1] - x[n - 2]).normalized());
    energy += s.bending_stiffness * th * th;
  }
  return energy;
}

}  // namespace winnow::engine
