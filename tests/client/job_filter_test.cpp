// SPDX-License-Identifier: MIT
// The filters of status, list and history: --since as an age or a UTC time (against timegm's
// epoch seconds of known dates), and a job shown only when it matches every filter.
#include "job_filter.hpp"

#include "winnow/msg/json_mapping.hpp"

#include <gtest/gtest.h>

#include <string>

namespace winnow::client {
namespace {

constexpr std::int64_t s = 1'000'000'000LL;

TEST(JobFilter, SinceTakesAnAgeBeforeNow) {
  const std::int64_t now = 1'800'000'000LL * s;
  std::string error;
  EXPECT_EQ(parse_since("30s", now, error), now - 30 * s);
  EXPECT_EQ(parse_since("10min", now, error), now - 600 * s);
  EXPECT_EQ(parse_since("2h", now, error), now - 7200 * s);
  EXPECT_EQ(parse_since("1.5d", now, error), now - 129600 * s);
  EXPECT_TRUE(error.empty()) << error;
}

TEST(JobFilter, SinceTakesAUtcTime) {
  std::string error;
  // 2026-12-15T00:00:00Z is 1797292800 s after the epoch (20437 days: 56 years with 14 leap days
  // from 1970 to 2026, plus 348 days to 15 December).
  EXPECT_EQ(parse_since("2026-12-15", 0, error), 1797292800LL * s);
  EXPECT_EQ(parse_since("2026-12-15T09:30:00Z", 0, error), (1797292800LL + 9 * 3600 + 30 * 60) * s);
  EXPECT_EQ(parse_since("2026-12-15 09:30", 0, error), (1797292800LL + 9 * 3600 + 30 * 60) * s);
  EXPECT_EQ(parse_utc("2026-12-15T09:30:00.25Z"), (1797292800LL + 9 * 3600 + 30 * 60) * s + s / 4);
  EXPECT_EQ(parse_utc("1970-01-01T00:00:00Z"), 0);
}

TEST(JobFilter, SinceRefusesAnythingElseSayingWhatItTakes) {
  for (const char* bad : {"", "yesterday", "10", "-5min", "5 min", "2026-13-01", "2026-12-15T25:00Z", "1e300h", "nanh",
                          "2026-12-15T09", "2026-12-15Tx"}) {
    std::string error;
    EXPECT_FALSE(parse_since(bad, 0, error).has_value()) << bad;
    EXPECT_NE(error.find("expected an age"), std::string::npos) << bad;
  }
}

TEST(JobFilter, AJobIsShownWhenItMatchesEveryFilter) {
  JobFilter f;
  EXPECT_TRUE(f.matches("done", "ann", 5));  // no filter: every job
  f.state = "done";
  f.owner = "ann";
  f.since_ns = 10;
  EXPECT_TRUE(f.matches("done", "ann", 10));
  EXPECT_FALSE(f.matches("failed", "ann", 10));
  EXPECT_FALSE(f.matches("done", "bob", 10));
  EXPECT_FALSE(f.matches("done", "ann", 9));
  JobFilter by_state;
  by_state.state = "running";
  by_state.since_ns = 100;
  EXPECT_TRUE(by_state.matches_status({{"state", "running"}, {"updated_unix_ns", 150}}));
  EXPECT_FALSE(by_state.matches_status({{"state", "running"}, {"updated_unix_ns", 50}}));
  EXPECT_FALSE(by_state.matches_status({{"state", "queued"}, {"updated_unix_ns", 150}}));
}

// status and list filter the JobStatus the servers publish (msg::to_json): it carries the owner of
// the request, so --owner selects there as it does in history.
TEST(JobFilter, OwnerSelectsTheStatusesOfTheBus) {
  std::string id = "job-1", owner = "ann", empty;
  msg::JobStatus status{};
  status.job_id = id.data();
  status.state = winnow_msg_JOB_RUNNING;
  status.reason = status.phase = status.server_id = empty.data();
  status.owner = owner.data();
  status.updated_unix_ns = 150;
  const nlohmann::json s = msg::to_json(status);
  EXPECT_EQ(s.value("owner", ""), "ann") << s.dump();
  JobFilter by_owner;
  by_owner.owner = "ann";
  EXPECT_TRUE(by_owner.matches_status(s));
  by_owner.state = "running";
  by_owner.since_ns = 100;
  EXPECT_TRUE(by_owner.matches_status(s));
  by_owner.owner = "bob";
  EXPECT_FALSE(by_owner.matches_status(s));
  // A rejected request's status has no owner (it may be why): an owner filter leaves it out.
  status.owner = empty.data();
  by_owner.owner = "ann";
  by_owner.state.clear();
  EXPECT_FALSE(by_owner.matches_status(msg::to_json(status)));
}

}  // namespace
}  // namespace winnow::client
