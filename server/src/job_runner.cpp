// SPDX-License-Identifier: MIT
#include "winnow/server/job_runner.hpp"

#include "winnow/analysis/curve_summary.hpp"

#include <cmath>
#include <limits>

namespace winnow::server {

namespace {

using Clock = std::chrono::steady_clock;

// Collects the engine's callbacks and forwards them to the sink at most once per interval.
class RateLimitedObserver final : public experiment::ExperimentObserver {
 public:
  RateLimitedObserver(JobSink& sink, std::chrono::duration<double> interval, archive::JobRecord& record,
                      const Checkpointing& checkpoints)
      : m_sink(sink), m_interval(interval), m_record(record), m_checkpoints(checkpoints), m_start(Clock::now()),
        m_last_checkpoint(m_start) {}

  bool checkpoint_due() override {
    return m_checkpoints.interval_s > 0.0 && m_checkpoints.write &&
           Clock::now() - m_last_checkpoint >= std::chrono::duration<double>(m_checkpoints.interval_s);
  }
  bool checkpoint_on_stop() const override {
    return m_checkpoints.interval_s > 0.0 && m_checkpoints.write && m_checkpoints.keep_on_stop &&
           m_checkpoints.keep_on_stop();
  }
  void on_checkpoint(const engine::StateRecord& checkpoint) override {
    m_checkpoints.write(checkpoint);
    m_last_checkpoint = Clock::now();
  }

  void on_progress(const experiment::Progress& progress) override {
    m_last = progress;
    if (Clock::now() - m_last_report >= m_interval) flush();
  }
  void on_samples(std::span<const experiment::CurvePoint> points) override {
    for (const auto& p : points) {
      m_record.t_s.push_back(p.t_s);
      m_record.fraction.push_back(p.fraction);
    }
  }
  void on_snapshot(const engine::Snapshot& snapshot) override {
    archive::SnapshotRecord s;
    s.time_s = snapshot.time_s;
    s.box_z_m = snapshot.box_z_m;
    for (const auto& p : snapshot.sphere_positions) s.sphere_positions_m.push_back({p.x(), p.y(), p.z()});
    s.sphere_radii_m = snapshot.sphere_radii_m;
    s.straw_offsets.push_back(0);
    for (const auto& straw : snapshot.straw_nodes) {
      for (const auto& p : straw) s.straw_nodes_m.push_back({p.x(), p.y(), p.z()});
      s.straw_offsets.push_back(s.straw_nodes_m.size());
    }
    m_record.snapshots.push_back(std::move(s));
  }

  void flush() {
    m_last_report = Clock::now();
    const double wall = std::chrono::duration<double>(m_last_report - m_start).count();
    ProgressReport report;
    report.phase = experiment::to_string(m_last.phase);
    report.progress = m_last.fraction_done;
    report.simulated_s = m_last.simulated_s;
    report.separated_fraction = m_last.separated_fraction;
    report.steps = m_last.steps;
    report.wall_s = wall;
    report.eta_s = m_last.fraction_done > 1e-6 ? wall * (1.0 - m_last.fraction_done) / m_last.fraction_done : -1.0;
    if (m_sent < m_record.t_s.size()) {
      const std::size_t n = m_record.t_s.size() - m_sent;
      m_sink.on_points(static_cast<std::uint32_t>(m_sent), std::span(m_record.t_s).subspan(m_sent, n),
                       std::span(m_record.fraction).subspan(m_sent, n));
      m_sent = m_record.t_s.size();
    }
    m_sink.on_progress(report);
  }

  [[nodiscard]] double wall_s() const { return std::chrono::duration<double>(Clock::now() - m_start).count(); }

