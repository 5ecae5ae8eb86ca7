// SPDX-License-Identifier: MIT
// The job states of the ledger (server/include/winnow/server/job_state.hpp): the names the journal
// stores must never change (old journals must load), and the transition table.
#include "winnow/server/job_state.hpp"

#include <gtest/gtest.h>

#include <string_view>
#include <utility>

namespace winnow::server {
namespace {

// The stored names, exactly as journals written by earlier versions hold them.
constexpr std::pair<JobState, std::string_view> stored[] = {
    {JobState::queued, "queued"}, {JobState::running, "running"},     {JobState::done, "done"},
    {JobState::failed, "failed"}, {JobState::cancelled, "cancelled"}, {JobState::handed_over, "handed_over"},
    {JobState::rejected, "rejected"},
};

TEST(JobState, StoredNamesRoundTrip) {
  for (const auto& [state, name] : stored) {
    EXPECT_EQ(to_string(state), name);
    EXPECT_EQ(parse_job_state(name), state) << name;
  }
  EXPECT_FALSE(parse_job_state("Queued").has_value());
  EXPECT_FALSE(parse_job_state("").has_value());
}

TEST(JobState, TransitionsTheServerMakes) {
  EXPECT_TRUE(may_follow(JobState::queued, JobState::running));
  EXPECT_TRUE(may_follow(JobState::queued, JobState::queued));  // accepted again with a new note
  EXPECT_TRUE(may_follow(JobState::queued, JobState::cancelled));
  EXPECT_TRUE(may_follow(JobState::queued, JobState::handed_over));
  EXPECT_TRUE(may_follow(JobState::queued, JobState::done));    // restart: the archive exists
  EXPECT_TRUE(may_follow(JobState::queued, JobState::failed));  // restart: unreadable configuration
  EXPECT_TRUE(may_follow(JobState::running, JobState::done));
  EXPECT_TRUE(may_follow(JobState::running, JobState::failed));
  EXPECT_TRUE(may_follow(JobState::running, JobState::cancelled));
  EXPECT_TRUE(may_follow(JobState::running, JobState::queued));  // shutdown
  EXPECT_TRUE(may_follow(JobState::running, JobState::handed_over));
  EXPECT_TRUE(may_follow(JobState::handed_over, JobState::queued));  // won back
  EXPECT_TRUE(may_follow(JobState::handed_over, JobState::handed_over));
}

TEST(JobState, TransitionsItMustNot) {
  EXPECT_FALSE(may_follow(JobState::running, JobState::running));
  EXPECT_FALSE(may_follow(JobState::handed_over, JobState::done));
  EXPECT_FALSE(may_follow(JobState::queued, JobState::rejected));
  for (const auto& [from, from_name] : stored) {
    if (!is_final(from)) continue;
    for (const auto& [to, to_name] : stored) EXPECT_FALSE(may_follow(from, to)) << from_name << " → " << to_name;
  }
}

TEST(JobState, FinalStates) {
  EXPECT_TRUE(is_final(JobState::done));
  EXPECT_TRUE(is_final(JobState::failed));
  EXPECT_TRUE(is_final(JobState::cancelled));
  EXPECT_TRUE(is_final(JobState::rejected));
  EXPECT_FALSE(is_final(JobState::queued));
  EXPECT_FALSE(is_final(JobState::running));
  EXPECT_FALSE(is_final(JobState::handed_over));
}

}  // namespace
}  // namespace winnow::server
