// SPDX-License-Identifier: MIT
#include "winnow/engine/straw.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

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

double straw_polar_moment_m4(const StrawProperties& p) { return 2.0 * straw_second_moment_m4(p); }

double tube_spin_inertia_kg_m2(const StrawProperties& p, double mass_kg) {
  const double ri = p.outer_radius_m - p.wall_m;
  return 0.5 * mass_kg * (p.outer_radius_m * p.outer_radius_m + ri * ri);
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
  s.spin_inertia = tube_spin_inertia_kg_m2(p, s.node_mass_kg);
  s.torsion_stiffness = p.shear_modulus_pa * straw_polar_moment_m4(p) / rest_length_m;
  s.torsion_damping = p.damping_ratio * std::sqrt(2.0 * s.torsion_stiffness * s.spin_inertia);
  return s;
}

double straw_critical_time_step_s(const StrawProperties& p, double rest_length_m) {
  const StrawModel s = make_straw_model(p, rest_length_m, 0, 2);
  const double w_axial = 2.0 * std::sqrt(s.axial_stiffness / s.node_mass_kg);
  const double w_bend = 4.0 * std::sqrt(s.bending_stiffness / s.node_mass_kg) / rest_length_m;
  const double w = std::max(w_axial, w_bend);
  const double z = p.damping_ratio;
  // Torsion does not bound it: the spins go through their springs implicitly (straw.hpp).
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

namespace {

// A joint folded back on itself (u1 = −u2), where the transport is undefined (and bending is
// huge), has no twist.
constexpr double folded = 1e-9;

// κb = 2 u1 × u2 / (1 + u1·u2) of a joint between unit axes u1 and u2 (Bergou et al. 2008: the
// twist's gradient in the positions is built from it), zero at a folded joint.
[[gnu::always_inline]] inline Vec3 curvature_binormal(const Vec3& u1, const Vec3& u2) {
  const double c = u1.dot(u2);
  if (!(1.0 + c > folded)) return Vec3::Zero();
  return (2.0 / (1.0 + c)) * u1.cross(u2);
}

}  // namespace

void add_straw_internal_forces(const StrawModel& s, const StrawState& state, Vec3* f) {
  const Vec3* x = state.x;
  const Vec3* v = state.v;
  const std::uint32_t n = s.node_count;
  if (n < 2) return;
  const double l0 = s.rest_length_m;
  const double ke = s.axial_stiffness;
  const double ce = s.axial_damping;
  const double kb = s.bending_stiffness;
  const double cb = s.bending_damping;
  const double kt = s.torsion_stiffness;
  const bool torsion = kt > 0.0;
  // The node forces of one torsion spring of stiffness k and twist τ between a previous segment
  // (axis u1, length len1) and a next one (u2, len2); a clamp is a segment whose nodes are not
  // moved (null targets). Its torques on the spins are integrated with the spins
  // (advance_straw_spins, which also leaves τ).
  auto twist_joint = [](double k, double tau, const Vec3& u1, const Vec3& u2, double inv_len1, double inv_len2,
                        Vec3* f_prev, Vec3* f_mid, Vec3* f_next) {
    if (tau == 0.0) return;
    // −k τ ∂τ/∂x: ∂τ/∂x_prev = −κb/(2 len1), ∂τ/∂x_next = κb/(2 len2), the middle node −(both).
    // An edge that is a clamp's (fixed) has no gradient: its nodes are not passed.
    const Vec3 curvature = (0.5 * k * tau) * curvature_binormal(u1, u2);
    const Vec3 on_prev = f_prev ? Vec3(inv_len1 * curvature) : Vec3(Vec3::Zero());
    const Vec3 on_next = f_next ? Vec3(-inv_len2 * curvature) : Vec3(Vec3::Zero());
    if (f_prev) *f_prev += on_prev;
    if (f_next) *f_next += on_next;
    if (f_mid) *f_mid -= on_prev + on_next;
  };
  Vec3 u_prev = Vec3::Zero();
  double len_prev = 0.0;
  double inv_len_prev = 0.0;
  Vec3 w_prev = Vec3::Zero();  // d(u_prev)/dt
  for (std::uint32_t i = 0; i + 1 < n; ++i) {
    const Vec3 d = x[i + 1] - x[i];
    const double len = d.norm();
    if (len <= 0.0) continue;
    const double inv_len = 1.0 / len;
    const Vec3 u = d * inv_len;
    const Vec3 dv = v[i + 1] - v[i];
    const double stretch_rate = dv.dot(u);
    const double fa = ke * (len - l0) + ce * stretch_rate;
    const Vec3 w = (dv - stretch_rate * u) * inv_len;  // du/dt
    // The spin's angular momentum I_s ω_s û turns with the axis: d/dt = I_s ω_s u̇ + I_s ω̇_s û.
    // The spin torque pays the second part; the first is taken from the rotation across the
    // axis, as the couple M = −I_s ω_s u̇ on the nodes, (M × d)/|d|² (gyroscopic: ⟂ ω_chord, it
    // does no work, whichever ω_s it takes). It takes the spin after the solve, not the rate
    // Δφ/dt the contacts read: with the rate, straw_spin_test (d) drifts by 2.8e-6 of |L|
    // instead of 1.9e-6 (both O(dt)), the energy the same to 3 digits. Added with the axial
    // force: one update of each node.
    const Vec3 on_start = fa * u - ((-s.spin_inertia * state.spin[i]) * inv_len) * w.cross(u);
    f[i] += on_start;
    f[i + 1] -= on_start;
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
      Vec3 on_next = f_next + d_next;
      Vec3 on_prev = f_prev + d_prev;
      if (torsion && state.twist[i] != 0.0) {
        // −k τ ∂τ/∂x (straw.hpp): +k τ κb/(2 L1) on node i−1, −k τ κb/(2 L2) on node i+1.
        const Vec3 curvature = (0.5 * kt * state.twist[i]) * curvature_binormal(u_prev, u);
        on_prev += inv_len_prev * curvature;
        on_next -= inv_len * curvature;
      }
      f[i + 1] += on_next;
      f[i - 1] += on_prev;
      f[i] -= on_next + on_prev;
    }
    u_prev = u;
    len_prev = len;
    inv_len_prev = inv_len;
    w_prev = w;
  }
  if (s.clamped_start) {
    add_clamp_forces(s.clamp_start_direction, 2.0 * kb, 2.0 * cb, x[0], x[1], v[0], v[1], f[0], f[1]);
    const double len = (x[1] - x[0]).norm();
    if (torsion && len > 0.0) {
      // The clamp is the previous "segment", of fixed axis.
      twist_joint(2.0 * kt, state.twist[0], s.clamp_start_direction, (x[1] - x[0]) / len, 1.0 / len, 1.0 / len, nullptr,
                  &f[0], &f[1]);
    }
  }
  if (s.clamped_end) {
    add_clamp_forces(-s.clamp_end_direction, 2.0 * kb, 2.0 * cb, x[n - 1], x[n - 2], v[n - 1], v[n - 2], f[n - 1],
                     f[n - 2]);
    const double len = (x[n - 1] - x[n - 2]).norm();
    if (torsion && len > 0.0) {
      twist_joint(2.0 * kt, state.twist[n - 1], (x[n - 1] - x[n - 2]) / len, s.clamp_end_direction, 1.0 / len,
                  1.0 / len, &f[n - 2], &f[n - 1], nullptr);
    }
  }
}

