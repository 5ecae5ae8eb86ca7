// SPDX-License-Identifier: MIT
#include "worker_pool.hpp"

#include "server_support.hpp"

#include "winnow/archive/checkpoint.hpp"
#include "winnow/config/experiment_json.hpp"
#include "winnow/server/job_runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>

namespace winnow::server {

namespace fs = std::filesystem;

namespace {

fs::path checkpoint_path(const ServerConfig& config, const std::string& job_id) {
  return config.archive_dir / (job_id + ".ckpt");
}

/// The engine's reports of one job, straight onto the bus (Cyclone's writers are thread-safe).
class BusSink final : public JobSink {
 public:
  BusSink(Bus& bus, const Job& job) : m_bus(bus), m_job(job) {}
  void on_progress(const ProgressReport& report) override {
    if (m_job.stop_reason() == StopReason::handover) return;  // another server speaks for it now
    m_bus.publish_status(m_job.id, m_job.owner, JobState::running, m_job.plan, &report, m_job.attempt);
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
    try {
      run_one(*job);
    } catch (const std::exception& e) {
      // run_one ends every job it can; what still escapes (the bus, the ledger) fails this job only.
      m_log.error("job {}: {}; failed, the worker goes on", job->id, e.what());
      try {
        m_ledger.finish(*job, JobState::failed, std::string("failed: server error: ") + e.what());
      } catch (...) {
      }
    } catch (...) {
      m_log.error("job {}: an exception of unknown type; the worker goes on", job->id);
    }
    m_ledger.stopped(*job);
    m_bus.wake();  // the main loop may be draining and waiting for this
  }
}

std::optional<std::string> WorkerPool::archive(Job& job, const archive::JobRecord& record, std::string& error,
                                               bool& stopped) {
  using namespace std::chrono_literals;
  const fs::path final_path = archive::archive_path(m_config.archive_dir, job.id);
  const auto deadline = Clock::now() + from_seconds(m_config.archive_retry_s);
  auto delay = Clock::duration(1s);
  int moved_aside = 0;
  for (int attempt = 1;; ++attempt) {
    try {
      return m_archive.run([&] { return archive::write_archive(m_config.archive_dir, record, &m_temporaries).string(); })
          .get();
    } catch (const archive::ArchiveExists& e) {
      // Never overwrite: a finished archive of this job stands (another run's, a server sharing
      // the folder). A file of the name that is not one (truncated, garbage) is moved aside,
      // kept, and this run's result takes the name.
      const auto problem = m_archive.run([&] { return archive::finished_archive_problem(final_path, job.id); }).get();
      if (!problem) {
        m_log.warn("{}; keeping it", e.what());
        return final_path.string();
      }
      if (moved_aside++ < 3) {
        try {
          const fs::path aside = m_archive.run([&] { return archive::move_aside_corrupt(m_config.archive_dir, job.id); }).get();
          m_log.warn("job {}: {} is not a finished archive ({}); moved aside to {}", job.id, final_path.string(), *problem,
                     aside.string());
          continue;
        } catch (const std::exception& move_error) {
          error = move_error.what();
        }
      } else {
        error = final_path.string() + " keeps reappearing and is not a finished archive: " + *problem;
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
    // A full or failing disk (ENOSPC, EIO, a failed fsync): the result is kept here, in memory,
    // and written again from scratch later. Only when archive_retry_s is spent is it given up.
    if (Clock::now() + delay > deadline) {
      error = "cannot archive the result after " + std::to_string(attempt) + " attempt(s) in " +
              std::to_string(static_cast<int>(m_config.archive_retry_s)) + " s (archive_retry_s): " + error;
      return std::nullopt;
    }
    const double seconds = std::chrono::duration<double>(delay).count();
    const std::string why = "archive failed (" + shown(error, 300) + "); the result is kept in memory and archived " +
                            "again in " + std::to_string(static_cast<int>(seconds)) + " s";
    m_log.warn("job {}: {} (attempt {})", job.id, why, attempt);
    ProgressReport report;
    report.phase = "archiving";
    report.progress = 1.0;
    m_bus.publish_status(job.id, job.owner, JobState::running, why, &report, job.attempt);
    const auto until = Clock::now() + delay;
    const std::stop_token stop = job.stop.get_token();
    while (Clock::now() < until && !stop.stop_requested()) std::this_thread::sleep_for(50ms);
    if (stop.stop_requested()) {
      stopped = true;
      return std::nullopt;
    }
    delay = std::min<Clock::duration>(2 * delay, 30s);
  }
}

std::optional<engine::StateRecord> WorkerPool::load_checkpoint(const Job& job) {
  const fs::path path = checkpoint_path(m_config, job.id);
  std::error_code ignored;
  if (!fs::exists(path, ignored)) {
    if (job.attempt > 1) m_log.info("job {}: no checkpoint at {}; starts from the beginning", job.id, path.string());
    return std::nullopt;
  }
  try {
    engine::StateRecord record = m_archive.run([&] { return archive::read_checkpoint(path); }).get();
    const auto at = experiment::check_checkpoint(*job.config, record);
    m_log.info("job {} resumes from its checkpoint {}: {}, step {}, t = {:.3f} s", job.id, path.string(),
               experiment::to_string(at.phase), at.steps, at.simulated_s);
    return record;
  } catch (const std::exception& e) {
    m_log.warn("job {}: checkpoint {} is not used ({}); starts from the beginning", job.id, path.string(),
               shown(e.what(), 400));
    remove_checkpoint(job);
    return std::nullopt;
  }
}

void WorkerPool::remove_checkpoint(const Job& job) {
  std::error_code error;
  if (fs::remove(checkpoint_path(m_config, job.id), error)) {
    try {
      archive::sync_folder(m_config.archive_dir);
    } catch (const std::exception& e) {
      m_log.warn("job {}: {}", job.id, e.what());
    }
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
  // Checkpoints (README "Checkpoints of a running job"): written through the HDF5 thread.
  Checkpointing checkpoints;
  std::optional<engine::StateRecord> resume;
  const fs::path checkpoint_file = checkpoint_path(m_config, job.id);
  if (m_config.checkpoint_interval_s > 0.0) {
    resume = load_checkpoint(job);
    checkpoints.interval_s = m_config.checkpoint_interval_s;
    checkpoints.resume_from = resume ? &*resume : nullptr;
    checkpoints.keep_on_stop = [&job] {
      const StopReason why = job.stop_reason();
      return why == StopReason::shutdown || why == StopReason::handover;
    };
    checkpoints.write = [&](const engine::StateRecord& record) {
      const auto start = Clock::now();
      try {
        const auto bytes = m_archive.run([&] {
          return archive::write_checkpoint(checkpoint_file, record, m_temporaries.path());
        }).get();
        m_log.debug("job {}: checkpoint at step {} ({:.1f} MB in {:.0f} ms)", job.id,
                    record.scalar<std::uint64_t>("engine.steps"), 1e-6 * static_cast<double>(bytes),
                    1e3 * std::chrono::duration<double>(Clock::now() - start).count());
      } catch (const std::exception& e) {
        // The run goes on; the checkpoint before (if any) is still whole.
        m_log.warn("job {}: checkpoint not written: {}", job.id, shown(e.what(), 400));
      }
    };
  }
  try {
    const auto run = [&] {
      return run_job(*job.config, sink, job.stop.get_token(), std::chrono::duration<double>(m_config.status_interval_s),
                     checkpoints);
    };
    RunOutcome outcome;
    try {
      outcome = run();
    } catch (const engine::InvalidState& e) {
      // The engine's part of the checkpoint does not restore (checked before any step).
      if (checkpoints.resume_from == nullptr) throw;
      m_log.warn("job {}: checkpoint {} is not used ({}); starts from the beginning", job.id, checkpoint_file.string(),
                 shown(e.what(), 400));
      remove_checkpoint(job);
      checkpoints.resume_from = nullptr;
      outcome = run();
    }
    if (outcome.cancelled) {
      switch (m_ledger.end_stopped(job)) {
        case StopReason::handover:
          m_log.info("job {} stopped after {:.2f} s: handed over", job.id, outcome.record.wall_s);
          break;
        case StopReason::cancel:
          m_log.info("job {} cancelled after {:.2f} s", job.id, outcome.record.wall_s);
          remove_checkpoint(job);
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
      std::string error;
      bool stopped = false;
      const auto archived = archive(job, record, error, stopped);
      if (!archived) {
        if (stopped) {
          // Asked to stop while its archive was retried: a cancel cancels; a shutdown leaves it
          // queued (it runs again: nothing was kept).
          m_ledger.end_stopped(job);
        } else {
          m_log.error("job {} failed: {}", job.id, error);
          m_ledger.finish(job, JobState::failed, "failed: " + error);
          remove_checkpoint(job);
        }
        return;
      }
      remove_checkpoint(job);  // the archive holds the result now
      const std::string path = std::filesystem::absolute(*archived).string();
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
    remove_checkpoint(job);  // it would fail the same way again
  }
}

}  // namespace winnow::server
