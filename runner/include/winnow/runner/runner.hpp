// SPDX-License-Identifier: MIT
#pragma once
// winnow-run: the engine without the service. Reads an experiment JSON (config/experiment_json.hpp),
// runs it with progress on stderr, and writes what it recorded as JSON lines:
//   {"type":"sample","t_s":…,"S":…}          one per sample interval
//   {"type":"straw_passed","t_s":…,"mass_kg":…}
//   {"type":"result", …counts, steps, dt, wall time, steps per second…, "fit": {…}}
// A bad file is rejected before anything runs (exit 2, every error on stderr naming its field) and
// nothing is written; the output file appears only when the run is complete (temporary + rename).

#include <string>
#include <vector>

namespace winnow::runner {

/// Exit codes: 0 done, 1 failed while running, 2 bad arguments or bad scenario, 130 interrupted.
int run(const std::vector<std::string>& args);

}  // namespace winnow::runner
