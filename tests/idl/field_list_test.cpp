// SPDX-License-Identifier: MIT
// winnow.idl lists the crop and settings fields a second time (the wire types cannot be made from
// the C++ structs): this fails when that list and experiment/.../fields.hpp differ in a name, the
// order or a type, so a field added to one and not the other never ships.
#include "winnow/config/experiment_json.hpp"
#include "winnow/experiment/fields.hpp"
#include "winnow/msg/json_mapping.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace winnow {
namespace {

using nlohmann::json;

template <class S>
std::vector<std::string> cpp_names() {
  S s{};
  std::vector<std::string> names;
  experiment::visit_fields(s, [&](const char* name, auto&) { names.emplace_back(name); });
  return names;
}

TEST(FieldList, IdlCropPropertiesAreTheCropParameters) {
  EXPECT_EQ(msg::crop_field_names(), cpp_names<experiment::CropParameters>());
}

TEST(FieldList, IdlExperimentSettingsAreTheExperimentSettings) {
  EXPECT_EQ(msg::settings_field_names(), cpp_names<experiment::ExperimentSettings>());
}

// Every field of a full experiment file travels through the IDL sample and back unchanged: the
// IDL types hold the C++ values (enums as their names, the seed as 64 bits, the snapshot list).
TEST(FieldList, EveryFieldRoundTripsThroughTheIdl) {
  auto config = *experiment::preset("small");
  config.settings.snapshot_times_s = {0.0, 0.5};
  config.settings.seed = 18446744073709551557ULL;  // needs all 64 bits
  config.crop.grain_radius_spread = experiment::SpreadKind::normal;
  config.settings.lateral = engine::LateralBoundary::periodic;
  const json full = config::to_json(config);

  msg::JobRequest request{};
  std::vector<msg::FieldProblem> problems;
  msg::from_json(json{{"crop", full["crop"]}, {"settings", full["settings"]}}, request, problems);
  for (const auto& p : problems) ADD_FAILURE() << p.message();
  EXPECT_EQ(msg::to_json(request.crop), full["crop"]);
  EXPECT_EQ(msg::to_json(request.settings), full["settings"]);
  dds_sample_free(&request, &winnow_msg_JobRequest_desc, DDS_FREE_CONTENTS);
}

}  // namespace
}  // namespace winnow
