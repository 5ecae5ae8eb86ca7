// SPDX-License-Identifier: MIT
#pragma once
// What one Simulation holds, room by room: the settings it was built from and the pair table of
// its contact law, the box, the lateral boundary, the sphere and straw stores, and the pair
// lists. Each room's code is in its own file (sphere_store, straw_store, pair_lists,
// contact_pass, integrator); simulation.cpp holds the public API and the time step.

#include "lateral_period.hpp"
#include "pair_lists.hpp"
#include "skin_trigger.hpp"
#include "sphere_store.hpp"
#include "straw_store.hpp"
#include "team_barrier.hpp"
#include "winnow/engine/box.hpp"
#include "winnow/engine/config.hpp"
#include "winnow/engine/contact_law.hpp"

#include <cstdint>
#include <limits>
#include <vector>

namespace winnow::engine {

// Work sharing: every loop of the step over spheres, straws or segment pairs gives each thread one
// contiguous block (schedule(static)). The fill lays straws from the floor up and the pair list
// follows the straws, so a block is a layer of the bed: a thread's straws meet mostly its own
// straws, and the cache lines it writes (positions, velocities, forces) are seldom read by the
// other core. Round-robin chunks of 16 straws, which evened out the floor's bar contacts, had
// every straw's neighbours half on the other core: in an hour when this VM's two vCPUs shared
// cache lines slowly, workload (c) at 2 threads took 1.43× the CPU time of blocks and 1.33×
// their wall time; when they shared them fast, the two were equal on the 0.2 m beds and blocks
// 3 % behind on the 0.3 m one (the floor's extra work on one thread). bench/RESULTS.md,
// "Contiguous blocks". Each item writes only its own slots, so the sharing does not change a bit
// of the result.

struct SimulationState {
  SimulationConfig config;
  ContactLaw law;
  Box box;
  LateralPeriod period;
  double dt = 0.0;
  double time = 0.0;
  std::uint64_t steps = 0;
  std::uint64_t rebuilds = 0;  ///< neighbour-list rebuilds so far
  int threads = 1;
  double skin = 0.0;
  double background_damping = 0.0;  ///< drag rate [1/s] on velocities relative to the box
  bool need_rebuild = true;
  // Smallest radius of any body so far: a body that moves further than this in one step has
  // run away (a numerical instability), see integrator.hpp.
  double min_radius = std::numeric_limits<double>::infinity();

  SphereStore spheres;
  StrawStore straws;
  PairLists pairs;

  // The step's team: its barrier, and each thread's displacements since the last build and
  // run-away flag of the step's drift (slot = thread number, `threads` slots sized at
  // construction; read by every thread after the barrier).
  TeamBarrier barrier;
  std::vector<DriftSinceBuild> team_drift;
  std::vector<std::uint8_t> team_bad;

  /// Gravity plus the box's inertial force per unit mass at time t (the box frame).
  [[nodiscard]] Vec3 g_effective(double t) const {
    return config.gravity_m_per_s2 - Vec3(0.0, 0.0, box.acceleration_m_per_s2(t));
  }
  void rebuild() {
    pairs.rebuild(spheres, straws, period, skin, threads);
    need_rebuild = false;
    ++rebuilds;
  }
};

}  // namespace winnow::engine
