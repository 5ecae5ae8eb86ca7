// SPDX-License-Identifier: MIT
#pragma once
// winnow-run: the engine without the service. Reads an experiment JSON (config/experiment_json.hpp),
// runs it with progress on stderr, and writes what it recorded as JSON lines:
//   {"type":"sample","t_s":…,"S":…}          one per sample interval
//   {"type":"straw_passed","t_s":…,"mass_kg":…,"position_m":[x,y,z],"axis":[…],"tilt_rad":…,
//    "max_bend_rad":…,"end_on":…}                 one per straw through the grating (straw_pass.hpp)
//   {"type":"result", …counts, steps, dt, wall time, steps per second, the bed at release,
//    straw_passed_count, straw_passed_end_on, straw_passed_tilted, straw_end_on_max_tilt_rad…,
//    "fit": {…}}
// A bad file is rejected before anything runs (exit 2, every error on stderr naming its field) and
// nothing is written; the output file appears only when the run is complete (temporary + rename).

#include "winnow/experiment/experiment.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace winnow::runner {

/// The JSON lines of a finished run as run() writes them: the samples, the straws that passed,
/// then the result line. wall_s is this process's wall time; a run resumed from a checkpoint at
/// step resumed_at_step (0: not resumed) ran only the steps after it, so its steps_per_s counts those.
[[nodiscard]] std::string result_lines(const experiment::ExperimentConfig& config,
                                       const experiment::ExperimentResult& result, double wall_s,
                                       std::uint64_t resumed_at_step = 0);

/// Exit codes: 0 done, 1 failed while running, 2 bad arguments or bad scenario, 130 interrupted.
int run(const std::vector<std::string>& args);

}  // namespace winnow::runner
