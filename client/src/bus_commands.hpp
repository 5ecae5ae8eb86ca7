// SPDX-License-Identifier: MIT
#pragma once
// The commands of `winnow` that talk to servers over DDS: submit, crop-set, status, list, watch,
// cancel, result, eval. Each returns an exit code (exit_codes.hpp) and writes errors to stderr
// saying what to do.

#include "client_bus.hpp"
#include "job_filter.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace winnow::client {

struct SubmitArgs {
  std::string file;                 ///< JSON job file (an experiment file plus job fields)
  std::string job_id;
  std::string preset;
  std::string crop_set;             ///< a named crop set the server knows
  std::string crop_file;            ///< a crop set file to publish first ({"set_id", "preset", "crop"})
  std::vector<std::string> sets;    ///< "crop.straw_length_m=0.2", "settings.seed=3"
  int priority = 0;
  bool priority_given = false;
  std::string owner;
  bool wait = false;
  bool watch = false;
  bool json = false;
};

int submit(const Options& options, const SubmitArgs& args);
int put_crop_set(const Options& options, const std::string& file);
int status(const Options& options, const std::vector<std::string>& job_ids, const JobFilter& filter, bool json);
int list(const Options& options, const JobFilter& filter, bool json);
/// The live curve and progress until the job ends; `json`: one JSON line per update instead
/// ({"job_id", "state", "phase", "progress", "simulated_s", "eta_s", "S", "points"}), then the
/// result as one line {"result": …} (the `ros2 action send_goal --feedback` of winnow).
int watch(const Options& options, const std::string& job_id, bool plain, bool json = false);
/// Cancels every job named; exit ok when each ended cancelled.
int cancel(const Options& options, const std::vector<std::string>& job_ids, const std::string& reason);
int result(const Options& options, const std::string& job_id, bool json, bool with_curve, bool wait);
/// JSON lines of crop sets (or job documents) on stdin → one JSON line each on stdout, in input
/// order. All lines are submitted at once; `parallel` is reserved.
int eval(const Options& options, const std::string& preset, const std::string& settings_file, int parallel);
/// One output line of `eval`: the job's outcome (msg::to_json of its result, or {"error", "job_id"}) as
/// {"line", "job_id", "state", "fit", "curve", "archive_path"}, or {"line", "error"[, "job_id"]}.
[[nodiscard]] nlohmann::json eval_line(const nlohmann::json& outcome, std::size_t line);

/// Builds a request document from a job file and flags; problems go to `errors`.
[[nodiscard]] nlohmann::json request_document(const SubmitArgs& args, std::vector<std::string>& errors);

}  // namespace winnow::client
