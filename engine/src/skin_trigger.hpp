// SPDX-License-Identifier: MIT
#pragma once
// When the neighbour lists must be rebuilt. A list built with skin s holds every pair whose
// surfaces were closer than s at the build, so it still holds every pair in contact as long as
// no pair has closed in by more than s since: |Δ_i − Δ_j| ≤ s for every two bodies, Δ the
// displacement since the build (of a sphere's centre, of a straw node; a point of a segment moves
// by a convex combination of its two nodes' Δ, so every bound below covers it too). Walls and
// bars are not in the lists (each body's are found every step, obstacles.hpp).
//
// Two bounds of max |Δ_i − Δ_j|; either one within s keeps the lists:
//   2 max |Δ_i|   the usual Verlet trigger (a body has moved half the skin);
//   |hi − lo|     the diagonal of the box around every Δ: a motion common to all bodies does not
//                 count, only their spread.
// The shaken bed moves as a whole relative to the box for most of a period (thrown up, falling
// back onto the grating), which the first bound takes for relative motion and the second does
// not. Reading both costs six min/max per body and step.

#include "winnow/engine/config.hpp"

#include <algorithm>
#include <limits>

namespace winnow::engine {

/// The displacements since the last list build of a set of bodies (a thread's share of a step's
/// drift, or the team's after merge).
struct DriftSinceBuild {
  double max_d2 = 0.0;  ///< largest |Δ|²
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());    ///< componentwise least Δ
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());  ///< componentwise largest Δ

  void add(const Vec3& d) {
    max_d2 = std::max(max_d2, d.squaredNorm());
    lo = lo.cwiseMin(d);
    hi = hi.cwiseMax(d);
  }
  void merge(const DriftSinceBuild& o) {
    max_d2 = std::max(max_d2, o.max_d2);
    lo = lo.cwiseMin(o.lo);
    hi = hi.cwiseMax(o.hi);
  }
  /// Whether lists built with this skin still hold every pair in contact (no bodies: they do).
  /// (A displacement that is not finite is the step's run-away check's, integrator.hpp.)
  [[nodiscard]] bool lists_hold(double skin_m) const {
    if (max_d2 <= 0.25 * skin_m * skin_m) return true;
    return (hi - lo).squaredNorm() <= skin_m * skin_m;
  }
};

}  // namespace winnow::engine