void advance_straw_spins(const StrawModel& s, const StrawSpinState& state, double dt, std::vector<double>& scratch) {
  const std::uint32_t n = s.node_count;
  const double k = s.torsion_stiffness;
  if (n < 2) return;
  const std::uint32_t segs = n - 1;
  if (!(k > 0.0)) {  // without torsion the spins are free and nothing twists
    std::copy(state.spin, state.spin + segs, state.rate);
    return;
  }
  const Vec3* x = state.x;
  const Vec3* v = state.v;
  double* spin = state.spin;
  double* twist = state.twist;
  // 1. The twist the drift gave the joints: ∂τ/∂x · Δx, Δx = v dt, with the gradient taken at
  //    the drift's midpoint x − v dt/2 (so the step is time-symmetric):
  //      Δτ_j = κb · [(Δx_j − Δx_{j−1}) / (2 L1) + (Δx_{j+1} − Δx_j) / (2 L2)]
  //    (a clamp joint has only its segment's term).
  Vec3 u_prev = Vec3::Zero();
  Vec3 rate_prev = Vec3::Zero();  // (Δx_{i+1} − Δx_i) / (2 L) of the previous segment
  for (std::uint32_t i = 0; i < segs; ++i) {
    const Vec3 dd = dt * (v[i + 1] - v[i]);
    const Vec3 d = x[i + 1] - x[i] - 0.5 * dd;
    const double len2 = d.squaredNorm();
    if (!(len2 > 0.0)) continue;
    const double inv_len = 1.0 / std::sqrt(len2);
    const Vec3 u = inv_len * d;
    const Vec3 rate = (0.5 * inv_len) * dd;
    if (i > 0) {
      twist[i] += curvature_binormal(u_prev, u).dot(rate_prev + rate);
    } else if (s.clamped_start) {
      twist[0] += curvature_binormal(s.clamp_start_direction, u).dot(rate);
    }
    if (i + 1 == segs && s.clamped_end) twist[segs] += curvature_binormal(u, s.clamp_end_direction).dot(rate);
    u_prev = u;
    rate_prev = rate;
  }
  // 2. The spins through the torsion springs over dt, by the implicit midpoint rule (segment i
  //    turns by Δφ_i = dt ω̄_i, ω̄ the mean of the old and new spin):
  //      I_s (ω' − ω) = −dt Dᵀ [k (τ₀ + D Δφ/2) + c D ω̄],
  //    τ₀ the twists after step 1, (D Δφ)_j = Δφ_j − Δφ_{j−1} at joint j (a clamp joint sees
  //    only its segment). That is (I_s + B) ω' = (I_s − B) ω − dt Dᵀ k τ₀ with the tridiagonal
  //    B = dt/2 (dt/2 Dᵀ k D + Dᵀ c D), solved by Thomas' algorithm. Stable at any step, and it
  //    keeps the springs' energy for a frozen axis; the spins' contact torques are kicked around
  //    it like every other force. Then τ = τ₀ + D Δφ.
  scratch.resize(3 * static_cast<std::size_t>(segs));
  double* diag = scratch.data();            // B_ii
  double* sup = scratch.data() + segs;      // Thomas' c′
  double* rhs = scratch.data() + 2 * segs;  // Thomas' d′, then ω'
  const double inertia = s.spin_inertia;
  const double q = 0.5 * dt * (0.5 * dt * k + s.torsion_damping);  // one interior joint's −B_ij; a clamp's is 2q
  // Segment i lies between joint i (it is that joint's next segment: Dᵀ = +1) and joint i + 1
  // (its previous one: Dᵀ = −1); the end joints count only when clamped, with weight 2.
  for (std::uint32_t i = 0; i < segs; ++i) {
    const double w_before = i > 0 ? 1.0 : (s.clamped_start ? 2.0 : 0.0);
    const double w_after = i + 1 < segs ? 1.0 : (s.clamped_end ? 2.0 : 0.0);
    diag[i] = (w_before + w_after) * q;
    double r = (inertia - diag[i]) * spin[i] - dt * k * (w_before * twist[i] - w_after * twist[i + 1]);
    if (i > 0) r += q * spin[i - 1];
    if (i + 1 < segs) r += q * spin[i + 1];
    rhs[i] = r;
  }
  // Thomas: diagonal I_s + B_ii, off-diagonals −q between neighbours.
  double pivot = inertia + diag[0];
  sup[0] = -q / pivot;
  rhs[0] /= pivot;
  for (std::uint32_t i = 1; i < segs; ++i) {
    pivot = inertia + diag[i] + q * sup[i - 1];
    sup[i] = -q / pivot;
    rhs[i] = (rhs[i] + q * rhs[i - 1]) / pivot;
  }
  for (std::uint32_t i = segs - 1; i-- > 0;) rhs[i] -= sup[i] * rhs[i + 1];
  double* rate = state.rate;  // each segment turns by Δφ = dt · rate
  for (std::uint32_t i = 0; i < segs; ++i) {
    rate[i] = 0.5 * (spin[i] + rhs[i]);
    spin[i] = rhs[i];
  }
  if (s.clamped_start) twist[0] += dt * rate[0];
  for (std::uint32_t j = 1; j < segs; ++j) twist[j] += dt * rate[j] - dt * rate[j - 1];
  if (s.clamped_end) twist[segs] -= dt * rate[segs - 1];
}

