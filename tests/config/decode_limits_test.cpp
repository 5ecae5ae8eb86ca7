// SPDX-License-Identifier: MIT
// What the decode fuzz harness (tests/server/decode_fuzz.cpp, issue 10) found on the JSON edge,
// one case each: every input ends in a clean rejection naming its field, in bounded time and
// memory, or a valid experiment.
#include "winnow/config/experiment_json.hpp"
#include "winnow/config/untrusted_text.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <chrono>

namespace winnow::config {
namespace {

using nlohmann::json;

std::vector<engine::ConfigError> errors_of(const json& document) {
  try {
    (void)experiment_from_json(document);
  } catch (const ConfigErrors& e) {
    return e.errors();
  }
  return {};
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// A value nested 200 000 deep (a 400 kB file) is described in the error, not dumped whole:
// json::dump() recursed once per level and overflowed the stack (a segfault before).
TEST(DecodeLimits, DeepNestingIsRejectedNamingTheField) {
  json deep = 1;
  for (int i = 0; i < 200000; ++i) deep = json::array({std::move(deep)});
  const auto errors = errors_of({{"preset", "small"}, {"crop", {{"straw_length_m", std::move(deep)}}}});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].field, "crop.straw_length_m");
  EXPECT_LE(errors[0].value.size(), 84u);  // 80 bytes and "…"
}

// A straw 5e-324 m long is positive, but straws = density · area / (L · ML) is +Inf: llround gave
// LLONG_MIN, 2⁶³ straws, whose node count (× 4) wrapped to a few, so the body limit passed and
// validate() laid the fill for ever. Saturated, it is over the body limit, at once.
TEST(DecodeLimits, DenormalStrawLengthIsOverTheBodyLimitAtOnce) {
  const auto start = std::chrono::steady_clock::now();
  const auto errors = errors_of({{"preset", "small"}, {"crop", {{"straw_length_m", 5e-324}}}});
  EXPECT_LT(seconds_since(start), 1.0);  // before: never returned
  bool named = false;
  for (const auto& e : errors) named = named || e.field == "settings.box_length_x_m";
  EXPECT_TRUE(named) << (errors.empty() ? "accepted" : errors[0].message());
  const auto count = experiment::body_count([] {
    auto c = *experiment::preset("small");
    c.crop.straw_length_m = 5e-324;
    return c;
  }());
  EXPECT_GT(count.bodies(), 2'000'000u);
}

// validate() lays the straw fill to measure it; a caller's body limit (the server's max_bodies) is
// checked before, so a box of 2 m × 2 m (125 000 straws: 32 s of fill before) is refused at once.
TEST(DecodeLimits, BodyLimitIsCheckedBeforeTheFillIsLaid) {
  auto c = *experiment::preset("small");
  c.settings.box_length_x_m = c.settings.box_length_y_m = 2.0;
  c.settings.straw_area_density_kg_per_m2 = 1.0;
  const auto start = std::chrono::steady_clock::now();
  const auto v = experiment::validate(c, {200000, "this server's max_bodies"});
  EXPECT_LT(seconds_since(start), 1.0);  // the fill alone took 32 s
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.errors()[0].message().find("straws exceed this server's max_bodies = 200000"), std::string::npos)
      << v.errors()[0].message();
}

// 10⁶ bad snapshot times: the first ten named, the rest counted in one error (there were 10⁶
// errors: 457 MB and 14 s in winnow-run).
TEST(DecodeLimits, BadSnapshotTimesAreNamedTenAtMost) {
  json doc = {{"preset", "small"}, {"settings", {{"snapshot_times_s", json::array()}}}};
  for (int i = 0; i < 1000000; ++i) doc["settings"]["snapshot_times_s"].push_back(-1.0);
  const auto errors = errors_of(doc);
  ASSERT_EQ(errors.size(), 11u);
  EXPECT_EQ(errors[0].field, "settings.snapshot_times_s[0]");
  EXPECT_EQ(errors[10].field, "settings.snapshot_times_s");
  EXPECT_EQ(errors[10].value, "999990 more times");
}

// An unknown key that is not UTF-8 is shown (\xE9): the error is UTF-8, so it can go into JSON.
TEST(DecodeLimits, UnknownKeysAreShown) {
  for (const json& doc : {json{{"preset", "small"}, {"crop", {{"x\xe9", 1}}}}, json{{"preset", "small"}, {"\xff", 1}}}) {
    const auto errors = errors_of(doc);
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_FALSE(first_invalid_utf8(errors[0].message())) << errors[0].message();
    EXPECT_NO_THROW((void)json(errors[0].message()).dump());
  }
}

// An unsigned integer past INT64_MAX is out of range, not read as a negative (2⁶⁴ − 1 was −1).
TEST(DecodeLimits, HugeUnsignedIntegerIsOutOfRange) {
  const auto errors = errors_of({{"preset", "small"}, {"crop", {{"straw_segments", UINT64_MAX}}}});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].field, "crop.straw_segments");
  EXPECT_EQ(errors[0].value, "18446744073709551615");
  EXPECT_EQ(errors[0].expected, "a 32-bit integer");
}

}  // namespace
}  // namespace winnow::config
