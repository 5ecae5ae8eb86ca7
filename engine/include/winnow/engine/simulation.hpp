// SPDX-License-Identifier: MIT
#pragma once
// One DEM simulation of spheres and straws in an oscillating grating box.
//
// Life of a time step (velocity Verlet, `dt` an argument):
//   first half: v += a dt/2, x += v dt (and ω for spheres, the spin of straw segments, which
//     then go through their torsion springs)
//   → move the box to z(t + dt)
//   → rebuild neighbour lists if two bodies may have closed in by more than the skin since the
//     last build (a body moved skin/2, and the bodies' displacements spread over more than the
//     skin: a motion common to all of them does not count)
//   → forces: gravity, contacts (sphere–sphere, sphere–segment, segment–segment, walls, bars),
//     straw internals (axial, bending, torsion, damping); a contact on a straw also turns the
//     segment (spin about its axis, a couple across it; straw.hpp)
//   → second half: v += a dt/2
//   → remove and report bodies that passed the grating → observer
//
// Frame: the engine integrates in the box frame (the box's acceleration enters as an inertial
// force, box.hpp), so positions and velocities in SphereSpec/StrawSpec and in the read-access
// spans below are relative to the box; Snapshot and kinetic_energy_j() are in the world frame.
//
// Determinism: the same config and the same sequence of calls give the same trajectory bit for
// bit, and the thread count does not change it either: every pair's force is computed into its
// own slot of a per-pair buffer (in parallel), then each body sums its pairs in the fixed order
// of the neighbour list, and the list rebuild (in parallel too) gives the lists of a serial
// build (pair_lists.hpp); body removal is serial. So 1, 2 or n threads give identical
// trajectories (tested).
//
// Threads: integration.threads OpenMP threads per simulation (num_threads clauses, no global
// setting). A step is one parallel region (two when it rebuilds the neighbour lists, whose
// rebuild has regions of its own) with four barriers inside. How a thread waits at them is the
// OpenMP runtime's choice, set by the process's environment: libgomp's default spins a while,
// then sleeps (the fast choice on free cores); OMP_WAIT_POLICY=passive sleeps at once, which
// leaves shared or oversubscribed cores to others but costs each wait a wake-up (a mixed bed at
// 2 threads: 1.1–1.3× one thread passive, up to 2× spinning; bench/RESULTS.md).
//
// Storage: spheres are reordered by grid cell at every neighbour-list rebuild (for locality);
// ids (sphere_ids(), Snapshot, PassedBody) are stable. Straw nodes keep their order (a straw's
// nodes are contiguous; straw_first_node()).

#include "winnow/engine/config.hpp"
#include "winnow/engine/observer.hpp"
#include "winnow/engine/state_record.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <stop_token>
#include <vector>

namespace winnow::engine {

struct SimulationState;

class Simulation {
 public:
  /// Validates the config (throws InvalidConfig) and sets up the bodies.
  explicit Simulation(SimulationConfig config);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Advances one step of dt_s (must not exceed the validated stable step).
  /// Throws std::runtime_error naming the body, the step and the time when some body's state
  /// stops being finite or its speed would carry it further than the smallest body radius in one
  /// step (a numerical blow-up: such a body is never reported passed). The simulation is then
  /// left in its failed state and must not be stepped on.
  void step(double dt_s, Observer* observer = nullptr);
  /// Advances `steps` steps of the configured dt; stops early (between steps) when stop is requested.
  /// Returns the number of steps done.
  std::uint64_t run(std::uint64_t steps, Observer& observer, std::stop_token stop = {});

  /// Adds bodies between steps (e.g. releasing the grain layer). Returns the new bodies' ids.
  /// Each added body is validated like the initial ones (throws InvalidConfig).
  std::vector<std::uint32_t> add_spheres(std::span<const SphereSpec> spheres);
  std::vector<std::uint32_t> add_straws(std::span<const StrawSpec> straws);

  /// Switches the box motion (e.g. still while settling, oscillating while agitating).
  /// The phase and the amplitude ramp are relative to the current time:
  /// z = A r(t − t_now) sin(2π f (t − t_now) + phase) (OscillationSettings, config.hpp).
  /// Throws InvalidConfig (integration.dt_s) when the time step is too large for the impacts of
  /// the new motion (critical_time_step_s, config.hpp), or for a negative amplitude or frequency.
  void set_oscillation(const OscillationSettings& oscillation);

  [[nodiscard]] double time_s() const;
  [[nodiscard]] std::uint64_t step_count() const;
  [[nodiscard]] double dt_s() const;
  [[nodiscard]] double box_z_m() const;
  [[nodiscard]] double box_velocity_m_per_s() const;  ///< ż of the box now (world frame)
  [[nodiscard]] double kinetic_energy_j() const;
  [[nodiscard]] std::size_t sphere_count() const;  ///< still in the box
  [[nodiscard]] std::size_t straw_count() const;
  /// Highest point of any straw (node z + outer radius) in the box frame; −inf without straws.
  [[nodiscard]] double highest_straw_point_m() const;
  [[nodiscard]] Snapshot snapshot() const;
  [[nodiscard]] const SimulationConfig& config() const;

