// SPDX-License-Identifier: MIT
// The journal at start (recover), its rebuild from the archive folder when it was damaged, its
// renewal while serving, and the check of a finished archive (server_impl.hpp).
#include "server_impl.hpp"

#include "winnow/config/experiment_json.hpp"

#include <filesystem>

namespace winnow::server {

using nlohmann::json;
namespace fs = std::filesystem;

bool Server::Impl::archived(const std::string& id) {
  const fs::path file = archive::archive_path(m_config.archive_dir, id);
  if (!fs::exists(file)) return false;
  // Read on the one HDF5 thread. A file of the name is not a result until it opens and holds the
  // job's curve and fit (a truncated copy, a crash of a foreign writer, garbage): that job runs,
  // and its worker moves the file aside before archiving (WorkerPool::archive).
  const auto problem = m_archive.run([&] { return archive::finished_archive_problem(file, id); }).get();
  if (problem) m_log->warn("job {}: {} is not a finished archive ({}); the job runs", id, file.string(), *problem);
  return !problem;
}

void Server::Impl::rebuild_journal() {
  m_log->error("journal {} was damaged ({}): moved aside to {}; a new journal is rebuilt from the archive folder {}",
               fs::absolute(m_config.resolved_journal_path()).string(), m_journal.damage(),
               fs::absolute(m_journal.moved_aside()).string(), fs::absolute(m_config.archive_dir).string());
  std::size_t rebuilt = 0, unreadable = 0;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(m_config.archive_dir, error)) {
    const fs::path file = entry.path();
    if (file.extension() != ".h5" || !entry.is_regular_file(error)) continue;
    const std::string id = file.stem().string();
    const auto record = m_archive.run([&]() -> std::optional<archive::JobRecord> {
      if (archive::finished_archive_problem(file, id)) return std::nullopt;
      return archive::read_archive(file);
    }).get();
    if (!record) {
      ++unreadable;
      continue;
    }
    const json config{{"crop", json::parse(record->crop_json.empty() ? "{}" : record->crop_json, nullptr, false)},
                      {"settings", json::parse(record->settings_json.empty() ? "{}" : record->settings_json, nullptr, false)}};
    const auto finished = fs::last_write_time(file, error);
    const auto finished_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::file_clock::to_sys(finished).time_since_epoch()).count();
    if (m_journal.record_archived(id, record->request_json, config.dump(), fs::absolute(file).string(), finished_ns)) {
      ++rebuilt;
    }
  }
  m_log->warn("journal rebuilt: {} done job(s) from finished archives; {} .h5 file(s) that are not finished "
              "archives left as they are", rebuilt, unreadable);
}

void Server::Impl::renew_journal() {
  m_journal.renew();
  // The jobs held first, at once: a worker's state change between the renewal and its row's
  // return is lost (the row is written with the state it had) — microseconds, not the archive scan.
  const std::size_t held = m_ledger.restore_journal();
  rebuild_journal();
  for (const auto& [id, set] : m_admission.crop_sets()) m_journal.put_crop_set(id, set.dump());
  const std::size_t sets = m_admission.crop_sets().size();
  m_log->warn("journal renewed while serving: {} queued or running job(s) and {} crop set(s) written again; the "
              "failed and cancelled jobs of the retention are not in it (their statuses stand on the bus)", held, sets);
}

