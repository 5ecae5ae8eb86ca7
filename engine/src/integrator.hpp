// SPDX-License-Identifier: MIT
#pragma once
// Velocity Verlet in the box frame, and the removal of bodies that passed the grating.
//   kick_drift: v += a dt/2, x += v dt (spheres also ω += α dt/2, straw segments ω_s += α_s dt/2,
//               then the straws' spins and twists through the torsion springs, straw.hpp)
//   kick:       v += a dt/2 (and ω, ω_s) with the new forces
// A body whose velocity is not finite or carries it further than the smallest body radius in one
// step has run away (the step is too large for some contact or spring): fail_unstable names it.

#include "simulation_state.hpp"
#include "winnow/engine/observer.hpp"

namespace winnow::engine {

// kick_drift and kick are the team's part of the step: every thread of the step's parallel
// region (Simulation::step) calls them, and their loops are shared among the team (orphaned
// `omp for ... nowait`, no barrier at their end). Each thread's share of a loop is the same in
// every such loop over the same bodies (schedule(static) over the same count: OpenMP gives
// the same iterations to the same thread), so kick reads only forces that the same thread
// wrote in compute_forces_team, and needs no barrier after it.

/// First half kick and drift of this thread's share. Adds its bodies' displacements since the
/// last list build to `drift` (skin_trigger.hpp); sets `bad` when one ran away.
void kick_drift(SimulationState& s, double dt, DriftSinceBuild& drift, bool& bad);
/// Second half kick of this thread's share; sets `bad` when some body ran away.
void kick(SimulationState& s, double dt, bool& bad);
/// Throws std::runtime_error naming the first body that ran away (called when kick_drift or
/// kick reported one).
[[noreturn]] void fail_unstable(const SimulationState& s, double dt);
/// Removes the spheres whose centre is more than their radius + pass depth below the grating and
/// the straws all of whose nodes are below the pass depth, reporting each to `observer`; rebuilds
/// the lists when any body left.
void remove_passed(SimulationState& s, Observer* observer);

}  // namespace winnow::engine
