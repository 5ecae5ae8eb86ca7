// SPDX-License-Identifier: MIT
#pragma once
// The commands of `winnow`; each returns an exit code (exit_codes.hpp) and writes errors to
// stderr saying what to do.

#include "client_bus.hpp"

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
int status(const Options& options, const std::vector<std::string>& job_ids, bool json);
int list(const Options& options, bool json);
int watch(const Options& options, const std::string& job_id, bool plain);
int cancel(const Options& options, const std::string& job_id, const std::string& reason);
int result(const Options& options, const std::string& job_id, bool json, bool with_curve, bool wait);
int export_curve(const Options& options, const std::string& job_id, const std::string& format,
                 const std::string& archive, const std::string& output);
int put_crop_set(const Options& options, const std::string& file);
int eval(const Options& options, const std::string& preset, const std::string& settings_file, int parallel);
int sweep(const Options& options, const std::string& design_file, const std::string& output, bool json);
int analyse(const Options& options, const std::string& sweep_file, const std::string& response, bool json);
/// A measured curve (CSV t,S) against the archived curves of jobs (or of a sweep's finished runs):
/// RMSE, maximum deviation, t_0.8 difference per job, and whether it lies inside their envelope.
int compare(const std::string& measured_file, std::vector<std::string> job_ids, const std::string& sweep_file,
            const std::string& archive_dir, double tolerance, bool json);

/// Builds a request document from a job file and flags; problems go to `errors`.
[[nodiscard]] nlohmann::json request_document(const SubmitArgs& args, std::vector<std::string>& errors);

}  // namespace winnow::client
