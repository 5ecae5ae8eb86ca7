// SPDX-License-Identifier: MIT
#pragma once
// Runs one experiment on the calling thread and turns what the engine reports into plain values:
// progress reports and curve increments at a bounded rate (at most one of each per
// report_interval of wall time, plus the last), and at the end an archive::JobRecord with the
// curve, its summary (analysis::summarize_curve) and the snapshots. Knows the engine, not DDS.

#include "winnow/archive/archive.hpp"
#include "winnow/experiment/experiment.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <stop_token>
#include <string>

namespace winnow::server {

struct ProgressReport {
  std::string phase;          ///< filling | settling | agitating | separating | done
  double progress = 0.0;      ///< 0..1 of the run's simulated time
  double simulated_s = 0.0;
  double separated_fraction = 0.0;
  std::uint64_t steps = 0;
  double wall_s = 0.0;
  double eta_s = -1.0;        ///< < 0 = unknown
};

class JobSink {
 public:
  virtual ~JobSink() = default;
  virtual void on_progress(const ProgressReport& report) = 0;
  /// New curve points; first_index numbers the first of them in the whole curve.
  virtual void on_points(std::uint32_t first_index, std::span<const double> t_s, std::span<const double> fraction) = 0;
};

struct RunOutcome {
  bool cancelled = false;
  archive::JobRecord record;  ///< curve, fit, straw passes, snapshots, counts, wall time
};

/// The checkpoints of a run (experiment.hpp "Checkpoints"): how often, where they go, and the one
/// to go on from.
struct Checkpointing {
  double interval_s = 0.0;  ///< wall time between checkpoints (at the end of a sample interval); 0 = none
  /// Writes one; what goes wrong is the writer's to report, the run goes on.
  std::function<void(const engine::StateRecord&)> write;
  /// Asked when the run stops early: whether to write where it stopped (a drain, not a cancel).
  std::function<bool()> keep_on_stop;
  const engine::StateRecord* resume_from = nullptr;  ///< a checkpoint of this job (check_checkpoint passed)
};

/// Throws what run_experiment throws (std::bad_alloc, the engine's own checks, a checkpoint that
/// does not restore: engine::InvalidState, …). A resumed run's record holds the whole curve and
/// every snapshot; its wall_s is this run's alone.
RunOutcome run_job(const experiment::ValidExperiment& checked, JobSink& sink, std::stop_token stop,
                   std::chrono::duration<double> report_interval, const Checkpointing& checkpoints = {});

/// The curve's summary (analysis::summarize_curve, as winnow-run reports it): both model fits and
/// the raw t_0.5, t_0.8, t_0.9; NaN where a value is not defined. Never throws.
archive::FitRecord fit_record(const std::vector<double>& t_s, const std::vector<double>& fraction);

}  // namespace winnow::server