  // Read access for tests and analysis, in the box frame, indexed by current storage order.
  [[nodiscard]] std::span<const Vec3> sphere_positions() const;
  [[nodiscard]] std::span<const Vec3> sphere_velocities() const;
  [[nodiscard]] std::span<const Vec3> sphere_angular_velocities() const;
  [[nodiscard]] std::span<const Vec3> straw_node_positions() const;   ///< all straws' nodes, concatenated
  [[nodiscard]] std::span<const Vec3> straw_node_velocities() const;
  /// Spin ω_s [rad/s] of each straw segment about its own axis (right-handed about node j →
  /// node j+1; straw.hpp), indexed like the nodes: the segment from node j to node j+1 at j, a
  /// straw's last node holds 0.
  [[nodiscard]] std::span<const double> straw_spins() const;
  /// Stable ids of the spheres, in the storage order of sphere_positions().
  [[nodiscard]] std::span<const std::uint32_t> sphere_ids() const;
  /// Global index of the first node of straw `straw` (storage order; straws are never reordered,
  /// only compacted when one passes the grating).
  [[nodiscard]] std::size_t straw_first_node(std::size_t straw) const;
  /// Potential energy [J]: gravity (−m g·x in the box frame, meaningful with the box at rest),
  /// the normal elastic energy of every contact (Hertz 2/5 K δ^{5/2}, linear ½ k_n δ²; the
  /// tangential springs are not counted, so use it for frictionless checks) and the straws'
  /// axial, bending and torsion springs.
  [[nodiscard]] double potential_energy_j() const;
  /// Applies an external force on one straw node (global node index), kept until changed; and
  /// pins nodes in place (velocity held at zero). For bending and vibration tests.
  void set_node_external_force(std::size_t node, const Vec3& force_n);
  void set_node_fixed(std::size_t node, bool fixed);
  /// The same for spheres (index in storage order).
  void set_sphere_external_force(std::size_t sphere, const Vec3& force_n);
  /// Sets a body's velocity (box frame) between steps, e.g. to reverse a trajectory.
  void set_sphere_velocity(std::size_t sphere, const Vec3& velocity_m_per_s, const Vec3& angular_velocity_rad_per_s);
  void set_node_velocity(std::size_t node, const Vec3& velocity_m_per_s);
  /// Sets the spin of the segment that starts at global node `node` (no effect on a last node).
  void set_segment_spin(std::size_t node, double spin_rad_per_s);
  /// Clamps one end of a straw (node 0, or the last node with last_end): the end node is fixed
  /// and a wall joint of stiffness 2 k_b (a half-segment joint, straw.hpp) holds the end segment
  /// to its current direction, as a built-in beam end. Cantilever tests and holders.
  void clamp_straw_end(std::size_t straw, bool last_end);
  /// Mass-proportional viscous drag F = −rate · m · v on every body's translation (box frame),
  /// 0 (the default) = off. For quasi-static tests (damping a straw to rest); not physical.
  void set_background_damping(double rate_per_s);

  /// Number of candidate pairs in the current neighbour lists, by kind (for tests: the search is
  /// compared with brute force over all pairs within the cut-off distance).
  struct NeighbourPairs {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> sphere_sphere;    ///< sphere ids
    std::vector<std::pair<std::uint32_t, std::uint32_t>> sphere_segment;   ///< sphere id, segment index
    std::vector<std::pair<std::uint32_t, std::uint32_t>> segment_segment;  ///< segment indices
  };
  /// Pairs whose surfaces are closer than the skin at the current positions, found by the cell
  /// grid search the lists are built with (brute_force = false) or by testing all pairs (true).
  /// Adjacent segments of one straw are excluded in both. Each pair is (smaller id, larger id)
  /// for sphere–sphere and segment–segment; sorted.
  [[nodiscard]] NeighbourPairs neighbour_pairs(bool brute_force) const;
  /// How many times the neighbour lists have been rebuilt (at construction, when bodies are
  /// added or leave, and when two bodies may have closed in by more than the skin since the
  /// last build: see the step above).
  [[nodiscard]] std::uint64_t neighbour_rebuild_count() const;

  /// The whole state a step reads that earlier steps wrote, as named arrays (a checkpoint's
  /// engine part; state.cpp lists what is in it and what is not): positions, velocities, spins,
  /// the forces of the last pass, the wall, bar and pair contact histories, the neighbour lists
  /// as built and the positions they were built at, the box motion, the time and step count.
  /// Throws std::logic_error with a clamped straw end (clamp_straw_end is not kept).
  [[nodiscard]] StateRecord state() const;
  /// Takes a state() of a Simulation built from the same config with the same add_spheres and
  /// add_straws calls since (the bodies' constants come from those; the record says which of
  /// them are still in the box, in which order, and how they move and touch). The run goes on
  /// bit for bit as the saved one did, at any thread count. Throws InvalidState naming the field
  /// for a record that does not fit (missing, of the wrong shape, not finite, a body this
  /// simulation does not have, an index out of range); the simulation is then unchanged.
  void restore(const StateRecord& state);

  /// Approximate bytes of engine state in all (positions, velocities, lists, history); divide by
  /// the body count for the figure per body.
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  std::unique_ptr<SimulationState> m_state;  // engine/src/simulation_state.hpp
};

}  // namespace winnow::engine
