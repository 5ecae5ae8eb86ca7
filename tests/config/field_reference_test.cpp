// SPDX-License-Identifier: MIT
// The field reference (docs/fields.md, docs/experiment.schema.json) against the code it
// describes: the same fields as the field list, each bound the one experiment::validate()
// applies, the enum names the parser takes, the files as the code writes them now, and a
// misspelt field answered with its nearest name.
#include "winnow/config/experiment_json.hpp"
#include "winnow/config/field_reference.hpp"
#include "winnow/experiment/experiment.hpp"
#include "winnow/experiment/fields.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace winnow::config {
namespace {

using nlohmann::json;

struct Names {
  std::vector<std::string>& out;
  template <class T>
  void operator()(const char* name, const T&) {
    out.emplace_back(name);
  }
};

std::vector<std::string> documented(std::string_view section) {
  std::vector<std::string> names;
  for (const FieldDoc& d : field_docs()) {
    if (d.section == section) names.emplace_back(d.name);
  }
  return names;
}

TEST(FieldReference, DocumentsEveryFieldOfTheFieldListInItsOrder) {
  experiment::ExperimentConfig config;
  std::vector<std::string> crop, settings;
  experiment::visit_fields(config.crop, Names{crop});
  experiment::visit_fields(config.settings, Names{settings});
  EXPECT_EQ(documented("crop"), crop);
  EXPECT_EQ(documented("settings"), settings);
  EXPECT_EQ(field_docs().size(), crop.size() + settings.size());
}

// The fields validate() names for the small preset with `section.name` set to `value`.
std::vector<std::string> named_by_validate(const FieldDoc& d, double value) {
  json doc = config::to_json(*experiment::preset("small"));
  json v = value;
  if (d.name == "snapshot_times_s") v = json::array({value});
  if (d.name == "straw_segments" || d.name == "threads") v = static_cast<long long>(value);
  doc["preset"] = "small";
  doc[std::string(d.section)][std::string(d.name)] = v;
  std::vector<std::string> fields;
  try {
    (void)experiment_from_json(doc);
  } catch (const ConfigErrors& e) {
    for (const auto& err : e.errors()) fields.push_back(err.field);
  }
  return fields;
}

bool names_field(const std::vector<std::string>& fields, const FieldDoc& d) {
  const std::string full = std::string(d.section) + "." + std::string(d.name);
  for (const std::string& f : fields) {
    if (f == full || f.starts_with(full + "[")) return true;  // snapshot_times_s[0]
  }
  return false;
}

// A value just beyond a bound: the bound itself when it is exclusive, else one step past it
// (1 for an integer field; 1e-6 of the bound, or 1e-12 at 0, for a real one).
double past(const FieldDoc& d, double bound, bool exclusive, double direction) {
  if (exclusive) return bound;
  if (d.name == "straw_segments" || d.name == "threads") return bound + direction;
  return bound + direction * std::max(1e-6 * std::abs(bound), 1e-12);
}

TEST(FieldReference, EveryBoundIsOneValidateApplies) {
  int checked = 0;
  for (const FieldDoc& d : field_docs()) {
    if (!d.values.empty() || d.name == "seed") continue;  // enums below; the seed is any 64-bit integer
    if (std::isfinite(d.minimum)) {
      EXPECT_TRUE(names_field(named_by_validate(d, past(d, d.minimum, d.minimum_exclusive, -1.0)), d))
          << d.section << "." << d.name << " below its documented minimum " << d.minimum << " is accepted";
      ++checked;
      if (d.rule.empty() && !d.minimum_exclusive) {
        // At an inclusive bound the field itself is not refused (fields with a rule against other
        // fields may be, for that rule).
        EXPECT_FALSE(names_field(named_by_validate(d, d.minimum), d))
            << d.section << "." << d.name << " at its documented minimum " << d.minimum << " is refused";
      }
    }
    if (std::isfinite(d.maximum)) {
      EXPECT_TRUE(names_field(named_by_validate(d, past(d, d.maximum, d.maximum_exclusive, +1.0)), d))
          << d.section << "." << d.name << " above its documented maximum " << d.maximum << " is accepted";
      ++checked;
      if (d.rule.empty() && !d.maximum_exclusive) {
        EXPECT_FALSE(names_field(named_by_validate(d, d.maximum), d))
            << d.section << "." << d.name << " at its documented maximum " << d.maximum << " is refused";
      }
    }
  }
  EXPECT_GE(checked, 50);  // every numeric field has at least one bound
}

TEST(FieldReference, EveryPresetDefaultIsInsideItsDocumentedRange) {
  for (const std::string& p : experiment::preset_names()) {
    const json doc = config::to_json(*experiment::preset(p));
    for (const FieldDoc& d : field_docs()) {
      const json& v = doc[std::string(d.section)][std::string(d.name)];
      if (!d.values.empty()) {
        EXPECT_NE(std::find(d.values.begin(), d.values.end(), v.get<std::string>()), d.values.end()) << p << " " << d.name;
        continue;
      }
      for (double x : v.is_array() ? v.get<std::vector<double>>() : std::vector<double>{v.get<double>()}) {
        EXPECT_TRUE(d.minimum_exclusive ? x > d.minimum : x >= d.minimum) << p << " " << d.name << " = " << x;
        EXPECT_TRUE(d.maximum_exclusive ? x < d.maximum : x <= d.maximum) << p << " " << d.name << " = " << x;
      }
    }
  }
}

TEST(FieldReference, EnumNamesAreTheOnesTheParserTakes) {
  for (const FieldDoc& d : field_docs()) {
    if (d.values.empty()) continue;
    for (std::string_view v : d.values) {
      json doc{{"preset", "small"}};
      doc[std::string(d.section)][std::string(d.name)] = std::string(v);
      std::vector<engine::ConfigError> errors;
      if (d.section == "crop") {
        (void)crop_from_json(doc["crop"], &experiment::preset("small")->crop, "crop", errors);
      } else {
        (void)settings_from_json(doc["settings"], &experiment::preset("small")->settings, "settings", errors);
      }
      EXPECT_TRUE(errors.empty()) << d.name << " = " << v << ": " << errors.front().message();
    }
    std::vector<engine::ConfigError> errors;
    json bad{{std::string(d.name), "no-such-value"}};
    if (d.section == "crop") {
      (void)crop_from_json(bad, &experiment::preset("small")->crop, "crop", errors);
    } else {
      (void)settings_from_json(bad, &experiment::preset("small")->settings, "settings", errors);
    }
    ASSERT_EQ(errors.size(), 1u) << d.name;
    for (std::string_view v : d.values) {
      // The parser's own error lists the same names.
      EXPECT_NE(errors[0].expected.find("\"" + std::string(v) + "\""), std::string::npos) << errors[0].message();
    }
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(FieldReference, TheShippedFilesAreWhatTheCodeWritesNow) {
  // Regenerate after a change: build/release/runner/winnow-run --field-reference > docs/fields.md
  // and --json-schema > docs/experiment.schema.json.
  EXPECT_EQ(read_file(WINNOW_SOURCE_DIR "/docs/fields.md"), field_reference_markdown())
      << "docs/fields.md is stale: winnow-run --field-reference > docs/fields.md";
  const std::string schema = read_file(WINNOW_SOURCE_DIR "/docs/experiment.schema.json");
  ASSERT_FALSE(schema.empty());
  EXPECT_EQ(json::parse(schema), experiment_schema())
      << "docs/experiment.schema.json is stale: winnow-run --json-schema > docs/experiment.schema.json";
}

TEST(FieldReference, AMisspeltFieldIsAnsweredWithItsNearestName) {
  try {
    (void)experiment_from_json(json{{"preset", "small"}, {"crop", {{"straw_lenght_m", 0.1}}}, {"settings", {{"frequncy_hz", 3.0}}}});
    FAIL() << "misspelt fields accepted";
  } catch (const ConfigErrors& e) {
    ASSERT_EQ(e.errors().size(), 2u);
    EXPECT_NE(e.errors()[0].message().find("did you mean \"straw_length_m\"?"), std::string::npos) << e.what();
    EXPECT_NE(e.errors()[1].message().find("did you mean \"frequency_hz\"?"), std::string::npos) << e.what();
    EXPECT_NE(e.errors()[0].message().find("docs/fields.md"), std::string::npos) << e.what();
  }
  // Far from every name: no guess, and a crop name is not offered for a settings field.
  EXPECT_EQ(nearest_field_name("settings", "colour"), std::nullopt);
  EXPECT_EQ(nearest_field_name("settings", "straw_length_m"), std::nullopt);
  EXPECT_EQ(nearest_field_name("crop", "grain_radius"), "grain_radius_m");
}

}  // namespace
}  // namespace winnow::config
