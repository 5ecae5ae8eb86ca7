// SPDX-License-Identifier: MIT
#pragma once
// The states of a job as one server sees it, and which may follow which (the job ledger,
// server/src/job_ledger.hpp, applies them). The journal stores a state as its name
// (to_string/parse below; the names are those journals have always held):
//
//   rejected                  never accepted: an invalid request or a full queue (not journalled)
//   queued  → running         a worker starts it (attempt + 1)
//   queued  → queued          accepted again, with a new note (re-won after a restart or hand-over)
//   running → queued          interrupted by shutdown; runs again after a restart (or elsewhere)
//   queued | running → done | failed | cancelled     it ended here (done claim; final status)
//   queued | running → handed_over                   another server holds the job (README "conflicts")
//   handed_over → queued | handed_over               won back, or held by yet another server
//
// done, failed, cancelled and rejected are final: nothing follows them.

#include <optional>
#include <string_view>

namespace winnow::server {

enum class JobState { queued, running, done, failed, cancelled, handed_over, rejected };

/// The stored name: "queued", "running", "done", "failed", "cancelled", "handed_over", "rejected".
[[nodiscard]] std::string_view to_string(JobState state);
/// The state of a stored name; nullopt for a name this build does not know.
[[nodiscard]] std::optional<JobState> parse_job_state(std::string_view name);

/// Whether `to` may follow `from` (the table above).
[[nodiscard]] bool may_follow(JobState from, JobState to);
/// done, failed, cancelled, rejected.
[[nodiscard]] bool is_final(JobState state);

}  // namespace winnow::server
