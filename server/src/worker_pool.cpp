// SPDX-License-Identifier: MIT
#include "worker_pool.hpp"

#include "server_support.hpp"

#include "winnow/config/experiment_json.hpp"
#include "winnow/server/job_runner.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>

namespace winnow::server {

namespace {

/// The engine's reports of one job, straight onto the bus (Cyclone's writers are thread-safe).
class BusSink final : public JobSink {
 public:
  BusSink(Bus& bus, const Job& job) : m_bus(bus), m_job(job) {}
  void on_progress(const ProgressReport& report) override {
    if (m_job.stop_reason() == StopReason::handover) return;  // another server speaks for it now
    m_bus.publish_status(m_job.id, JobState::running, m_job.plan, &report, m_job.attempt);
  }
  void on_points(std::uint32_t first_index, std::span<const double> t, std::span<const double> s) override {
    if (m_job.stop_reason() == StopReason::handover) return;
    m_bus.publish_points(m_job.id, first_index, t, s);
  }

 private:
  Bus& m_bus;
  const Job& m_job;
};

}  // namespace

void WorkerPool::start(int count) {
  for (int i = 0; i < count; ++i) {
    m_threads.emplace_back([this](std::stop_token stop) { loop(stop); });
  }
}

void WorkerPool::request_stop() {
  for (auto& thread : m_threads) thread.request_stop();
}

void WorkerPool::loop(std::stop_token stop) {
  while (auto job = m_ledger.next(stop)) {  // it counts as running from here
    run_one(*job);
    m_ledger.stopped(*job);
    m_bus.wake();  // the main loop may be draining and waiting for this
  }
}

void WorkerPool::run_one(Job& job) {
  if (job.stop_reason() != StopReason::none) {
    // Asked to stop between the queue and here (a shutdown; a hand-over): ended as asked, never
    // skipped without a word (a skipped job stayed queued in the journal with no final status).
    const StopReason reason = m_ledger.end_stopped(job);
    m_log.info("job {} stopped before it started ({})", job.id, reason == StopReason::shutdown ? "shutdown" : "asked");
    return;
  }
  m_ledger.start(job);
  const std::string started = utc_now();
  m_log.info("running job {} (attempt {})", job.id, job.attempt);
  BusSink sink(m_bus, job);
  try {
    RunOutcome outcome = run_job(*job.config, sink, job.stop.get_token(),
                                 std::chrono::duration<double>(m_config.status_interval_s));
    if (outcome.cancelled) {
      switch (m_ledger.end_stopped(job)) {
        case StopReason::handover:
          m_log.info("job {} stopped after {:.2f} s: handed over", job.id, outcome.record.wall_s);
          break;
        case StopReason::cancel:
          m_log.info("job {} cancelled after {:.2f} s", job.id, outcome.record.wall_s);
          break;
        case StopReason::shutdown:
        case StopReason::none:
          m_log.info("job {} interrupted by shutdown; stays queued", job.id);
          break;
      }
    } else {
      auto& record = outcome.record;
      record.job_id = job.id;
      record.request_json = job.request_json;
      record.crop_json = config::to_json(job.config->crop()).dump();
      record.settings_json = config::to_json(job.config->settings()).dump();
      record.server_id = m_config.server_id;
      record.versions = m_versions;
      record.accepted_utc = job.accepted_utc;
      record.started_utc = started;
      record.finished_utc = utc_now();
      std::string path;
      try {
        path = m_archive.run([&] { return archive::write_archive(m_config.archive_dir, record).string(); }).get();
      } catch (const archive::ArchiveExists& e) {
        // Never overwrite: the first archived result stands.
        path = archive::archive_path(m_config.archive_dir, job.id).string();
        m_log.warn("{}; keeping it", e.what());
      }
      path = std::filesystem::absolute(path).string();
      m_ledger.finish(job, JobState::done, "", &record, path);
      m_log.info("job {} done in {:.2f} s ({} steps, {:.0f} steps/s), t80 = {:.3f} s, archive {}", job.id,
                 record.wall_s, record.steps,
                 record.wall_s > 0 ? static_cast<double>(record.steps) / record.wall_s : 0.0, record.fit.t80_raw_s,
                 path);
    }
  } catch (const std::exception& e) {
    const std::string why = std::string("failed: ") + e.what();
    m_log.error("job {} {}", job.id, why);
    m_ledger.finish(job, JobState::failed, why);
  }
}

}  // namespace winnow::server
