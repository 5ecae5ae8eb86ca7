// SPDX-License-Identifier: MIT
// fields.hpp walks every member of CropParameters and ExperimentSettings, once, in declaration
// order: a member added to a struct and not to the walk fails here (the count of an aggregate's
// members is the largest number of initialisers it accepts).
#include "winnow/experiment/fields.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace winnow::experiment {
namespace {

// Converts to any member type, so T{any, any, …} tells how many members T has.
struct Any {
  template <class T>
  operator T() const;  // NOLINT: only used in unevaluated contexts
};

template <class T, std::size_t... I>
constexpr bool initialisable_with(std::index_sequence<I...>) {
  return requires { T{(static_cast<void>(I), Any{})...}; };
}

template <class T, std::size_t N = 0>
constexpr std::size_t member_count() {
  if constexpr (initialisable_with<T>(std::make_index_sequence<N + 1>{})) {
    return member_count<T, N + 1>();
  } else {
    return N;
  }
}

template <class S>
std::vector<std::string> walked_names() {
  S s{};
  std::vector<std::string> names;
  visit_fields(s, [&](const char* name, auto&) { names.emplace_back(name); });
  return names;
}

TEST(Fields, EveryMemberIsWalkedOnce) {
  const auto crop = walked_names<CropParameters>();
  const auto settings = walked_names<ExperimentSettings>();
  EXPECT_EQ(crop.size(), member_count<CropParameters>());
  EXPECT_EQ(settings.size(), member_count<ExperimentSettings>());
  EXPECT_EQ(std::set<std::string>(crop.begin(), crop.end()).size(), crop.size());
  EXPECT_EQ(std::set<std::string>(settings.begin(), settings.end()).size(), settings.size());
}

TEST(Fields, WalkVisitsTheMembersInDeclarationOrder) {
  // Addresses ascend in declaration order: a walk that names one member twice or swaps two
  // fails here even when the count is right.
  CropParameters c;
  const char* last = nullptr;
  visit_fields(c, [&](const char* name, auto& member) {
    const char* here = reinterpret_cast<const char*>(&member);
    EXPECT_TRUE(last == nullptr || here > last) << name;
    last = here;
  });
  ExperimentSettings s;
  last = nullptr;
  visit_fields(s, [&](const char* name, auto& member) {
    const char* here = reinterpret_cast<const char*>(&member);
    EXPECT_TRUE(last == nullptr || here > last) << name;
    last = here;
  });
}

// validate() names its fields by hand ("crop.straw_length_m"): every number of the walk, made
// invalid alone, must be reported under its own name, so a check cannot drift from its field.
template <class Section>
void expect_every_number_checked(const char* prefix, Section ExperimentConfig::*section) {
  const ExperimentConfig base = *preset("small");
  ASSERT_TRUE(validate(base).ok());
  ExperimentConfig probe = base;
  visit_fields(probe.*section, [&](const char* name, auto& member) {
    using T = std::remove_cvref_t<decltype(member)>;
    const std::string field = std::string(prefix) + name;
    const T kept = member;
    if constexpr (std::is_same_v<T, double>) {
      member = std::numeric_limits<double>::quiet_NaN();
    } else if constexpr (std::is_same_v<T, int>) {
      member = -1;
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      member = {std::numeric_limits<double>::quiet_NaN()};
    } else {
      return;  // enums (parsing names them) and the seed (every value is valid)
    }
    const auto errors = validate(probe).errors();
    const bool named = std::any_of(errors.begin(), errors.end(), [&](const ConfigError& e) {
      return e.field == field || e.field.starts_with(field + "[");
    });
    EXPECT_TRUE(named) << field << " made invalid is not reported under its name"
                       << (errors.empty() ? std::string(" (no error)") : ": " + errors.front().message());
    member = kept;
  });
}

TEST(Fields, EveryNumberIsCheckedUnderItsOwnName) {
  expect_every_number_checked("crop.", &ExperimentConfig::crop);
  expect_every_number_checked("settings.", &ExperimentConfig::settings);
}

}  // namespace
}  // namespace winnow::experiment
