// SPDX-License-Identifier: MIT
#include "winnow/msg/json_mapping.hpp"

#include "winnow/msg/idl_fields.hpp"  // generated from winnow.idl

#include "winnow/analysis/fit_json.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <type_traits>

namespace winnow::msg {

namespace {

using nlohmann::json;

template <class T>
T* alloc_one() {
  return static_cast<T*>(dds_alloc(sizeof(T)));
}

// The members present in the sample (visit_fields of idl_fields.hpp, generated from the IDL).
template <class S>
json fields_to_json(const S& s) {
  json out = json::object();
  visit_fields(s, [&](const char* name, auto* value) {
    if (value == nullptr) return;
    using V = std::remove_cvref_t<decltype(*value)>;
    if constexpr (std::is_same_v<V, char>) {
      out[name] = std::string(value);
    } else if constexpr (std::is_same_v<V, dds_sequence_double>) {
      out[name] = std::vector<double>(value->_buffer, value->_buffer + value->_length);
    } else {
      out[name] = *value;
    }
  });
  return out;
}

// One JSON value into the member it names (allocated on first use), or a problem.
struct FieldParser {
  const json& value;
  const std::string& name;
  std::vector<FieldProblem>& problems;

  void operator()(char*& member) const {
    if (!value.is_string()) return problems.push_back({name, "expected a string"});
    assign(member, value.get<std::string>());
  }
  void operator()(dds_sequence_double*& member) const {
    if (!value.is_array()) return problems.push_back({name, "expected an array of numbers"});
    for (const auto& x : value) {
      if (!x.is_number()) return problems.push_back({name, "expected an array of numbers"});
    }
    if (member == nullptr) {
      member = alloc_one<dds_sequence_double>();
      *member = dds_sequence_double{};
    }
    auto& seq = *member;
    if (seq._release) dds_free(seq._buffer);
    seq._length = seq._maximum = static_cast<std::uint32_t>(value.size());
    seq._buffer = static_cast<double*>(dds_alloc(sizeof(double) * std::max<std::size_t>(value.size(), 1)));
    seq._release = true;
    for (std::size_t i = 0; i < value.size(); ++i) seq._buffer[i] = value[i].get<double>();
  }
  void operator()(double*& member) const {
    if (!value.is_number()) return problems.push_back({name, "expected a number"});
    if (member == nullptr) member = alloc_one<double>();
    *member = value.get<double>();
  }
  template <class V>
    requires std::is_integral_v<V>
  void operator()(V*& member) const {
    // Integers: reject fractions and values out of the IDL type's range.
    const bool integral = value.is_number_integer() ||
                          (value.is_number_float() && std::floor(value.get<double>()) == value.get<double>());
    if (!integral) return problems.push_back({name, "expected an integer"});
    // The range in exact terms: V's max as a double rounds up (2⁶⁴ − 1 → 2⁶⁴), and converting a
    // double at or past 2⁶³ to int64, or at 2⁶⁴ to uint64, is undefined behaviour (a 1e19 seed
    // did both; issue 10, decode fuzzing). So the bound is 2^digits, exclusive, and a float is
    // converted to V directly.
    const double upper = std::ldexp(1.0, std::numeric_limits<V>::digits);
    const double lower = std::is_signed_v<V> ? -upper : 0.0;
    bool in_range = false;
    if (value.is_number_unsigned()) {
      in_range = value.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<V>::max());
    } else if (value.is_number_integer()) {
      const auto n = value.get<std::int64_t>();
      in_range = std::is_signed_v<V> ? (n >= static_cast<std::int64_t>(std::numeric_limits<V>::min()) &&
                                        n <= static_cast<std::int64_t>(std::numeric_limits<V>::max()))
                                     : n >= 0;
    } else {
      in_range = value.get<double>() >= lower && value.get<double>() < upper;
    }
    if (!in_range) return problems.push_back({name, "integer out of range"});
    if (member == nullptr) member = alloc_one<V>();
    if (value.is_number_unsigned()) {
      *member = static_cast<V>(value.get<std::uint64_t>());
    } else if (value.is_number_integer()) {
      *member = static_cast<V>(value.get<std::int64_t>());
    } else {
      *member = static_cast<V>(value.get<double>());
    }
  }
};

/// A key of an untrusted document for a problem's field: bytes that are not UTF-8 become U+FFFD
/// (the problems are printed and, by `eval` and `sweep`, written as JSON, which must be UTF-8).
std::string key_text(const std::string& key) {
  const std::string quoted = json(key).dump(-1, ' ', false, json::error_handler_t::replace);
  return quoted.substr(1, quoted.size() - 2);
}

template <class S>
void fields_from_json(const json& object, S& s, const std::string& prefix, std::vector<FieldProblem>& problems) {
  if (!object.is_object()) {
    problems.push_back({prefix, "expected an object"});
    return;
  }
  for (const auto& [key, value] : object.items()) {
    const std::string name = prefix + "." + key_text(key);
    bool found = false;
    visit_fields(s, [&](const char* field, auto*& member) {
      if (key != field) return;
      found = true;
      FieldParser{value, name, problems}(member);
    });
    if (!found) problems.push_back({name, "unknown field"});
  }
}

template <class S>
std::vector<std::string> field_names() {
  S sample{};
  std::vector<std::string> names;
  visit_fields(sample, [&](const char* name, auto*) { names.emplace_back(name); });
  return names;
}

// The result's curve summary, for the one fit object (analysis::fit_json). A server before the
// logistic fit was sent (model "") reports none: it is written as a fit that is not there.
analysis::CurveSummary curve_summary(const JobResult& result) {
  analysis::CurveSummary summary;
  summary.t50_raw_s = analysis::defined(result.fit.t50_raw_s);
  summary.t80_raw_s = analysis::defined(result.fit.t80_raw_s);
  summary.t90_raw_s = analysis::defined(result.fit.t90_raw_s);
  summary.weibull = analysis::curve_fit_of(result.fit, analysis::CurveModel::weibull, std::string(text(result.fit.message)));
  if (!text(result.logistic_fit.model).empty()) {
    summary.logistic = analysis::curve_fit_of(result.logistic_fit, analysis::CurveModel::logistic,
                                              std::string(text(result.logistic_fit.message)));
  } else {
    analysis::CurveFit none;
    none.a = none.b = none.a_stderr = none.b_stderr = none.r2 = none.rmse = std::nan("");
    none.message = "not reported by this server";
    summary.logistic = none;
  }
  return summary;
}

std::vector<double> to_vector(const dds_sequence_double& s) {
  return {s._buffer, s._buffer + s._length};
}

}  // namespace

