// SPDX-License-Identifier: MIT
#pragma once
// Small helpers every room of the server uses: its clocks and the safe display of an untrusted
// string. No state.

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <ctime>
#include <string>
#include <string_view>

#ifndef WINNOW_VERSION
#define WINNOW_VERSION "0.0.0"
#endif

namespace winnow::server {

/// This build's version (the project version CMake passes in).
inline constexpr const char* winnow_version = WINNOW_VERSION;

using Clock = std::chrono::steady_clock;

/// A configured number of seconds as a steady-clock interval.
[[nodiscard]] inline Clock::duration from_seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

[[nodiscard]] inline std::int64_t unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Now, as ISO 8601 UTC to the second.
[[nodiscard]] inline std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

[[nodiscard]] inline std::string host_name() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof buffer - 1) != 0) return "winnowd";
  return buffer;
}

/// A printable, bounded form of an untrusted string for logs and reasons.
[[nodiscard]] inline std::string shown(std::string_view s, std::size_t limit = 64) {
  std::string out;
  for (char c : s.substr(0, limit)) out += (c >= 32 && c < 127) ? c : '?';
  if (s.size() > limit) out += "…";
  return out;
}

}  // namespace winnow::server
