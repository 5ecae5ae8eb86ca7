// SPDX-License-Identifier: MIT
#include "winnow/config/experiment_json.hpp"

#include "winnow/config/field_reference.hpp"
#include "winnow/config/untrusted_text.hpp"
#include "winnow/experiment/fields.hpp"

#include <cmath>
#include <set>

namespace winnow::config {
namespace {

using engine::ConfigError;
using nlohmann::json;

constexpr std::size_t max_length = 80;

// The JSON text of `value`, written only as far as a message shows it: at most max_length bytes
// and 8 levels deep ("…" for what is left out). json::dump() recurses once per level and writes
// everything, so a value nested 200 000 deep (a 400 kB file) overflowed the stack, and a
// 10⁶-element array was written whole to show 80 bytes of it (issue 10, decode fuzzing).
void write_bounded(const json& value, std::string& out, int depth) {
  if (out.size() > max_length) return;
  if (!value.is_structured()) {
    // A string that is not UTF-8 is written with U+FFFD in place of its bad bytes (dump() would throw).
    out += value.dump(-1, ' ', false, json::error_handler_t::replace);
    return;
  }
  const bool object = value.is_object();
  out += object ? '{' : '[';
  if (depth >= 8 && !value.empty()) {
    out += "…";
  } else {
    bool first = true;
    for (auto it = value.begin(); it != value.end() && out.size() <= max_length; ++it) {
      if (!first) out += ',';
      first = false;
      if (object) out += json(it.key()).dump(-1, ' ', false, json::error_handler_t::replace) + ':';
      write_bounded(*it, out, depth + 1);
    }
  }
  out += object ? '}' : ']';
}

std::string describe(const json& value) {
  // The text is cut at a character boundary: a 10 MB string must not become a 10 MB message, nor
  // a message that is no longer UTF-8.
  std::string text;
  write_bounded(value, text, 0);
  const std::string_view head = utf8_prefix(text, max_length);
  if (head.size() == text.size()) return text;
  std::string out(head);
  out += "…";
  return out;
}

// Reads one field into `member`, appending an error on a wrong type. Integers must be integral.
struct FieldReader {
  const json& object;
  const std::string& prefix;
  std::string_view section;  // "crop" or "settings": where a misspelt name's neighbours are
  bool strict;  // no base: every field required
  std::vector<ConfigError>& errors;
  std::set<std::string> seen{};

  template <class T>
  void operator()(const char* name, T& member) {
    seen.insert(name);
    const std::string field = prefix + "." + name;
    auto it = object.find(name);
    if (it == object.end()) {
      if (strict) errors.push_back({field, "(missing)", "a value (or a \"preset\" to take defaults from)"});
      return;
    }
    read(field, *it, member);
  }

  void read(const std::string& field, const json& v, double& out) {
    if (!v.is_number()) return errors.push_back({field, describe(v), "a number"});
    out = v.get<double>();
  }
  void read(const std::string& field, const json& v, int& out) {
    if (!v.is_number_integer()) return errors.push_back({field, describe(v), "an integer"});
    // An unsigned past INT64_MAX read as long long wraps to a negative (2⁶⁴ − 1 became −1).
    if (v.is_number_unsigned() && v.get<std::uint64_t>() > INT32_MAX) {
      return errors.push_back({field, describe(v), "a 32-bit integer"});
    }
    const auto value = v.get<long long>();
    if (value < INT32_MIN || value > INT32_MAX) return errors.push_back({field, describe(v), "a 32-bit integer"});
    out = static_cast<int>(value);
  }
  void read(const std::string& field, const json& v, std::uint64_t& out) {
    if (!v.is_number_unsigned()) return errors.push_back({field, describe(v), "a non-negative integer"});
    out = v.get<std::uint64_t>();
  }
  void read(const std::string& field, const json& v, std::vector<double>& out) {
    if (!v.is_array()) return errors.push_back({field, describe(v), "an array of numbers"});
    std::vector<double> values;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) return errors.push_back({field + "[" + std::to_string(i) + "]", describe(v[i]), "a number"});
      values.push_back(v[i].get<double>());
    }
    out = std::move(values);
  }
  template <class Enum>
    requires std::is_enum_v<Enum>
  void read(const std::string& field, const json& v, Enum& out) {
    if (!v.is_string() || !experiment::from_string(v.get_ref<const std::string&>(), out)) {
      return errors.push_back({field, describe(v), allowed_names(out)});
    }
  }
  static std::string allowed_names(experiment::SpreadKind) { return "one of \"none\", \"uniform\", \"normal\""; }
  static std::string allowed_names(engine::LateralBoundary) { return "one of \"walls\", \"periodic\""; }
  static std::string allowed_names(engine::BarShape) { return "one of \"square\", \"round\""; }
  static std::string allowed_names(engine::NormalModel) { return "one of \"hertz\", \"linear\""; }
  static std::string allowed_names(engine::DampingModel) { return "one of \"restitution\", \"local\""; }
  static std::string allowed_names(experiment::FillMethod) { return "one of \"layers\", \"tapped\""; }

