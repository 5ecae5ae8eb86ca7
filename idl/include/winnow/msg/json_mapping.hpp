// SPDX-License-Identifier: MIT
#pragma once
// JSON ↔ IDL for crop properties, experiment settings and job requests. The JSON field names are
// the IDL member names, which are the C++ member names of experiment::CropParameters and
// ExperimentSettings, so an experiment file ({"preset", "crop", "settings"}) is a job file.
// Parsing checks names and types only (unknown field, wrong type); ranges are the server's job
// (experiment::validate()). Absent JSON fields stay absent (@optional) in the sample.

#include "winnow/msg/topics.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace winnow::msg {

/// One problem in a JSON document: the dotted field and what is wrong.
struct FieldProblem {
  std::string field;
  std::string problem;
  [[nodiscard]] std::string message() const { return field + ": " + problem; }
};

/// Only the fields present in the sample.
[[nodiscard]] nlohmann::json to_json(const CropProperties& crop);
[[nodiscard]] nlohmann::json to_json(const ExperimentSettings& settings);
/// {"job_id", "preset", "crop_set_id", "crop", "settings", "priority", "owner"}.
[[nodiscard]] nlohmann::json to_json(const JobRequest& request);

/// Fills `crop` (a zeroed or dds-allocated sample) from a JSON object; problems are appended.
void from_json(const nlohmann::json& object, CropProperties& crop, const std::string& prefix,
               std::vector<FieldProblem>& problems);
void from_json(const nlohmann::json& object, ExperimentSettings& settings, const std::string& prefix,
               std::vector<FieldProblem>& problems);
/// The members of CropProperties and ExperimentSettings in winnow.idl's order: the JSON names.
[[nodiscard]] std::vector<std::string> crop_field_names();
[[nodiscard]] std::vector<std::string> settings_field_names();

/// A job file: an experiment file plus the optional "job_id", "crop_set_id", "priority", "owner".
void from_json(const nlohmann::json& document, JobRequest& request, std::vector<FieldProblem>& problems);

/// The fit and curve of a result as JSON (the client's `result --json`, `eval` lines); "fit" is the
/// fit object of every output (analysis/fit_json.hpp).
[[nodiscard]] nlohmann::json to_json(const JobResult& result, bool with_curve);
[[nodiscard]] nlohmann::json to_json(const JobStatus& status);

}  // namespace winnow::msg
