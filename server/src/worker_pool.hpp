// SPDX-License-Identifier: MIT
#pragma once
// The workers: threads that take the next job off the ledger's queue and run it (run_job on this
// thread with the job's stop token), stream its progress and curve onto the bus, archive a
// finished run through the one HDF5 thread and end the job through the ledger. With
// checkpoint_interval_s, a running job's state goes to `<archive_dir>/<id>.ckpt` (through the HDF5
// thread) every interval and when the job is stopped by a drain, shutdown or hand-over; the next
// run of the job (after a restart, a requeue, a takeover by a server sharing the folder) resumes
// from it, and it is removed once the job has ended (done and archived, cancelled, failed). Nothing a job
// throws leaves a worker (a journal or disk error would otherwise end the process through
// std::terminate): it fails that job, and the worker takes the next.

#include "bus.hpp"
#include "job_ledger.hpp"

#include "winnow/server/archive_thread.hpp"
#include "winnow/server/server_config.hpp"

#include <spdlog/logger.h>

#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

namespace winnow::server {

class WorkerPool {
 public:
  /// `versions`: the software versions archived with each job.
  /// `temporaries`: this server's folder for half-written archives.
  WorkerPool(const ServerConfig& config, JobLedger& ledger, Bus& bus, ArchiveThread& archive,
             const archive::TemporaryFolder& temporaries, std::string versions, spdlog::logger& log)
      : m_config(config), m_ledger(ledger), m_bus(bus), m_archive(archive), m_temporaries(temporaries),
        m_versions(std::move(versions)), m_log(log) {}
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  ~WorkerPool() { join(); }

  void start(int count);
  /// Idle workers leave; busy ones finish their job first.
  void request_stop();
  /// Waits for every worker to leave.
  void join() { m_threads.clear(); }

 private:
  void loop(std::stop_token stop);
  void run_one(Job& job);
  /// Archives a finished run; returns its path, or nullopt with `error` set when it cannot be kept
  /// (config.archive_retry_s spent) or `stopped` set when the job was asked to stop meanwhile.
  std::optional<std::string> archive(Job& job, const archive::JobRecord& record, std::string& error, bool& stopped);
  /// The job's checkpoint in the archive folder (`<id>.ckpt`), when there is one of this job that
  /// this build reads; logs which, or why it is not used (then it is removed).
  std::optional<engine::StateRecord> load_checkpoint(const Job& job);
  void remove_checkpoint(const Job& job);

  const ServerConfig& m_config;
  JobLedger& m_ledger;
  Bus& m_bus;
  ArchiveThread& m_archive;
  const archive::TemporaryFolder& m_temporaries;
  std::string m_versions;
  spdlog::logger& m_log;
  std::vector<std::jthread> m_threads;
};

}  // namespace winnow::server