  void report_unknown(std::initializer_list<const char*> also_allowed = {}) {
    for (const auto& [key, value] : object.items()) {
      bool allowed = seen.contains(key);
      for (const char* extra : also_allowed) allowed = allowed || key == extra;
      // A key is untrusted text too: shown, so the error stays UTF-8 (issue 10, decode fuzzing).
      if (!allowed) {
        const auto nearest = nearest_field_name(section, key);
        errors.push_back({prefix + "." + shown(key), describe(value),
                          "no such field (" + (nearest ? "did you mean \"" + *nearest + "\"?" : std::string("misspelt?")) +
                              " every " + std::string(section) + " field: docs/fields.md)"});
      }
    }
  }
};

template <class Struct>
Struct struct_from_json(const json& object, const Struct* base, const std::string& prefix,
                        std::vector<ConfigError>& errors) {
  Struct result = base ? *base : Struct{};
  if (!object.is_object()) {
    errors.push_back({prefix, describe(object), "an object"});
    return result;
  }
  constexpr std::string_view section = std::is_same_v<Struct, experiment::CropParameters> ? "crop" : "settings";
  FieldReader reader{object, prefix, section, base == nullptr, errors};
  experiment::visit_fields(result, reader);
  reader.report_unknown();
  return result;
}

struct FieldWriter {
  json& object;
  template <class T>
  void operator()(const char* name, const T& member) {
    if constexpr (std::is_enum_v<T>) {
      object[name] = experiment::to_string(member);
    } else {
      object[name] = member;
    }
  }
};

std::string joined(const std::vector<ConfigError>& errors) {
  std::string text;
  for (const auto& e : errors) text += (text.empty() ? "" : "\n") + e.message();
  return text;
}

}  // namespace

ConfigErrors::ConfigErrors(std::vector<engine::ConfigError> errors)
    : std::runtime_error(joined(errors)), m_errors(std::move(errors)) {}

experiment::CropParameters crop_from_json(const json& object, const experiment::CropParameters* base,
                                          const std::string& prefix, std::vector<ConfigError>& errors) {
  return struct_from_json(object, base, prefix, errors);
}

experiment::ExperimentSettings settings_from_json(const json& object, const experiment::ExperimentSettings* base,
                                                  const std::string& prefix, std::vector<ConfigError>& errors) {
  return struct_from_json(object, base, prefix, errors);
}

experiment::ValidExperiment experiment_from_json(const json& document) {
  std::vector<ConfigError> errors;
  if (!document.is_object()) throw ConfigErrors({{"(document)", describe(document), "a JSON object"}});

  std::optional<experiment::ExperimentConfig> base;
  if (auto it = document.find("preset"); it != document.end()) {
    if (it->is_string()) base = experiment::preset(it->get_ref<const std::string&>());
    if (!base) {
      std::string names;
      for (const auto& n : experiment::preset_names()) names += (names.empty() ? "\"" : ", \"") + n + "\"";
      throw ConfigErrors({{"preset", describe(*it), "one of " + names}});
    }
  }
  for (const auto& [key, value] : document.items()) {
    if (key != "preset" && key != "crop" && key != "settings") {
      errors.push_back({shown(key), describe(value), "no such field (the document holds \"preset\", \"crop\", \"settings\")"});
    }
  }
  experiment::ExperimentConfig config = base.value_or(experiment::ExperimentConfig{});
  const json empty = json::object();
  auto section = [&](const char* name) -> const json& {
    auto it = document.find(name);
    if (it != document.end()) return *it;
    if (!base) errors.push_back({name, "(missing)", "an object (or a \"preset\" to take defaults from)"});
    return empty;
  };
  config.crop = crop_from_json(section("crop"), base ? &base->crop : nullptr, "crop", errors);
  config.settings = settings_from_json(section("settings"), base ? &base->settings : nullptr, "settings", errors);
  if (!errors.empty()) throw ConfigErrors(std::move(errors));
  auto validation = experiment::validate(std::move(config));
  if (!validation.ok()) throw ConfigErrors(validation.errors());
  return std::move(validation).value();
}

json to_json(const experiment::CropParameters& crop) {
  json object = json::object();
  experiment::visit_fields(crop, FieldWriter{object});
  return object;
}

json to_json(const experiment::ExperimentSettings& settings) {
  json object = json::object();
  experiment::visit_fields(settings, FieldWriter{object});
  return object;
}

json to_json(const experiment::ExperimentConfig& config) {
  return json{{"crop", to_json(config.crop)}, {"settings", to_json(config.settings)}};
}

}  // namespace winnow::config
