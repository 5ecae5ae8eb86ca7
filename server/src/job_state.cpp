// SPDX-License-Identifier: MIT
#include "winnow/server/job_state.hpp"

#include <array>
#include <utility>

namespace winnow::server {

namespace {
constexpr std::array<std::pair<JobState, std::string_view>, 7> names{{
    {JobState::queued, "queued"},
    {JobState::running, "running"},
    {JobState::done, "done"},
    {JobState::failed, "failed"},
    {JobState::cancelled, "cancelled"},
    {JobState::handed_over, "handed_over"},
    {JobState::rejected, "rejected"},
}};
}  // namespace

std::string_view to_string(JobState state) {
  for (const auto& [value, name] : names) {
    if (value == state) return name;
  }
  return "unknown";
}

std::optional<JobState> parse_job_state(std::string_view name) {
  for (const auto& [value, text] : names) {
    if (text == name) return value;
  }
  return std::nullopt;
}

bool is_final(JobState state) {
  return state == JobState::done || state == JobState::failed || state == JobState::cancelled ||
         state == JobState::rejected;
}

bool may_follow(JobState from, JobState to) {
  switch (from) {
    case JobState::queued:
      return to != JobState::rejected;
    case JobState::running:
      return to != JobState::rejected && to != JobState::running;
    case JobState::handed_over:
      return to == JobState::queued || to == JobState::handed_over;
    case JobState::done:
    case JobState::failed:
    case JobState::cancelled:
    case JobState::rejected:
      return false;
  }
  return false;
}

}  // namespace winnow::server