 private:
  JobSink& m_sink;
  std::chrono::duration<double> m_interval;
  archive::JobRecord& m_record;
  const Checkpointing& m_checkpoints;
  Clock::time_point m_start, m_last_checkpoint;
  Clock::time_point m_last_report{};
  experiment::Progress m_last{};
  std::size_t m_sent = 0;
};

double or_nan(const std::optional<double>& x) { return x ? *x : std::numeric_limits<double>::quiet_NaN(); }

// One model's fit as the archive keeps it; no fit (the curve could not be fitted) is all NaN.
void set_model_fit(archive::ModelFitRecord& record, const std::optional<analysis::CurveFit>& fit,
                   const std::string& why_none) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const analysis::CurveFit f = fit.value_or(analysis::CurveFit{});
  record.a = fit ? f.a : nan;
  record.b = fit ? f.b : nan;
  record.a_stderr = fit ? f.a_stderr : nan;
  record.b_stderr = fit ? f.b_stderr : nan;
  record.r2 = fit ? f.r2 : nan;
  record.rmse = fit ? f.rmse : nan;
  record.t50_fit_s = or_nan(f.t50_fit_s);
  record.t80_fit_s = or_nan(f.t80_fit_s);
  record.t90_fit_s = or_nan(f.t90_fit_s);
  record.converged = fit && f.converged;
  record.message = fit ? f.message : why_none;
}

}  // namespace

archive::FitRecord fit_record(const std::vector<double>& t_s, const std::vector<double>& fraction) {
  // The whole curve, as winnow-run summarises it (fit_curve handles t = 0: S = 0, zero derivatives).
  const analysis::CurveSummary summary = analysis::summarize_curve(t_s, fraction);
  archive::FitRecord fit;
  set_model_fit(fit, summary.weibull, summary.message);
  set_model_fit(fit.logistic, summary.logistic, summary.message);
  fit.t50_raw_s = or_nan(summary.t50_raw_s);
  fit.t80_raw_s = or_nan(summary.t80_raw_s);
  fit.t90_raw_s = or_nan(summary.t90_raw_s);
  return fit;
}

RunOutcome run_job(const experiment::ValidExperiment& checked, JobSink& sink, std::stop_token stop,
                   std::chrono::duration<double> report_interval, const Checkpointing& checkpoints) {
  const experiment::ExperimentConfig& config = checked;
  RunOutcome outcome;
  auto& record = outcome.record;
  RateLimitedObserver observer(sink, report_interval, record, checkpoints);
  const experiment::ExperimentResult result =
      experiment::run_experiment(checked, observer, stop, checkpoints.resume_from);
  // The result's curve is authoritative (the increments are the same points).
  record.t_s.clear();
  record.fraction.clear();
  for (const auto& p : result.curve) {
    record.t_s.push_back(p.t_s);
    record.fraction.push_back(p.fraction);
  }
  observer.flush();
  for (const auto& pass : result.straw_passed) {
    archive::StrawPassRecord p;
    p.t_s = pass.t_s;
    p.mass_kg = pass.mass_kg;
    p.position_m = {pass.position_m.x(), pass.position_m.y(), pass.position_m.z()};
    p.axis = {pass.axis.x(), pass.axis.y(), pass.axis.z()};
    p.tilt_rad = pass.tilt_rad;
    p.max_bend_rad = pass.max_bend_rad;
    p.end_on = pass.end_on;
    record.straw_passed.push_back(p);
  }
  record.straw_end_on_max_tilt_rad = result.straw_passage.end_on_max_tilt_rad;
  record.seed = config.settings.seed;
  record.wall_s = observer.wall_s();
  record.steps = result.steps;
  record.dt_s = result.dt_s;
  record.released_grain_mass_kg = result.released_grain_mass_kg;
  record.straw_mass_kg = result.straw_mass_kg;
  record.grain_count = result.grain_count;
  record.straw_count = result.straw_count;
  record.reached_stop_fraction = result.reached_stop_fraction;
  record.settle_s = result.settle_s;
  record.settle_capped = result.settle_capped;
  record.settle_kinetic_energy_per_body_j = result.settle_kinetic_energy_per_body_j;
  record.bed_height_m = result.bed.height_m;
  record.bed_solid_fraction = result.bed.solid_fraction;
  record.bed_kinetic_energy_j = result.bed.kinetic_energy_j;
  record.bed_mean_abs_cos_vertical = result.bed.mean_abs_cos_vertical;
  record.bed_box_z_m = result.bed.box_z_m;
  outcome.cancelled = result.cancelled;
  if (!outcome.cancelled) record.fit = fit_record(record.t_s, record.fraction);
  return outcome;
}

}  // namespace winnow::server
