// SPDX-License-Identifier: MIT
#pragma once
// The bus fuzzer of service_probe (bus_fuzz.cpp; issue 10).

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>

namespace winnow::probe {

/// A tiny valid job document (a fraction of a second of engine time): the probe's good requests.
[[nodiscard]] nlohmann::json good_document();

/// Writes `samples` seeded raw samples on every topic of `domain` ($WINNOW_FUZZ_SERVERS servers must be on it),
/// waits for every request's final state and prints a JSON summary; 0 when each request got
/// exactly one final state and no job ran on two servers.
int bus_fuzz(std::uint32_t domain, long samples, std::uint64_t seed);

/// `base` times $WINNOW_TEST_TIME_SCALE (tests/service/CMakeLists.txt: 1, or more in a build whose
/// processes run slower, the tsan preset's): the probe's deadlines for answers from the servers.
[[nodiscard]] std::chrono::milliseconds scaled(std::chrono::milliseconds base);

}  // namespace winnow::probe
