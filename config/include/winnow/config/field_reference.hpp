// SPDX-License-Identifier: MIT
#pragma once
// The reference of every crop and settings field: unit, type, default per preset, allowed range
// and meaning, written from the one field list (experiment/fields.hpp, which gives the names,
// types and defaults) and one table of ranges and meanings (field_reference.cpp). Two forms:
// Markdown for people (docs/fields.md) and a JSON Schema for editors
// (docs/experiment.schema.json); `winnow-run --field-reference` and `--json-schema` print them,
// and tests/config/field_reference_test.cpp keeps the table in step with the field list, its
// ranges in step with experiment::validate(), and the two files in step with this code.

#include <nlohmann/json.hpp>

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace winnow::config {

/// One field's range and meaning. The numeric bounds are the ones validate() applies to the field
/// alone; `rule` says what else it checks (against other fields), or is empty.
struct FieldDoc {
  std::string_view section;  ///< "crop" or "settings"
  std::string_view name;
  std::string_view meaning;
  double minimum = -std::numeric_limits<double>::infinity();
  bool minimum_exclusive = false;
  double maximum = std::numeric_limits<double>::infinity();
  bool maximum_exclusive = false;
  std::string_view rule = {};
  std::vector<std::string_view> values = {};  ///< the names an enum field takes
};

/// Every field, crop first, in the order of the field list.
[[nodiscard]] const std::vector<FieldDoc>& field_docs();

/// The unit of a field, read off its name's SI suffix ("_m" → "m", "_pa" → "Pa", ...); "1" for a
/// number without one, "" for a name, an integer count or a seed.
[[nodiscard]] std::string unit_of(std::string_view name);

/// The allowed values of a field in words ("> 0", "in (0, 1]", "one of ...", plus its rule).
[[nodiscard]] std::string allowed_text(const FieldDoc& doc);

/// The reference as Markdown (docs/fields.md).
[[nodiscard]] std::string field_reference_markdown();

/// A JSON Schema (draft 2020-12) of an experiment file or job document: {"preset"?, "crop",
/// "settings"} (docs/experiment.schema.json).
[[nodiscard]] nlohmann::json experiment_schema();

/// The known field name nearest to `name` in edit distance, when one is close enough to be a
/// likely misspelling (at most a third of the name's letters apart).
[[nodiscard]] std::optional<std::string> nearest_field_name(std::string_view section, std::string_view name);

}  // namespace winnow::config
