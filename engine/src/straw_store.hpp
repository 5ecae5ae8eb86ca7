// SPDX-License-Identifier: MIT
#pragma once
// The straws: per-straw constants, their nodes (contiguous per straw, in straw order) and the
// segment index derived from them (straw.hpp says who owns mass, shape and force). Each level
// names its arrays once (for_each_straw_field, for_each_node_field) and add, erase and the
// memory count walk those lists. The joint rule and the point mass of a segment live here too.

#include "bytes_of.hpp"
#include "obstacles.hpp"
#include "winnow/engine/config.hpp"
#include "winnow/engine/straw.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace winnow::engine {

class StrawStore {
 public:
  // Per straw.
  std::vector<StrawModel> models;
  std::vector<std::uint32_t> id;
  std::vector<double> mass_kg;
  // Per node (a straw's nodes are contiguous, from models[k].first_node).
  std::vector<Vec3> x, v, force, external, x_at_build;
  std::vector<double> node_mass_kg, node_inv_mass;
  std::vector<std::uint8_t> fixed;
  // Per segment, stored at its first node (straw.hpp; a straw's last node holds spin 0, inverse
  // spin inertia 0, so the node loops need no test for it); per joint, at its node.
  std::vector<double> spin;              ///< ω_s about the segment axis [rad/s]
  std::vector<double> spin_torque;       ///< total torque about the axis of the last force pass [N m]
  std::vector<double> spin_inv_inertia;  ///< 1 / I_s [1/(kg m²)]
  std::vector<double> twist;             ///< τ of the joint at this node (node 0, last: the clamps') [rad]
  /// The spin the segment turned with in the last drift, Δφ/dt (advance_straw_spins): what its
  /// contacts see (segment_angular_velocity), as they see the nodes' drift velocities [rad/s].
  std::vector<double> spin_rate;
  // Per segment, derived by index_segments() (segments of a straw are contiguous too).
  std::vector<std::uint32_t> seg_node;   ///< first node of the segment
  std::vector<std::uint32_t> seg_straw;  ///< index of its straw
  std::vector<std::uint32_t> seg_local;  ///< its index within the straw
  std::vector<std::uint8_t> seg_last;    ///< its end node is the straw's last node
  std::vector<std::uint64_t> seg_key;    ///< stable key (straw id, local index)
  std::vector<SegmentSlots> seg_slots;   ///< wall and bar contact histories
  std::vector<Vec3> seg_fa, seg_fb;      ///< contact forces on its two nodes, this step
  std::vector<double> seg_spin_torque;   ///< contact torque about its axis, this step

  /// One two-node straw per distinct (properties, rest length) added so far, to re-check the
  /// time step when the box motion changes (Simulation::set_oscillation).
  std::vector<StrawSpec> templates;

  [[nodiscard]] std::size_t straw_count() const { return models.size(); }
  [[nodiscard]] std::size_t node_count() const { return x.size(); }
  [[nodiscard]] std::size_t segment_count() const { return seg_node.size(); }

  /// Appends one straw and re-derives the segment index; returns its id.
  std::uint32_t add(const StrawSpec& spec);
  /// Drops the straws with drop[k] != 0 (their nodes and segments with them).
  void erase(const std::vector<std::uint8_t>& drop);
  [[nodiscard]] std::size_t memory_bytes() const;

  [[nodiscard]] double segment_radius_m(std::uint32_t seg) const { return models[seg_straw[seg]].radius_m; }
  /// The mass an impulse at axis parameter t of segment `seg` sees: 1/m = (1−t)²/m_0 + t²/m_1.
  [[nodiscard]] double segment_point_mass(std::uint32_t seg, double t) const {
    const std::uint32_t a = seg_node[seg];
    const double inv = (1.0 - t) * (1.0 - t) / node_mass_kg[a] + t * t / node_mass_kg[a + 1];
    return 1.0 / inv;
  }
  /// The joint rule's half that needs no neighbour (straw.hpp, "one contact per joint region"):
  /// a contact clamped to the far end (t ≥ 1) of a segment whose end node is an interior joint
  /// belongs to the next segment, which has the same point at t = 0 or holds the body inside
  /// itself. (The start of a segment, t = 0 at an interior joint, is decided by the body's
  /// projection on the previous segment: contact_pass.cpp.) Walls and bars, held at the nodes,
  /// need only this half.
  [[nodiscard]] bool owns_contact(std::uint32_t seg, double t) const { return !(t >= 1.0 && !seg_last[seg]); }
  /// The segment's start node is an interior joint (the previous segment ends there).
  [[nodiscard]] bool starts_at_joint(std::uint32_t seg) const { return seg_local[seg] > 0; }
  /// Neighbouring segments of one straw (sharing a node) never contact each other.
  [[nodiscard]] bool adjacent(std::uint32_t g, std::uint32_t h) const {
    if (seg_straw[g] != seg_straw[h]) return false;
    const std::uint32_t a = seg_local[g], b = seg_local[h];
    return (a > b ? a - b : b - a) <= 1;
  }
  /// The segment's angular velocity ω = ω_chord + ω_s û (straw.hpp), with its axis d = x_1 − x_0,
  /// over the last drift (ω_s: spin_rate).
  [[nodiscard]] Vec3 segment_angular_velocity(std::uint32_t seg, const Vec3& d) const {
    const std::uint32_t a = seg_node[seg];
    const double d2 = d.squaredNorm();
    if (!(d2 > 0.0)) return Vec3::Zero();
    const double inv_len = 1.0 / std::sqrt(d2);
    return (inv_len * inv_len) * d.cross(v[a + 1] - v[a]) + (spin_rate[a] * inv_len) * d;
  }
  [[nodiscard]] Vec3 segment_midpoint(std::uint32_t seg) const {
    const std::uint32_t a = seg_node[seg];
    return 0.5 * (x[a] + x[a + 1]);
  }

  template <class F>
  void for_each_straw_field(F&& visit) {
    visit(models), visit(id), visit(mass_kg);
  }
  template <class F>
  void for_each_node_field(F&& visit) {
    walk_nodes(*this, visit);
  }
  template <class F>
  void for_each_node_field(F&& visit) const {
    walk_nodes(*this, visit);
  }

 private:
  template <class Self, class F>
  static void walk_nodes(Self& s, F&& visit) {
    visit(s.x), visit(s.v), visit(s.force), visit(s.external), visit(s.x_at_build), visit(s.node_mass_kg);
    visit(s.node_inv_mass), visit(s.fixed), visit(s.spin), visit(s.spin_torque), visit(s.spin_inv_inertia);
    visit(s.twist), visit(s.spin_rate);
  }
  void remember_template(const StrawProperties& p, double rest_length_m);
  /// Rebuilds the segment arrays from the straws; wall/bar histories follow their segment key.
  void index_segments();

  std::uint32_t m_next_id = 0;
  std::vector<std::uint64_t> m_slot_key;  ///< seg_key when seg_slots was last laid out
};

}  // namespace winnow::engine
