// SPDX-License-Identifier: MIT
#pragma once
// Small helpers every room of the server uses: its clocks, and the check and safe display of an
// untrusted string (config/untrusted_text.hpp). No state.

#include "winnow/config/untrusted_text.hpp"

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

/// Now in UTC, ISO 8601 by default (strftime `format`, at most 31 characters).
[[nodiscard]] inline std::string utc_now(const char* format = "%Y-%m-%dT%H:%M:%SZ") {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, format, &tm);
  return buffer;
}

[[nodiscard]] inline std::string host_name() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof buffer - 1) != 0) return "winnowd";
  return buffer;
}

/// A printable, bounded form of an untrusted string for logs and reasons (valid UTF-8, bad bytes
/// as \xNN, never cut inside a character); its UTF-8 check is config::utf8_problem().
using config::shown;
using config::utf8_problem;

}  // namespace winnow::server
