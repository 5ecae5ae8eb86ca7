// SPDX-License-Identifier: MIT
// The job states of the ledger (server/include/winnow/server/job_state.hpp): the names the journal
// stores must never change (old journals must load), and the transition table.
#include "winnow/server/job_state.hpp"

#include <cstdio>
#include <string_view>

using namespace winnow::server;

namespace {

int failures = 0;
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "FAIL: %s\n", what);
    ++failures;
  }
}

}  // namespace

int main() {
  // The stored names, exactly as journals written by earlier versions hold them.
  const std::pair<JobState, std::string_view> stored[] = {
      {JobState::queued, "queued"}, {JobState::running, "running"},         {JobState::done, "done"},
      {JobState::failed, "failed"}, {JobState::cancelled, "cancelled"}, {JobState::handed_over, "handed_over"},
      {JobState::rejected, "rejected"},
  };
  for (const auto& [state, name] : stored) {
    check(to_string(state) == name, "to_string gives the stored name");
    check(parse_job_state(name) == state, "parse reads the stored name back");
  }
  check(!parse_job_state("Queued").has_value(), "names are case-sensitive");
  check(!parse_job_state("").has_value(), "the empty name is no state");

  // The transitions the server makes.
  check(may_follow(JobState::queued, JobState::running), "queued → running");
  check(may_follow(JobState::queued, JobState::queued), "queued → queued (re-won)");
  check(may_follow(JobState::queued, JobState::cancelled), "queued → cancelled");
  check(may_follow(JobState::queued, JobState::handed_over), "queued → handed_over");
  check(may_follow(JobState::running, JobState::done), "running → done");
  check(may_follow(JobState::running, JobState::failed), "running → failed");
  check(may_follow(JobState::running, JobState::cancelled), "running → cancelled");
  check(may_follow(JobState::running, JobState::queued), "running → queued (shutdown)");
  check(may_follow(JobState::running, JobState::handed_over), "running → handed_over");
  check(may_follow(JobState::handed_over, JobState::queued), "handed_over → queued (won back)");
  check(may_follow(JobState::handed_over, JobState::handed_over), "handed_over → handed_over");
  // And those it must not.
  check(!may_follow(JobState::running, JobState::running), "running ↛ running");
  check(!may_follow(JobState::handed_over, JobState::done), "handed_over ↛ done");
  check(!may_follow(JobState::queued, JobState::rejected), "an accepted job is never rejected");
  for (const auto& [final_state, name] : stored) {
    if (!is_final(final_state)) continue;
    for (const auto& [next, next_name] : stored) check(!may_follow(final_state, next), "nothing follows a final state");
  }
  check(is_final(JobState::done) && is_final(JobState::failed) && is_final(JobState::cancelled) &&
            is_final(JobState::rejected),
        "done, failed, cancelled, rejected are final");
  check(!is_final(JobState::queued) && !is_final(JobState::running) && !is_final(JobState::handed_over),
        "queued, running, handed_over are not final");

  if (failures == 0) std::puts("job states: all checks passed");
  return failures == 0 ? 0 : 1;
}