json to_json(const CropProperties& crop) { return fields_to_json(crop); }
json to_json(const ExperimentSettings& settings) { return fields_to_json(settings); }

std::vector<std::string> crop_field_names() { return field_names<CropProperties>(); }
std::vector<std::string> settings_field_names() { return field_names<ExperimentSettings>(); }

json to_json(const JobRequest& request) {
  json out{{"job_id", std::string(text(request.job_id))},
           {"preset", std::string(text(request.preset))},
           {"crop", to_json(request.crop)},
           {"settings", to_json(request.settings)},
           {"priority", request.priority},
           {"owner", std::string(text(request.owner))}};
  if (!text(request.crop_set_id).empty()) out["crop_set_id"] = std::string(text(request.crop_set_id));
  return out;
}

void from_json(const json& object, CropProperties& crop, const std::string& prefix,
               std::vector<FieldProblem>& problems) {
  fields_from_json(object, crop, prefix, problems);
}
void from_json(const json& object, ExperimentSettings& settings, const std::string& prefix,
               std::vector<FieldProblem>& problems) {
  fields_from_json(object, settings, prefix, problems);
}

void from_json(const json& document, JobRequest& request, std::vector<FieldProblem>& problems) {
  if (!document.is_object()) {
    problems.push_back({"(document)", "expected a JSON object"});
    return;
  }
  for (const auto& [key, value] : document.items()) {
    if (key == "crop") {
      from_json(value, request.crop, "crop", problems);
    } else if (key == "settings") {
      from_json(value, request.settings, "settings", problems);
    } else if (key == "job_id" || key == "preset" || key == "crop_set_id" || key == "owner") {
      if (!value.is_string()) {
        problems.push_back({key, "expected a string"});
        continue;
      }
      const auto s = value.get<std::string>();
      if (key == "job_id") assign(request.job_id, s);
      if (key == "preset") assign(request.preset, s);
      if (key == "crop_set_id") assign(request.crop_set_id, s);
      if (key == "owner") assign(request.owner, s);
    } else if (key == "priority") {
      if (!value.is_number_integer()) {
        problems.push_back({key, "expected an integer"});
        continue;
      }
      request.priority = static_cast<std::int32_t>(value.get<std::int64_t>());
    } else {
      problems.push_back({key_text(key), "unknown field (expected preset, crop, settings, job_id, crop_set_id, priority, owner)"});
    }
  }
}

json to_json(const JobResult& result, bool with_curve) {
  json fit = analysis::fit_json(curve_summary(result));
  json out{{"job_id", std::string(text(result.job_id))},
           {"state", std::string(to_string(result.state))},
           {"reason", std::string(text(result.reason))},
           {"server_id", std::string(text(result.server_id))},
           {"archive_path", std::string(text(result.archive_path))},
           {"fit", std::move(fit)},
           {"released_grain_mass_kg", result.released_grain_mass_kg},
           {"straw_mass_kg", result.straw_mass_kg},
           {"grain_count", result.grain_count},
           {"straw_count", result.straw_count},
           {"straw_passed_mass_kg", result.straw_passed_mass_kg},
           {"straw_passed_count", result.straw_passed_count},
           {"straw_passed_end_on", result.straw_passed_end_on},
           {"straw_passed_tilted", result.straw_passed_tilted},
           {"straw_end_on_max_tilt_rad", result.straw_end_on_max_tilt_rad},
           {"steps", result.steps},
           {"dt_s", result.dt_s},
           {"wall_s", result.wall_s},
           {"reached_stop_fraction", result.reached_stop_fraction},
           {"points", result.t_s._length}};
  if (with_curve) {
    out["curve"] = {{"t_s", to_vector(result.t_s)}, {"S", to_vector(result.fraction)}};
  }
  return out;
}

json to_json(const JobStatus& status) {
  return json{{"job_id", std::string(text(status.job_id))},
              {"state", std::string(to_string(status.state))},
              {"reason", std::string(text(status.reason))},
              {"phase", std::string(text(status.phase))},
              {"progress", status.progress},
              {"simulated_s", status.simulated_s},
              {"wall_s", status.wall_s},
              {"eta_s", status.eta_s},
              {"S", status.separated_fraction},
              {"steps", status.steps},
              {"server_id", std::string(text(status.server_id))},
              {"attempt", status.attempt},
              {"updated_unix_ns", status.updated_unix_ns},
              {"owner", std::string(text(status.owner))}};
}

}  // namespace winnow::msg
