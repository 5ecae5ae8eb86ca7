// SPDX-License-Identifier: MIT
#pragma once
// A job request (in its JSON form, winnow::msg::to_json of the IDL sample) → a validated
// experiment::ExperimentConfig. Resolution order, each layer over the one before:
//   preset (request.preset, or "default") → the named crop set (its own preset under it) →
//   the inline crop and settings fields.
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
};

/// `crop_sets`: set id → {"preset": …, "crop": {…}} as received on CropParameterSet.
[[nodiscard]] Resolution resolve_request(const nlohmann::json& request,
                                         const std::map<std::string, nlohmann::json>& crop_sets,
                                         const ServerConfig& limits);

/// The engine thread count of a job: the request's (if any), capped by the server's.
[[nodiscard]] int job_threads(const nlohmann::json& request, const ServerConfig& limits);

}  // namespace winnow::server
