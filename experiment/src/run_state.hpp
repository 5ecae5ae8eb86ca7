// SPDX-License-Identifier: MIT
#pragma once
// What a checkpoint of run_experiment holds beside the engine's state (experiment.hpp,
// "Checkpoints"): the format version, the experiment's config, where the phase machine is and
// what the run has gathered so far (curve, straw passes, the settling, the bed, the snapshots
// taken). run_state.cpp writes and reads it as fields "checkpoint.*", "config.*" and "run.*".

#include "winnow/engine/state_record.hpp"
#include "winnow/experiment/experiment.hpp"

#include <cstdint>
#include <vector>

namespace winnow::experiment::detail {

/// Where run_experiment is: the phase, the units done in it (tap steps while filling, sample
/// intervals in the other phases), the steps done into the next unit (a run stopped inside one),
/// and the values the later phases need from the earlier ones.
struct RunCursor {
  Phase phase = Phase::filling;
  std::uint64_t done = 0;
  std::uint64_t partial_steps = 0;
  double total_s = 0.0;          ///< the run's simulated time, for Progress::fraction_done
  double settle_start_s = 0.0;
  bool at_rest = false;
  std::uint64_t next_snapshot = 0;
};

struct RunState {
  RunCursor cursor;
  /// The result as gathered so far: curve, straw_passed (times from 0 until the release, then
  /// from the release), settle_*, bed, released_grain_mass_kg, grain_count.
  ExperimentResult result;
  double grain_mass_kg = 0.0;   ///< separated so far
  double release_time_s = 0.0;  ///< simulated time of the release (0 before it)
  /// What grain_release was given (the resumed run releases the same kernels before restoring).
  double release_top_m = 0.0, release_box_velocity_m_per_s = 0.0;
  std::vector<engine::Snapshot> snapshots;  ///< taken so far (re-sent to the observer on resume)
};

void put_run_state(engine::StateRecord& out, const ExperimentConfig& config, const RunState& run);
/// Reads what put_run_state wrote; throws engine::InvalidState naming the field when the format
/// version is another, the config differs from `config` (threads aside: they do not change a
/// bit), or a field is missing, misshapen or out of range.
[[nodiscard]] RunState get_run_state(const engine::StateRecord& in, const ExperimentConfig& config);

}  // namespace winnow::experiment::detail
