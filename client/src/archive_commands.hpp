// SPDX-License-Identifier: MIT
#pragma once
// The commands of `winnow` that read a job's HDF5 archive: export (from the archive, or from the
// bus when none is named), compare and history (offline). Each returns an exit code (exit_codes.hpp).

#include "client_bus.hpp"
#include "job_filter.hpp"

#include <string>
#include <vector>

namespace winnow::client {

/// A job's curve and fit as CSV (t_s,S) or JSON, from `archive` (a file or an archive folder)
/// or, when it is empty, from the result on the bus.
int export_curve(const Options& options, const std::string& job_id, const std::string& format,
                 const std::string& archive, const std::string& output);
/// A measured curve (CSV t,S) against the archived curves of jobs (or of a sweep's finished runs):
/// RMSE, maximum deviation, t_0.8 difference per job, and whether it lies inside their envelope.
int compare(const std::string& measured_file, std::vector<std::string> job_ids, const std::string& sweep_file,
            const std::string& archive_dir, double tolerance, bool json);

/// The finished jobs of an archive folder, oldest first (like sacct: beyond the servers'
/// retention, for as long as the archive is kept): finish time, id, owner, preset, server, wall
/// time, steps and the fit, filtered by `filter` (its time is the finish time). Files that are
/// not readable archives are named on stderr and skipped.
int history(const std::string& archive_dir, const JobFilter& filter, bool json);

}  // namespace winnow::client
