// SPDX-License-Identifier: MIT
#pragma once
// The spheres (grain kernels) as structure of arrays, in storage order. Storage is re-sorted by
// grid cell at every neighbour rebuild (PairLists::rebuild); `id` is the stable identity.
// Every per-sphere array is named once, in for_each_field(), and add, permute, erase and the
// memory count all walk that list: a new per-sphere field is added there and nowhere else.

#include "bytes_of.hpp"
#include "lateral_period.hpp"
#include "obstacles.hpp"
#include "winnow/engine/config.hpp"

#include <cstdint>
#include <vector>

namespace winnow::engine {

class SphereStore {
 public:
  std::vector<Vec3> x;           ///< position [m], box frame
  std::vector<Vec3> v;           ///< velocity [m/s]
  std::vector<Vec3> w;           ///< angular velocity [rad/s]
  std::vector<Vec3> force;       ///< force [N] of the last force pass
  std::vector<Vec3> torque;      ///< torque [N m] of the last force pass
  std::vector<Vec3> external;    ///< external force [N] set by the user
  std::vector<Vec3> x_at_build;  ///< position at the last neighbour-list build
  std::vector<double> radius_m, mass_kg, inv_mass, inv_inertia;
  std::vector<std::uint32_t> id;
  std::vector<Material> material;
  std::vector<SphereSlots> slots;                ///< wall and bar contact histories
  std::vector<SphereSlotRolling> slot_rolling;   ///< their rolling histories (only with rolling)

  /// Whether some pair has rolling resistance (then slot_rolling is kept); set before any add.
  bool rolling = false;

  [[nodiscard]] std::size_t size() const { return x.size(); }

  /// Appends one sphere (wrapped into the periodic cell when the sides are periodic) and
  /// returns its id.
  std::uint32_t add(const SphereSpec& spec, const LateralPeriod& period);
  /// Reorders every field: new index i takes old index order[i].
  void permute(const std::vector<std::uint32_t>& order, int threads);
  /// Keeps the spheres with keep[i] != 0, in order; returns whether any was dropped.
  bool keep_only(const std::vector<std::uint8_t>& keep);
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  template <class Self, class F>
  static void walk(Self& s, F&& visit) {
    visit(s.x), visit(s.v), visit(s.w), visit(s.force), visit(s.torque), visit(s.external), visit(s.x_at_build);
    visit(s.radius_m), visit(s.mass_kg), visit(s.inv_mass), visit(s.inv_inertia), visit(s.id), visit(s.material);
    visit(s.slots);
    if (s.rolling) visit(s.slot_rolling);
  }

 public:
  /// Calls visit(field) for every per-sphere array (slot_rolling only with rolling).
  template <class F>
  void for_each_field(F&& visit) {
    walk(*this, visit);
  }
  template <class F>
  void for_each_field(F&& visit) const {
    walk(*this, visit);
  }

 private:
  std::uint32_t m_next_id = 0;
};

}  // namespace winnow::engine
