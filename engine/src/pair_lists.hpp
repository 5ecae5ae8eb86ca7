// SPDX-License-Identifier: MIT
#pragma once
// The neighbour lists of the three pair types (half lists: each pair once), the tangential
// history each pair carries (and the rolling history of the pairs with a sphere, kept only when
// some material pair has rolling resistance), the per-pair force slots the contact pass fills,
// and the reverse indices the gathers read. A rebuild lays the cell grids over the bodies, sorts
// the spheres by cell, searches, and carries every active pair's history over to the new lists
// by stable ids (sphere id, segment key), so a rebuild never changes a contact. Every part of a
// rebuild runs on the simulation's threads and gives the same lists for any thread count:
// binning and reverse indices by a parallel stable counting sort, the search row by row into
// per-block buffers joined in row order (ordered_parallel.hpp), the history carried per pair.
//
// Layout: sphere–sphere pairs in rows by the first sphere (ss_start/ss_j), sphere–segment pairs
// in rows by the sphere (sg_start/sg_seg), segment–segment pairs as a flat list (gg_a < gg_b).

#include "lateral_period.hpp"
#include "ordered_parallel.hpp"
#include "sphere_store.hpp"
#include "straw_store.hpp"
#include "winnow/engine/contact_geometry.hpp"
#include "winnow/engine/neighbour_grid.hpp"
#include "winnow/engine/state_record.hpp"

#include <cstdint>
#include <vector>

namespace winnow::engine {

/// Force and torque on the first sphere of a sphere–sphere pair. The second gets −force and the
/// torque lever_ratio · (torque_i − M_r) − M_r (same lever direction, its own lever length
/// a_j = lever_ratio · a_i; M_r the rolling torque, 0 without rolling resistance).
struct SpherePairForce {
  Vec3 force;
  Vec3 torque_i;
  double lever_ratio;
};
/// Force and torque on the sphere of a sphere–segment pair (the rolling torque included), the
/// moment on the segment about its axis point (the reaction's r × (−F) and −M_r), and the
/// segment's axis parameter. The segment gets −force by the lever rule and the moment as spin
/// torque and node couple (straw.hpp).
struct SphereSegmentForce {
  Vec3 force;
  Vec3 torque;
  Vec3 segment_moment;
  double t;
};
/// Force on the first segment of a segment–segment pair (the second gets −force), the moments
/// on each about its axis point, and the two axis parameters.
struct SegmentPairForce {
  Vec3 force;
  Vec3 moment_a;
  Vec3 moment_b;
  double t_a;
  double t_b;
};

/// Which pair of a joint region holds a straw contact (straw.hpp, "one contact per joint region").
enum class JointHold : std::uint8_t {
  apart,      ///< the surfaces do not touch
  neighbour,  ///< they touch, but the neighbouring segment at a joint holds the contact
  here,       ///< this pair holds it
};
/// A sphere–segment or segment–segment contact as the contact pass finds it in a step: the
/// geometry (t_a, t_b the axis parameters), m* and R* at the contact point(s), and which pair
/// holds it.
struct StrawContact {
  ContactGeometry geo;
  double m_eff = 0.0;
  double r_eff = 0.0;
  JointHold hold = JointHold::apart;
};

/// What the neighbour search reads: the bodies, the lateral boundary and the Verlet skin; and
/// the threads it runs on (the lists do not depend on them).
struct SearchScene {
  const SphereStore& spheres;
  const StrawStore& straws;
  const LateralPeriod& period;
  double skin_m;
  int threads = 1;

  [[nodiscard]] bool sphere_pair_near(std::size_t i, std::size_t j) const;
  [[nodiscard]] bool sphere_segment_near(std::size_t i, std::uint32_t g) const;
  [[nodiscard]] bool segment_pair_near(std::uint32_t g, std::uint32_t h) const;
  /// Lays both grids over the bodies' current extent and computes the segment midpoints.
  void setup_grids(NeighbourGrid& sphere_grid, NeighbourGrid& segment_grid, std::vector<Vec3>& mids) const;

