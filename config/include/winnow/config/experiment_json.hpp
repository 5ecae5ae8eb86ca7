// SPDX-License-Identifier: MIT
#pragma once
// The JSON edge of the experiment configuration. An experiment file reads
//   {"preset": "small",                 (optional)
//    "crop":     {<CropParameters fields by name>},
//    "settings": {<ExperimentSettings fields by name>}}
// Enums are strings ("walls"/"periodic", "hertz"/"linear", "none"/"uniform"/"normal").
// With a preset, absent fields take the preset's values; without one, every field is required.
// Unknown fields are errors (they are usually typos). Parsing checks types; experiment::validate()
// then checks ranges. Either way every problem is reported, each naming its field.

#include "winnow/experiment/experiment.hpp"

#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace winnow::config {

/// All problems found in one JSON document (type errors, missing and unknown fields, ranges).
class ConfigErrors : public std::runtime_error {
 public:
  explicit ConfigErrors(std::vector<engine::ConfigError> errors);
  [[nodiscard]] const std::vector<engine::ConfigError>& errors() const { return m_errors; }

 private:
  std::vector<engine::ConfigError> m_errors;
};

/// Parses and validates an experiment (experiment::validate()). Throws ConfigErrors listing every
/// problem.
[[nodiscard]] experiment::ValidExperiment experiment_from_json(const nlohmann::json& document);

/// Parses only the crop set (an object of CropParameters fields, optionally with "preset"),
/// without range checks. `prefix` names the fields in errors (e.g. "crop").
[[nodiscard]] experiment::CropParameters crop_from_json(const nlohmann::json& object,
                                                        const experiment::CropParameters* base,
                                                        const std::string& prefix,
                                                        std::vector<engine::ConfigError>& errors);
[[nodiscard]] experiment::ExperimentSettings settings_from_json(const nlohmann::json& object,
                                                                const experiment::ExperimentSettings* base,
                                                                const std::string& prefix,
                                                                std::vector<engine::ConfigError>& errors);

[[nodiscard]] nlohmann::json to_json(const experiment::CropParameters& crop);
[[nodiscard]] nlohmann::json to_json(const experiment::ExperimentSettings& settings);
/// The full, strict form: {"crop": …, "settings": …} with every field.
[[nodiscard]] nlohmann::json to_json(const experiment::ExperimentConfig& config);

}  // namespace winnow::config
