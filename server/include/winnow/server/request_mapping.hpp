// SPDX-License-Identifier: MIT
#pragma once
// A job request (in its JSON form, winnow::msg::to_json of the IDL sample) → a validated
// experiment::ExperimentConfig. Resolution order, each layer over the one before:
//   preset (request.preset, else the named crop set's preset) → the named crop set → the inline
//   crop and settings fields.
// A request that names no preset, and whose crop set names none either, must give every field
// (as winnow-run reads a file without a preset): no job silently runs on the default preset.
// Every problem names its field. The server's own limits (simulated time, body count) are
// checked here too, so an absurd request never reaches the engine.

#include "winnow/experiment/experiment.hpp"
#include "winnow/server/server_config.hpp"

#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace winnow::server {

struct Resolution {
  /// The checked config (experiment::validate()) within the server's limits; empty when errors.
  std::optional<experiment::ValidExperiment> experiment;
  std::vector<std::string> errors;  ///< empty = valid
  std::string preset;               ///< the preset under the job ("" = every field given)
  std::string preset_from;          ///< "" (the request named it) or the crop set it came from
};

/// What a job will simulate: its bodies and its step count (an upper bound: the settling may end
/// before settle_s), for the server's limits and the estimate told on acceptance.
struct JobPlan {
  std::size_t kernels = 0, straws = 0, segments = 0;
  double simulated_s = 0.0;  ///< the taps (tapped fill), settle_s, agitation_s and duration_s
  double dt_s = 0.0;
  double steps = 0.0;
  /// The elements each step moves (kernels and straw segments): the work of one step.
  [[nodiscard]] double elements() const { return static_cast<double>(kernels + segments); }
};
[[nodiscard]] JobPlan job_plan(const experiment::ValidExperiment& experiment);

/// `crop_sets`: set id → {"preset": …, "crop": {…}} as received on CropParameterSet.
[[nodiscard]] Resolution resolve_request(const nlohmann::json& request,
                                         const std::map<std::string, nlohmann::json>& crop_sets,
                                         const ServerConfig& limits);

/// The engine thread count of a job: the request's (if any), capped by the server's.
[[nodiscard]] int job_threads(const nlohmann::json& request, const ServerConfig& limits);

}  // namespace winnow::server
