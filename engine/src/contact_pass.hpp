// SPDX-License-Identifier: MIT
#pragma once
// The contact pass: every pair type (sphere–sphere, sphere–segment, segment–segment, each body
// against walls and bars) is found by ONE kernel per type (geometry, joint rule, periodic image,
// effective mass and radius), and the same kernels serve the forces and the elastic energy, as
// HOOMD-blue's PotentialPair loop serves both with one evaluator. A straw contact that has just
// passed across a joint to the neighbouring pair takes its history along before its force is
// computed (straw.hpp, one contact per joint region). Forces go into per-pair slots in parallel,
// then each body gathers its pairs in list order (so the thread count does not change a bit);
// straw internals are added per straw.

#include "simulation_state.hpp"

namespace winnow::engine {

/// Forces and torques on every body at time t_force (gravity, the box's inertia, drag, contacts,
/// straw internals). history_dt: the step the tangential springs advance by (0 when forces are
/// only refreshed, e.g. at construction or after adding bodies).
void compute_forces(SimulationState& s, double t_force, double history_dt);
/// The same, as the team's part inside a parallel region of s.threads threads that every thread
/// calls (Simulation::step's one region per step); no barrier at its end (integrator.hpp).
void compute_forces_team(SimulationState& s, double t_force, double history_dt);

/// Elastic energy stored in the normal springs of all contacts now [J].
[[nodiscard]] double contact_energy_j(const SimulationState& s);

}  // namespace winnow::engine
