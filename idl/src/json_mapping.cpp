// SPDX-License-Identifier: MIT
#include "winnow/msg/json_mapping.hpp"

#include <cmath>
#include <limits>
#include <span>
#include <variant>

namespace winnow::msg {

namespace {

using nlohmann::json;

// One @optional member of an IDL struct S, by kind. The tables below are the single list of
// field names on the client side; the server maps the same JSON onto the C++ structs.
template <class S>
struct Field {
  const char* name;
  std::variant<double* S::*, std::int32_t* S::*, std::uint64_t* S::*, char* S::*,
               dds_sequence_double* S::*>
      member;
};

#define F(S, name) Field<S>{#name, &S::name}
const std::array crop_fields{
    F(CropProperties, straw_length_m), F(CropProperties, straw_radius_m),
    F(CropProperties, straw_wall_m), F(CropProperties, straw_bending_modulus_pa),
    F(CropProperties, straw_tensile_modulus_pa), F(CropProperties, straw_shear_modulus_pa),
    F(CropProperties, straw_unit_mass_kg_per_m), F(CropProperties, straw_damping_ratio),
    F(CropProperties, straw_segments), F(CropProperties, grain_radius_m),
    F(CropProperties, grain_mass_kg), F(CropProperties, grain_radius_spread),
    F(CropProperties, grain_radius_spread_m), F(CropProperties, grain_youngs_modulus_pa),
    F(CropProperties, straw_youngs_modulus_pa), F(CropProperties, steel_youngs_modulus_pa),
    F(CropProperties, grain_grain_friction), F(CropProperties, grain_straw_friction),
    F(CropProperties, grain_steel_friction), F(CropProperties, straw_straw_friction),
    F(CropProperties, straw_steel_friction), F(CropProperties, grain_grain_restitution),
    F(CropProperties, grain_straw_restitution), F(CropProperties, grain_steel_restitution),
    F(CropProperties, straw_straw_restitution), F(CropProperties, straw_steel_restitution),
    F(CropProperties, grain_rolling_friction),
};
const std::array settings_fields{
    F(ExperimentSettings, box_length_x_m), F(ExperimentSettings, box_length_y_m),
    F(ExperimentSettings, box_height_m), F(ExperimentSettings, lateral),
    F(ExperimentSettings, aperture_m), F(ExperimentSettings, bar_width_m),
    F(ExperimentSettings, amplitude_m), F(ExperimentSettings, frequency_hz),
    F(ExperimentSettings, straw_area_density_kg_per_m2),
    F(ExperimentSettings, grain_area_density_kg_per_m2), F(ExperimentSettings, settle_s),
    F(ExperimentSettings, agitation_s), F(ExperimentSettings, duration_s),
    F(ExperimentSettings, stop_fraction), F(ExperimentSettings, sample_interval_s),
    F(ExperimentSettings, snapshot_times_s), F(ExperimentSettings, normal_model),
    F(ExperimentSettings, dt_s), F(ExperimentSettings, seed), F(ExperimentSettings, threads),
};
#undef F

template <class S, std::size_t N>
json fields_to_json(const S& s, const std::array<Field<S>, N>& fields) {
  json out = json::object();
  for (const auto& field : fields) {
    std::visit(
        [&](auto member) {
          const auto* value = s.*member;
          if (value == nullptr) return;
          using V = std::remove_cvref_t<decltype(*value)>;
          if constexpr (std::is_same_v<V, char>) {
            out[field.name] = std::string(value);
          } else if constexpr (std::is_same_v<V, dds_sequence_double>) {
            out[field.name] = std::vector<double>(value->_buffer, value->_buffer + value->_length);
          } else {
            out[field.name] = *value;
          }
        },
        field.member);
  }
  return out;
}

template <class T>
T* alloc_one() {
  return static_cast<T*>(dds_alloc(sizeof(T)));
}

template <class S, std::size_t N>
void fields_from_json(const json& object, S& s, const std::array<Field<S>, N>& fields,
                      const std::string& prefix, std::vector<FieldProblem>& problems) {
  if (!object.is_object()) {
    problems.push_back({prefix, "expected an object"});
    return;
  }
  for (const auto& [key, value] : object.items()) {
    const std::string name = prefix + "." + key;
    const Field<S>* found = nullptr;
    for (const auto& field : fields) {
      if (key == field.name) found = &field;
    }
    if (found == nullptr) {
      problems.push_back({name, "unknown field"});
      continue;
    }
    std::visit(
        [&](auto member) {
          using P = std::remove_cvref_t<decltype(s.*member)>;
          using V = std::remove_pointer_t<P>;
          if constexpr (std::is_same_v<V, char>) {
            if (!value.is_string()) return problems.push_back({name, "expected a string"});
            assign(s.*member, value.template get<std::string>());
          } else if constexpr (std::is_same_v<V, dds_sequence_double>) {
            if (!value.is_array()) return problems.push_back({name, "expected an array of numbers"});
            for (const auto& x : value) {
              if (!x.is_number()) return problems.push_back({name, "expected an array of numbers"});
            }
            if (s.*member == nullptr) {
              s.*member = alloc_one<dds_sequence_double>();
              *(s.*member) = dds_sequence_double{};
            }
            auto& seq = *(s.*member);
            if (seq._release) dds_free(seq._buffer);
            seq._length = seq._maximum = static_cast<std::uint32_t>(value.size());
            seq._buffer = static_cast<double*>(dds_alloc(sizeof(double) * std::max<std::size_t>(value.size(), 1)));
            seq._release = true;
            for (std::size_t i = 0; i < value.size(); ++i) seq._buffer[i] = value[i].template get<double>();
          } else if constexpr (std::is_same_v<V, double>) {
            if (!value.is_number()) return problems.push_back({name, "expected a number"});
            if (s.*member == nullptr) s.*member = alloc_one<double>();
            *(s.*member) = value.template get<double>();
          } else {
            // Integers: reject fractions and values out of the IDL type's range.
            const bool integral = value.is_number_integer() ||
                                  (value.is_number_float() && std::floor(value.template get<double>()) == value.template get<double>());
            if (!integral) return problems.push_back({name, "expected an integer"});
            const double x = value.template get<double>();
            if (x < static_cast<double>(std::numeric_limits<V>::min()) ||
                x > static_cast<double>(std::numeric_limits<V>::max())) {
              return problems.push_back({name, "integer out of range"});
            }
            if (s.*member == nullptr) s.*member = alloc_one<V>();
            *(s.*member) = value.is_number_unsigned() ? static_cast<V>(value.template get<std::uint64_t>())
                                                      : static_cast<V>(value.template get<std::int64_t>());
          }
        },
        found->member);
  }
}

json optional_number(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

std::vector<double> to_vector(const dds_sequence_double& s) {
  return {s._buffer, s._buffer + s._length};
}

}  // namespace

json to_json(const CropProperties& crop) { return fields_to_json(crop, crop_fields); }
json to_json(const ExperimentSettings& settings) { return fields_to_json(settings, settings_fields); }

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
  fields_from_json(object, crop, crop_fields, prefix, problems);
}
void from_json(const json& object, ExperimentSettings& settings, const std::string& prefix,
               std::vector<FieldProblem>& problems) {
  fields_from_json(object, settings, settings_fields, prefix, problems);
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
      problems.push_back({key, "unknown field (expected preset, crop, settings, job_id, crop_set_id, priority, owner)"});
    }
  }
}

