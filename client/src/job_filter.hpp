// SPDX-License-Identifier: MIT
#pragma once
// The filters of `status`, `list` and `history` (`--state`, `--owner`, `--since`), like squeue's
// and sacct's: a job is shown when it matches every filter given.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>

namespace winnow::client {

struct JobFilter {
  std::string state;                      ///< "" = any
  std::string owner;                      ///< "" = any
  std::optional<std::int64_t> since_ns;   ///< Unix ns: updated (status) or finished (history) at or after

  [[nodiscard]] bool any() const { return !state.empty() || !owner.empty() || since_ns.has_value(); }
  /// A JobStatus as JSON (msg::to_json): its state, owner and updated_unix_ns.
  [[nodiscard]] bool matches_status(const nlohmann::json& status) const;
  /// An archived job: done, its owner and its finish time (Unix ns).
  [[nodiscard]] bool matches(const std::string& state, const std::string& owner, std::int64_t finished_ns) const;
};

/// `--since` as Unix ns: an age ("30s", "10min", "2h", "3d": that long before `now_ns`) or a UTC
/// time ("2026-12-15T09:00:00Z", "2026-12-15 09:00", "2026-12-15"). nullopt (and `error`, saying
/// what is expected) for anything else.
[[nodiscard]] std::optional<std::int64_t> parse_since(const std::string& text, std::int64_t now_ns, std::string& error);

/// An ISO 8601 UTC time as the archive writes it ("2026-12-15T09:00:00.123Z") → Unix ns; nullopt
/// when it is not one.
[[nodiscard]] std::optional<std::int64_t> parse_utc(const std::string& text);

}  // namespace winnow::client