void Server::Impl::recover() {
  const std::size_t stale = archive::remove_stale_temporaries(m_config.archive_dir);
  if (stale > 0) m_log->warn("removed {} half-written archive file(s) left by a crash of their writer", stale);
  if (!m_journal.moved_aside().empty()) {
    rebuild_journal();
    // Queued and running jobs of the damaged journal are not in the archive: a client still
    // running delivers its request again (transient-local), and it is accepted afresh.
    m_log->warn("jobs that were queued or running are accepted again when their client's request arrives");
  }
  for (const auto& [id, text] : m_journal.crop_sets()) {
    try {
      m_admission.restore_crop_set(id, json::parse(text));
    } catch (const std::exception&) {
      m_log->warn("journal: crop set {} is not valid JSON; ignored", id);
    }
  }
  const auto retention_ns = static_cast<std::int64_t>(m_config.retention_s * 1e9);
  std::size_t requeued = 0;
  for (auto& entry : m_journal.all()) {
    const bool unfinished = entry.state == JobState::queued || entry.state == JobState::running;
    const fs::path archive_file = archive::archive_path(m_config.archive_dir, entry.job_id);
    if (unfinished && archived(entry.job_id)) {
      // Crashed between archiving and journalling (or the journal could not be written: a full
      // disk): the archive is the result.
      entry.state = JobState::done;
      entry.archive_path = fs::absolute(archive_file).string();
      m_ledger.set_row_state(entry.job_id, JobState::done, "", entry.archive_path);
    }
    const std::int64_t age_ns = unix_ns() - entry.updated_unix_ns;
    std::optional<archive::JobRecord> record;
    if (entry.state == JobState::done && age_ns <= retention_ns) {
      try {
        record = m_archive.run([&] { return archive::read_archive(entry.archive_path); }).get();
      } catch (const std::exception& e) {
        m_log->warn("cannot republish result of {}: {}", entry.job_id, e.what());
        // Its file is there but no archive (damaged since): the result is lost, so the job runs
        // again; the damaged file is kept aside. A missing file (a moved folder) is left alone.
        if (fs::path(entry.archive_path) == fs::absolute(archive_file) && fs::exists(archive_file)) {
          auto aside = m_archive.run([&] { return archive::move_aside_corrupt(m_config.archive_dir, entry.job_id); });
          try {
            m_log->warn("job {}: its archive is damaged; moved aside to {}; the job runs again", entry.job_id,
                        aside.get().string());
            entry.state = JobState::queued;
            m_ledger.set_row_state(entry.job_id, JobState::queued, "its archive was damaged; runs again");
          } catch (const std::exception& move_error) {
            m_log->error("job {}: {}", entry.job_id, move_error.what());
          }
        }
      }
    }
    if (entry.state == JobState::running) {
      // Its run ended with this server's death (SIGKILL, out of memory, a crash): counted, so a
      // job that kills its server is failed after max_attempts such runs (the ledger does it).
      // A journal that cannot be written now (a full disk) counts it in memory only.
      try {
        entry.crashes = m_journal.note_crash(entry.job_id);
      } catch (const std::exception& e) {
        entry.crashes += 1;
        m_log->error("journal: cannot count the crash of job {}: {}", entry.job_id, e.what());
      }
      entry.state = JobState::queued;
      m_log->warn("job {}: its run {} ended with the server ({} of max_attempts = {})", entry.job_id, entry.attempt,
                  entry.crashes, m_config.max_attempts);
    }
    if (entry.state == JobState::queued) {
      std::optional<experiment::ValidExperiment> experiment_config;
      try {
        experiment_config = config::experiment_from_json(json::parse(entry.config_json));
      } catch (const std::exception& e) {
        Job job;
        job.id = entry.job_id;
        job.attempt = entry.attempt;
        m_ledger.finish(job, JobState::failed,
                        std::string("failed: journal holds an unreadable configuration: ") + e.what());
        continue;
      }
      ++requeued;
      if (!m_config.share_work) {
        m_ledger.restore(entry, *experiment_config);
        continue;
      }
      // Another server may have taken it over while we were down: run it only if we win it again.
      json request = json::object();
      try {
        request = json::parse(entry.request_json);
      } catch (const std::exception&) {
      }
      m_sharing.offer(entry.job_id, request, *experiment_config, true);
      continue;
    }
    // Finished: republish the final status (and result) while inside the retention. A job
    // another server took over is that server's to publish.
    if (entry.state == JobState::handed_over) continue;
    if (age_ns > retention_ns) continue;
    m_ledger.republish(entry, record ? &*record : nullptr, Clock::now() - std::chrono::nanoseconds(age_ns));
  }
  if (requeued > 0) {
    m_log->info("{} {} unfinished job(s) from the journal", m_config.share_work ? "bidding again for" : "requeued",
                requeued);
  }
}

}  // namespace winnow::server