  /// The three lists found by a grid search at the current positions (gg_start: the rows of
  /// gg_b by gg_a), and the search's scratch.
  struct Found {
    std::vector<std::uint32_t> ss_start, ss_j, sg_start, sg_seg, gg_start, gg_a, gg_b;
    std::vector<double> bound;  ///< bounding-sphere radius of each segment
    std::vector<Vec3> extent;   ///< half extents of each segment's capsule's bounding box about its midpoint
    RowBlocks blocks;
  };
  /// Grid search (grids set up and binned: spheres by storage index, segments by midpoint).
  void search(const NeighbourGrid& sphere_grid, const NeighbourGrid& segment_grid, const std::vector<Vec3>& mids,
              Found& out) const;
};

class PairLists {
 public:
  // Sphere–sphere.
  std::vector<std::uint32_t> ss_start, ss_j, ss_rev_start, ss_rev;
  std::vector<Vec3> ss_shear, ss_rolling;  ///< tangential and rolling histories
  std::vector<std::uint8_t> ss_active;
  std::vector<SpherePairForce> ss_force;
  // Sphere–segment.
  std::vector<std::uint32_t> sg_start, sg_seg, sg_rev_start, sg_rev;
  std::vector<Vec3> sg_shear, sg_rolling;  ///< tangential and rolling histories (rolling: only with rolling)
  std::vector<std::uint8_t> sg_active;
  std::vector<SphereSegmentForce> sg_force;
  // Segment–segment; gg_rev entries are 2·pair + side (side 1: the segment is gg_b).
  std::vector<std::uint32_t> gg_a, gg_b, gg_rev_start, gg_rev;
  std::vector<Vec3> gg_shear;
  std::vector<std::uint8_t> gg_active;
  std::vector<SegmentPairForce> gg_force;
  std::vector<StrawContact> gg_contact;  ///< the contact pass's finding of this step, per pair

  /// The segment–segment pair (g, h), g < h, or −1 when it is not in the list.
  [[nodiscard]] std::int64_t segment_pair_index(std::uint32_t g, std::uint32_t h) const;

  /// Full rebuild: sorts `spheres` by cell, searches, carries the histories over, and records
  /// the positions the skin is measured from.
  void rebuild(SphereStore& spheres, StrawStore& straws, const LateralPeriod& period, double skin_m, int threads);
  [[nodiscard]] std::size_t memory_bytes() const;

  /// The lists as last built, their histories and the sphere ids and segment keys they were
  /// built with (fields "engine.pairs.*"): what the next step reads of them, whether it rebuilds
  /// (the histories go over by id and key) or not (the contact pass walks the lists as they are).
  /// The force slots, the reverse indices and the search's scratch are derived or rewritten every
  /// step and are not saved.
  void save(StateRecord& out, bool rolling) const;
  /// Takes the lists of a save(). Every index is checked against the saved ids and keys; with
  /// `current` (no rebuild pending, so the contact pass reads the lists as they are) the ids and
  /// keys must be the stores' own. Throws InvalidState naming the field; then nothing changed.
  void restore(const StateRecord& in, const SphereStore& spheres, const StrawStore& straws, bool current, int threads);

 private:
  void transfer_sphere_history(const SphereStore& spheres, bool rolling, int threads);
  void transfer_segment_history(const SphereStore& spheres, const StrawStore& straws, bool rolling, int threads);
  void build_reverse_indices(std::size_t sphere_count, std::size_t segment_count, int threads);

  NeighbourGrid m_sphere_grid, m_segment_grid;
  std::vector<Vec3> m_seg_mid;
  std::vector<std::uint32_t> m_cell;               ///< scratch for the sphere sort
  std::vector<std::uint32_t> m_list_sphere_id;     ///< sphere ids at the last build, by row
  std::vector<std::uint64_t> m_list_seg_key;       ///< segment keys at the last build
  SearchScene::Found m_found;                      ///< scratch for the new lists
  std::vector<Vec3> m_new_shear, m_new_rolling;    ///< scratch
  std::vector<std::uint8_t> m_new_active;          ///< scratch
  std::vector<std::int32_t> m_old_row_of_id;       ///< scratch
  std::vector<std::uint32_t> m_sg_row;             ///< scratch: the row (sphere) of each new pair
  std::vector<std::uint32_t> m_sort_scratch;       ///< scratch of the counting sorts
};

}  // namespace winnow::engine
