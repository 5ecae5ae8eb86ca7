// SPDX-License-Identifier: MIT
// JSON numbers into the IDL's integer members (what the decode fuzz harness found, issue 10): a
// double at or past 2⁶³ was converted to int64 on the way to an unsigned long long (undefined
// behaviour), and 2⁶⁴ as a double passed the range check, its bound V's max rounded up to 2⁶⁴.
#include "winnow/msg/json_mapping.hpp"

#include <gtest/gtest.h>

namespace winnow::msg {
namespace {

using nlohmann::json;

// The seed from {"seed": value}, or the problem.
std::string seed_of(const json& value) {
  dds::Sample<JobRequest> request;  // a sample type with topic traits, holding the settings
  std::vector<FieldProblem> problems;
  from_json(json{{"seed", value}}, request->settings, "settings", problems);
  if (!problems.empty()) return problems[0].message();
  return std::to_string(*request->settings.seed);
}

TEST(IntegerMapping, UnsignedLongLongFromADoubleIsExact) {
  EXPECT_EQ(seed_of(1e19), "10000000000000000000");  // past INT64_MAX: was undefined behaviour
  EXPECT_EQ(seed_of(9.3e18), "9300000000000000000");
  EXPECT_EQ(seed_of(std::numeric_limits<std::uint64_t>::max()), "18446744073709551615");
  EXPECT_EQ(seed_of(1.8446744073709552e19), "settings.seed: integer out of range");  // 2⁶⁴
  EXPECT_EQ(seed_of(-1), "settings.seed: integer out of range");
  EXPECT_EQ(seed_of(0.5), "settings.seed: expected an integer");
}

TEST(IntegerMapping, LongFromADoubleIsInItsRange) {
  const auto segments = [](const json& value) {
    dds::Sample<JobRequest> request;
    std::vector<FieldProblem> problems;
    from_json(json{{"straw_segments", value}}, request->crop, "crop", problems);
    return problems.empty() ? std::to_string(*request->crop.straw_segments) : problems[0].message();
  };
  EXPECT_EQ(segments(2147483647.0), "2147483647");
  EXPECT_EQ(segments(-2147483648.0), "-2147483648");
  EXPECT_EQ(segments(2147483648.0), "crop.straw_segments: integer out of range");
  EXPECT_EQ(segments(std::numeric_limits<std::uint64_t>::max()), "crop.straw_segments: integer out of range");
}

// A key that is not UTF-8 names the problem with U+FFFD in place of its bad byte.
TEST(IntegerMapping, UnknownKeysStayUtf8) {
  dds::Sample<JobRequest> request;
  std::vector<FieldProblem> problems;
  from_json(json{{"x\xe9", 1}, {"crop", {{"y\xff", 1}}}}, *request, problems);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NO_THROW((void)json(problems[0].message() + problems[1].message()).dump());
}

}  // namespace
}  // namespace winnow::msg
