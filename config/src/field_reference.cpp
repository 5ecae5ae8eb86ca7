// SPDX-License-Identifier: MIT
#include "winnow/config/field_reference.hpp"

#include "winnow/config/experiment_json.hpp"
#include "winnow/experiment/fields.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <type_traits>

namespace winnow::config {
namespace {

using nlohmann::json;
constexpr double inf = std::numeric_limits<double>::infinity();

// The ranges are validate()'s (experiment/src/validation.cpp); field_reference_test.cpp checks
// each bound against it.
FieldDoc positive(std::string_view section, std::string_view name, std::string_view meaning, std::string_view rule = {}) {
  return {section, name, meaning, 0.0, true, inf, false, rule};
}
FieldDoc non_negative(std::string_view section, std::string_view name, std::string_view meaning,
                      std::string_view rule = {}) {
  return {section, name, meaning, 0.0, false, inf, false, rule};
}
FieldDoc between(std::string_view section, std::string_view name, std::string_view meaning, double low, bool low_open,
                 double high, bool high_open, std::string_view rule = {}) {
  return {section, name, meaning, low, low_open, high, high_open, rule};
}
FieldDoc one_of(std::string_view section, std::string_view name, std::string_view meaning,
                std::vector<std::string_view> values, std::string_view rule = {}) {
  FieldDoc d{section, name, meaning};
  d.rule = rule;
  d.values = std::move(values);
  return d;
}
FieldDoc friction(std::string_view name, std::string_view pair) {
  return between("crop", name, pair, 0.0, false, 10.0, false);
}
FieldDoc restitution(std::string_view name, std::string_view pair) {
  return between("crop", name, pair, experiment::min_restitution, false, 1.0, false);
}

std::vector<FieldDoc> make_docs() {
  return {
      positive("crop", "straw_length_m", "straw length L", "< the box's smaller side minus a straw diameter"),
      positive("crop", "straw_radius_m", "outer radius R of the straw tube"),
      positive("crop", "straw_wall_m", "wall thickness e of the tube (sets I_b and A with R)", "≤ crop.straw_radius_m"),
      positive("crop", "straw_bending_modulus_pa", "bending modulus E_b: bending stiffness E_b I_b per joint"),
      positive("crop", "straw_tensile_modulus_pa", "axial modulus E_e (softened: it bounds the time step only)"),
      between("crop", "straw_shear_modulus_pa", "shear modulus G of torsion (0 = no torsion)", 0.0, false,
              experiment::max_shear_modulus_pa, false),
      positive("crop", "straw_unit_mass_kg_per_m", "straw mass per length"),
      between("crop", "straw_damping_ratio", "damping ratio of the straw's axial, bending and torsion springs", 0.0, false,
              1.0, false),
      between("crop", "straw_segments", "segments (capsules) per straw", 1, false, 64, false),
      positive("crop", "grain_radius_m", "kernel radius (the mean with a spread)",
               "a grain layer of at most 1e7 lattice sites a level (≥ 0.04 mm in a 0.3 m box; the error says it)"),
      positive("crop", "grain_mass_kg", "kernel mass"),
      one_of("crop", "grain_radius_spread", "distribution of kernel radii about grain_radius_m", {"none", "uniform", "normal"}),
      non_negative("crop", "grain_radius_spread_m", "half-width (uniform) or standard deviation (normal) of the radii",
                   "< crop.grain_radius_m (uniform) or its third (normal): every radius positive"),
      positive("crop", "grain_youngs_modulus_pa", "contact Young's modulus of the kernels"),
      positive("crop", "straw_youngs_modulus_pa", "contact Young's modulus of the straw"),
      positive("crop", "steel_youngs_modulus_pa", "contact Young's modulus of the box and grating"),
      friction("grain_grain_friction", "sliding friction coefficient, kernel on kernel"),
      friction("grain_straw_friction", "sliding friction coefficient, kernel on straw"),
      friction("grain_steel_friction", "sliding friction coefficient, kernel on steel"),
      friction("straw_straw_friction", "sliding friction coefficient, straw on straw"),
      friction("straw_steel_friction", "sliding friction coefficient, straw on steel"),
      restitution("grain_grain_restitution", "coefficient of restitution, kernel on kernel"),
      restitution("grain_straw_restitution", "coefficient of restitution, kernel on straw"),
      restitution("grain_steel_restitution", "coefficient of restitution, kernel on steel"),
      restitution("straw_straw_restitution", "coefficient of restitution, straw on straw"),
      restitution("straw_steel_restitution", "coefficient of restitution, straw on steel"),
      friction("grain_rolling_friction", "rolling friction coefficient of the kernels (elastic-plastic spring-dashpot)"),

      positive("settings", "box_length_x_m", "box length along x",
               "with periodic sides a whole number of bar pitches (aperture_m + bar_width_m), over twice the straw length"),
      positive("settings", "box_length_y_m", "box length along y", "as box_length_x_m"),
      positive("settings", "box_height_m", "box height", "≥ the straw fill as laid plus the grain layer"),
      one_of("settings", "lateral", "side boundaries: walls, or periodic sides (an endless bed)", {"walls", "periodic"}),
      positive("settings", "aperture_m", "clear width of one square opening of the grating"),
      positive("settings", "bar_width_m", "width (and height) of a grating bar: a square bar's side, a round bar's diameter"),
      one_of("settings", "bar_shape", "cross-section of the grating's bars (top or crest at z = 0)", {"square", "round"}),
      non_negative("settings", "amplitude_m", "amplitude A of the box's vertical oscillation z = A sin(2π f t)"),
      positive("settings", "frequency_hz", "frequency f of the box's oscillation"),
      positive("settings", "straw_area_density_kg_per_m2", "straw mass per box floor area (sets the straw count)",
               "at least one straw, at most 2 000 000 bodies"),
      positive("settings", "grain_area_density_kg_per_m2", "grain mass per box floor area (sets the kernel count)",
               "at least one kernel"),
      non_negative("settings", "settle_s", "the settling's cap: the bed settles, box still, until at rest or this long"),
      positive("settings", "settle_kinetic_energy_per_body_j", "kinetic energy per body below which the bed is at rest"),
      non_negative("settings", "agitation_s", "the box oscillates this long before the grain is released (ramp included)"),
      non_negative("settings", "agitation_ramp_periods",
                   "amplitude ramp at the start of agitation, in periods of the motion (0 = none)",
                   "0 or ≥ 0.5, and ≤ agitation_s · frequency_hz"),
      positive("settings", "duration_s", "simulated time after the grain's release"),
      between("settings", "stop_fraction", "the run ends early once this fraction of the grain has separated", 0.0, true,
              1.0, false),
      positive("settings", "sample_interval_s", "interval of the separation curve's samples", "≥ duration_s / 1e6"),
      non_negative("settings", "snapshot_times_s", "times after release at which the bodies are stored (each)",
                   "each ≤ duration_s; the server limits their count and size"),
      one_of("settings", "normal_model", "normal contact law", {"hertz", "linear"}),
      non_negative("settings", "dt_s", "time step (0 = choose: the safety factor times the critical step)",
                   "≤ the stable step for this crop set (the error says it); the step run ≥ 1e-12 s"),
      {"settings", "seed", "random seed of the fill and the kernel radii", 0.0, false, 18446744073709551615.0, false},
      between("settings", "threads", "threads of this run", 1, false, 256, false),
      one_of("settings", "damping_model", "dissipation: contact restitution, or local non-viscous damping",
             {"restitution", "local"}),
      between("settings", "local_damping_coefficient", "local damping coefficient (damping_model \"local\")", 0.0, false,
              1.0, true, "0 with damping_model \"restitution\""),
      one_of("settings", "fill_method", "how the straw fill is made: laid in layers, or laid and tapped", {"layers", "tapped"}),
  };
}

// The JSON type of each field, read off the member's C++ type by the field list.
struct TypeOf {
  std::map<std::string, std::string>& out;
  template <class T>
  void operator()(const char* name, const T&) {
    if constexpr (std::is_enum_v<T>) {
      out[name] = "string";
    } else if constexpr (std::is_same_v<T, double>) {
      out[name] = "number";
    } else if constexpr (std::is_integral_v<T>) {
      out[name] = "integer";
    } else {
      out[name] = "array";  // std::vector<double>
    }
  }
};

std::map<std::string, std::string> types_of(std::string_view section) {
  std::map<std::string, std::string> types;
  experiment::ExperimentConfig config;
  if (section == "crop") {
    experiment::visit_fields(config.crop, TypeOf{types});
  } else {
    experiment::visit_fields(config.settings, TypeOf{types});
  }
  return types;
}

std::string number(double v) {
  if (v == 18446744073709551615.0) return "2^64 − 1";
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string default_text(const json& v) {
  if (v.is_array()) {
    if (v.empty()) return "[]";
    return v.dump();
  }
  if (v.is_string()) return "\"" + v.get<std::string>() + "\"";
  if (v.is_number_float()) return number(v.get<double>());
  return v.dump();
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

const std::vector<FieldDoc>& field_docs() {
  static const std::vector<FieldDoc> docs = make_docs();
  return docs;
}

std::string unit_of(std::string_view name) {
  static const std::pair<std::string_view, std::string_view> suffixes[] = {
      {"_kg_per_m2", "kg/m²"}, {"_kg_per_m", "kg/m"}, {"_pa", "Pa"}, {"_kg", "kg"}, {"_hz", "Hz"},
      {"_j", "J"},             {"_rad", "rad"},       {"_s", "s"},   {"_m", "m"}};
  for (const auto& [suffix, unit] : suffixes) {
    if (name.size() > suffix.size() && name.ends_with(suffix)) return std::string(unit);
  }
  if (name == "straw_segments" || name == "seed" || name == "threads") return "";
  for (const FieldDoc& d : field_docs()) {
    if (d.name == name && !d.values.empty()) return "";
  }
  return "1";
}

std::string allowed_text(const FieldDoc& d) {
  std::string text;
  if (!d.values.empty()) {
    text = "one of";
    for (std::size_t i = 0; i < d.values.size(); ++i) text += std::string(i ? ", " : " ") + "\"" + std::string(d.values[i]) + "\"";
  } else if (std::isinf(d.maximum)) {
    text = std::string(d.minimum_exclusive ? "> " : "≥ ") + number(d.minimum);
  } else {
    text = std::string(d.minimum_exclusive ? "in (" : "in [") + number(d.minimum) + ", " + number(d.maximum) +
           (d.maximum_exclusive ? ")" : "]");
  }
  if (!d.rule.empty()) text += "; " + std::string(d.rule);
  return text;
}

std::string field_reference_markdown() {
  const std::vector<std::string> presets = experiment::preset_names();
  std::map<std::string, json> defaults;
  for (const std::string& p : presets) defaults[p] = to_json(*experiment::preset(p));
  std::ostringstream md;
  md << "# Experiment fields\n\n"
        "Generated by `winnow-run --field-reference` from the field list (`experiment/fields.hpp`) and the\n"
        "ranges of `config/src/field_reference.cpp`; `tests/config/field_reference_test.cpp` keeps this file,\n"
        "the ranges and `experiment::validate()` in step. A job document or experiment file is\n"
        "`{\"preset\"?, \"crop\": {…}, \"settings\": {…}}`; with a preset, an absent field takes the preset's value.\n"
        "Editors can check a file against `docs/experiment.schema.json` (`winnow-run --json-schema`).\n"
        "Presets: ";
  for (std::size_t i = 0; i < presets.size(); ++i) md << (i ? ", " : "") << "`" << presets[i] << "`";
  md << ".\n";
  for (const std::string_view section : {std::string_view("crop"), std::string_view("settings")}) {
    const auto types = types_of(section);
    md << "\n## " << section << "\n\n| field | unit | type |";
    for (const std::string& p : presets) md << " " << p << " |";
    md << " allowed | meaning |\n|---|---|---|";
    for (std::size_t i = 0; i < presets.size(); ++i) md << "---|";
    md << "---|---|\n";
    for (const FieldDoc& d : field_docs()) {
      if (d.section != section) continue;
      const std::string name(d.name);
      const std::string unit = unit_of(d.name);
      md << "| `" << name << "` | " << (unit.empty() ? "–" : unit) << " | " << types.at(name) << " |";
      for (const std::string& p : presets) md << " " << default_text(defaults[p][std::string(section)][name]) << " |";
      md << " " << allowed_text(d) << " | " << d.meaning << " |\n";
    }
  }
  return md.str();
}

json experiment_schema() {
  json schema{{"$schema", "https://json-schema.org/draft/2020-12/schema"},
              {"$id", "https://github.com/winnow/winnow/docs/experiment.schema.json"},
              {"title", "winnow experiment file or job document"},
              {"description", "{\"preset\"?, \"crop\", \"settings\"}: with a preset an absent field takes its value "
                              "(docs/fields.md; generated by winnow-run --json-schema)"},
              {"type", "object"},
              {"additionalProperties", false}};
  json presets = json::array();
  for (const std::string& p : experiment::preset_names()) presets.push_back(p);
  schema["properties"]["preset"] = {{"type", "string"}, {"enum", presets}};
  for (const std::string_view section : {std::string_view("crop"), std::string_view("settings")}) {
    const auto types = types_of(section);
    json properties = json::object();
    for (const FieldDoc& d : field_docs()) {
      if (d.section != section) continue;
      const std::string name(d.name);
      json p{{"description", std::string(d.meaning) + (unit_of(d.name).empty() ? "" : " [" + unit_of(d.name) + "]") +
                                 "; allowed: " + allowed_text(d)}};
      json bounds = json::object();
      if (std::isfinite(d.minimum)) bounds[d.minimum_exclusive ? "exclusiveMinimum" : "minimum"] = d.minimum;
      if (std::isfinite(d.maximum)) bounds[d.maximum_exclusive ? "exclusiveMaximum" : "maximum"] = d.maximum;
      const std::string& type = types.at(name);
      if (type == "string") {
        p["type"] = "string";
        p["enum"] = json::array();
        for (auto v : d.values) p["enum"].push_back(std::string(v));
      } else if (type == "array") {
        p["type"] = "array";
        p["items"] = json{{"type", "number"}};
        p["items"].update(bounds);
      } else {
        p["type"] = type;
        if (name == "seed") bounds.erase("maximum");  // 2^64 − 1 is no exact double; "integer ≥ 0" says it
        p.update(bounds);
      }
      properties[name] = p;
    }
    schema["properties"][std::string(section)] = {
        {"type", "object"}, {"additionalProperties", false}, {"properties", properties}};
  }
  return schema;
}

std::optional<std::string> nearest_field_name(std::string_view section, std::string_view name) {
  std::optional<std::string> best;
  std::size_t best_distance = name.size() / 3 + 1;  // more than a third apart: not a misspelling
  for (const FieldDoc& d : field_docs()) {
    if (d.section != section) continue;
    const std::size_t distance = edit_distance(name, d.name);
    if (distance < best_distance) {
      best_distance = distance;
      best = std::string(d.name);
    }
  }
  return best;
}

}  // namespace winnow::config