json to_json(const JobResult& result, bool with_curve) {
  const auto& fit = result.fit;
  json out{{"job_id", std::string(text(result.job_id))},
           {"state", std::string(to_string(result.state))},
           {"reason", std::string(text(result.reason))},
           {"server_id", std::string(text(result.server_id))},
           {"archive_path", std::string(text(result.archive_path))},
           {"fit",
            {{"model", std::string(text(fit.model))},
             {"a", fit.a},
             {"b", fit.b},
             {"a_stderr", fit.a_stderr},
             {"b_stderr", fit.b_stderr},
             {"r2", fit.r2},
             {"rmse", fit.rmse},
             {"t50_fit_s", optional_number(fit.t50_fit_s)},
             {"t80_fit_s", optional_number(fit.t80_fit_s)},
             {"t90_fit_s", optional_number(fit.t90_fit_s)},
             {"t80_raw_s", optional_number(fit.t80_raw_s)},
             {"converged", fit.converged},
             {"message", std::string(text(fit.message))}}},
           {"released_grain_mass_kg", result.released_grain_mass_kg},
           {"straw_mass_kg", result.straw_mass_kg},
           {"grain_count", result.grain_count},
           {"straw_count", result.straw_count},
           {"straw_passed_mass_kg", result.straw_passed_mass_kg},
           {"steps", result.steps},
           {"dt_s", result.dt_s},
           {"wall_s", result.wall_s},
           {"reached_stop_fraction", result.reached_stop_fraction},
           {"points", result.t_s._length}};
  if (with_curve) {
    out["curve"] = {{"t_s", to_vector(result.t_s)}, {"fraction", to_vector(result.fraction)}};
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
              {"separated_fraction", status.separated_fraction},
              {"steps", status.steps},
              {"server_id", std::string(text(status.server_id))},
              {"attempt", status.attempt},
              {"updated_unix_ns", status.updated_unix_ns}};
}

}  // namespace winnow::msg
