// SPDX-License-Identifier: MIT
#pragma once
// What the workloads read off a running simulation: bodies that passed the grating, and the mean
// height of a set of points in the world frame (box frame + box displacement, as LIGGGHTS' c_zc).

#include "winnow/engine/simulation.hpp"

#include <cstdint>
#include <span>

namespace winnow::bench {

class PassCounter final : public engine::Observer {
 public:
  void on_passed(const engine::PassedBody& /*body*/) override { ++passed; }
  std::uint64_t passed = 0;
};

/// Mean z of `points` (box frame) in the world frame; 0 for no points.
[[nodiscard]] inline double mean_world_z(std::span<const engine::Vec3> points, const engine::Simulation& sim) {
  if (points.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : points) sum += p.z();
  return sum / static_cast<double>(points.size()) + sim.box_z_m();
}

}  // namespace winnow::bench