double straw_internal_energy_j(const StrawModel& s, const Vec3* x, const double* twist) {
  const std::uint32_t n = s.node_count;
  double energy = 0.0;
  Vec3 u_prev = Vec3::Zero();
  auto angle = [](const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); };
  const double kt = s.torsion_stiffness;
  for (std::uint32_t i = 0; i + 1 < n; ++i) {
    const Vec3 d = x[i + 1] - x[i];
    const double len = d.norm();
    energy += 0.5 * s.axial_stiffness * (len - s.rest_length_m) * (len - s.rest_length_m);
    const Vec3 u = d / len;
    if (i > 0) {
      const double th = angle(u_prev, u);
      energy += 0.5 * s.bending_stiffness * th * th + 0.5 * kt * twist[i] * twist[i];
    }
    u_prev = u;
  }
  if (s.clamped_start && n >= 2) {
    const double th = angle(s.clamp_start_direction, (x[1] - x[0]).normalized());
    energy += s.bending_stiffness * th * th + kt * twist[0] * twist[0];
  }
  if (s.clamped_end && n >= 2) {
    const double th = angle(s.clamp_end_direction, (x[n - 1] - x[n - 2]).normalized());
    energy += s.bending_stiffness * th * th + kt * twist[n - 1] * twist[n - 1];
  }
  return energy;
}

}  // namespace winnow::engine
