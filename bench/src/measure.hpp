// SPDX-License-Identifier: MIT
#pragma once
// What one benchmark case measured, and how it is measured: wall and CPU clocks, resident memory,
// and a child process per case so that each case's peak RSS is its own.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace winnow::engine {
class Simulation;
}

namespace winnow::bench {

/// One timed case. Plain data (it crosses a pipe from the child process that ran it).
struct CaseResult {
  char workload = '?';          ///< 'a' spheres, 'b' straw, 'c' mixture
  char label[48] = {};          ///< e.g. "N=20000 box 0.2 m"
  int threads = 1;
  std::uint64_t spheres = 0;    ///< at the start of the timed period
  std::uint64_t straws = 0;
  std::uint64_t nodes = 0;      ///< straw nodes
  std::uint64_t segments = 0;   ///< straw segments
  std::uint64_t steps = 0;      ///< timed steps
  double dt_s = 0.0;
  double body_steps = 0.0;      ///< Σ over timed steps of (spheres + straw nodes) in the box
  double element_steps = 0.0;   ///< Σ over timed steps of (spheres + straw segments) in the box
  double wall_s = 0.0;          ///< timed period, wall clock
  double cpu_s = 0.0;           ///< timed period, CPU time of the process (all threads)
  double setup_s = 0.0;         ///< building the scene, settling, warm-up (not timed)
  double mean_z_m = 0.0;        ///< mean height of the spheres (a) or straw nodes (b, c), world frame,
                                ///< averaged over the samples of the timed period
  int samples = 0;
  double memory_bytes = 0.0;    ///< Simulation::memory_bytes() at the end
  double peak_rss_bytes = 0.0;  ///< getrusage maximum resident set of the case's process
  double base_rss_bytes = 0.0;  ///< resident set before the scene was built
  std::uint64_t list_pairs = 0; ///< candidate pairs in the neighbour lists at the end (all kinds)
  std::uint64_t passed = 0;     ///< bodies that fell through the grating during the timed period
  std::uint64_t max_ke_milli_j = 0;
  int ok = 0;
  char error[400] = {};

  [[nodiscard]] std::uint64_t bodies() const { return spheres + nodes; }
  [[nodiscard]] std::uint64_t elements() const { return spheres + segments; }
  [[nodiscard]] double body_steps_per_s_per_core() const { return body_steps / wall_s / threads; }
  [[nodiscard]] double element_steps_per_s_per_core() const { return element_steps / wall_s / threads; }
  [[nodiscard]] double body_steps_per_cpu_s() const { return body_steps / cpu_s; }
  void set_label(const std::string& text);
  void set_error(const std::string& text);
};

/// Seconds on the steady clock.
[[nodiscard]] double wall_clock_s();
/// CPU seconds of this process, all threads (user + system).
[[nodiscard]] double process_cpu_s();
/// Current resident set size in bytes (from /proc/self/statm).
[[nodiscard]] double current_rss_bytes();
/// Peak resident set size in bytes (getrusage).
[[nodiscard]] double peak_rss_bytes();

/// Candidate pairs in the simulation's neighbour lists (sphere–sphere + sphere–segment + segment–segment).
[[nodiscard]] std::uint64_t list_pairs(const engine::Simulation& sim);

/// Runs `work` in a forked child (isolated = true) or in this process, and returns its results.
/// A child that throws or dies gives one result with ok = 0 and the reason.
[[nodiscard]] std::vector<CaseResult> run_case(const std::function<std::vector<CaseResult>()>& work,
                                               bool isolated, char workload, const std::string& label,
                                               int threads);

}  // namespace winnow::bench
