// SPDX-License-Identifier: MIT
#pragma once
// Following jobs on the bus: the latest status of each job id, final states, and waiting for one
// job's result.

#include "client_bus.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <map>
#include <optional>
#include <string>

namespace winnow::client {

/// The latest status (as JSON) of each job id seen on a status reader.
struct StatusBoard {
  std::map<std::string, nlohmann::json> latest;
  /// Takes every status the reader holds.
  void take(const dds::DataReader<msg::JobStatus>& reader);
  /// The latest status of `id`; nullptr when none was seen.
  [[nodiscard]] const nlohmann::json* find(const std::string& id) const;
};

/// The status and result readers of a command that follows jobs, both watched by its bus
/// (made before any writer, so no answer to it is missed).
struct JobReaders {
  explicit JobReaders(ClientBus& bus);
  dds::DataReader<msg::JobStatus> statuses;
  dds::DataReader<msg::JobResult> results;
};

/// Whether a status document is final: done, failed, cancelled or rejected.
[[nodiscard]] bool final_state(const nlohmann::json& status);
/// Whether a status document is final but not done: no result will come for that job.
[[nodiscard]] bool ended_without_result(const nlohmann::json& status);

/// Waits for the JobResult of one job (as JSON, with its curve when asked); nullopt when its
/// status says it ended without one, or at the deadline. Statuses seen go to `board`.
[[nodiscard]] std::optional<nlohmann::json> wait_result(ClientBus& bus, const JobReaders& readers, StatusBoard& board,
                                                        const std::string& id,
                                                        std::chrono::steady_clock::time_point deadline,
                                                        bool with_curve);

}  // namespace winnow::client
