// SPDX-License-Identifier: MIT
// The job ledger and the workers, white-box (issue 10, defect 6): a real journal (SQLite in a
// temporary folder) and a real bus (loopback DDS, its own domain id), no server around them.
//  - A job asked to stop while still queued is ended as asked when a worker takes it (before, a
//    cancelled one was skipped without a word: no final status, its row queued for ever, run
//    again after a restart). That is the state the old cancel left when a worker popped the job
//    between the stop reason and the queue removal.
//  - A job taken by a worker but not started yet is stopped by the drain's interrupt; a cancel
//    followed at once by the interrupt stays a cancel.
//  - Cancels racing the workers: a job accepted with idle workers and cancelled a few µs later,
//    hundreds of times; every one ends in the journal (cancelled, or done had its run won), none
//    stays queued, and the ledger counts nothing running at the end.
#include "job_ledger.hpp"
#include "worker_pool.hpp"

#include "winnow/msg/topics.hpp"
#include "winnow/server/request_mapping.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

namespace winnow::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// examples/jobs/tiny.json, the service tests' job, read from the source tree.
json tiny_job() {
  std::ifstream in(WINNOW_SOURCE_DIR "/examples/jobs/tiny.json");
  if (!in) throw std::runtime_error(WINNOW_SOURCE_DIR "/examples/jobs/tiny.json: cannot open");
  return json::parse(in);
}

struct Rig {
  explicit Rig(const std::string& name) {
    const char* domain = std::getenv("WINNOW_TEST_DOMAIN");
    config.domain_id = domain ? static_cast<std::uint32_t>(std::stoul(domain)) : 133;
    // In memory where there is a tmpfs: the journal's fsync would make each job take milliseconds.
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    config.archive_dir = base / ("winnow-ledger-test-" + name + "-" + std::to_string(getpid()));
    fs::remove_all(config.archive_dir);
    config.share_work = false;
    config.server_id = "ledger-test";
    msg::use_loopback_unless_configured();
    journal.emplace(config.resolved_journal_path());
    bus.emplace(config, log);
    ledger.emplace(config, *journal, *bus, log);
    request = tiny_job();
    request["settings"]["duration_s"] = 30.0;  // never done before its cancel
    Resolution r = resolve_request(request, {}, config);
    experiment = std::move(r.experiment);
  }
  ~Rig() {
    workers.reset();
    ledger.reset();
    bus.reset();
    journal.reset();
    fs::remove_all(config.archive_dir);
  }
  void start_workers(int count) {
    if (!temporaries) temporaries.emplace(config.archive_dir, "job_ledger_test");
    workers.emplace(config, *ledger, *bus, archive, *temporaries, "test", log);
    workers->start(count);
  }
  /// Waits until the ledger holds nothing and counts nothing running.
  bool settled(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (ledger->running() == 0 && ledger->queued() == 0) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  /// Until the ledger holds no job `id`: JobLedger::finish journals and publishes the end before it
  /// forgets the job, so the counts of settled() can read zero while a worker is between the two.
  bool forgotten(const std::string& id, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!ledger->find(id)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  ServerConfig config;
  spdlog::logger log{"test", std::make_shared<spdlog::sinks::null_sink_mt>()};
  std::optional<Journal> journal;
  std::optional<Bus> bus;
  std::optional<JobLedger> ledger;
  ArchiveThread archive;
  std::optional<archive::TemporaryFolder> temporaries;  ///< before the workers, which use it
  std::optional<WorkerPool> workers;
  json request;
  std::optional<experiment::ValidExperiment> experiment;
};

TEST(JobLedger, JobAskedToStopWhileQueuedIsEndedAsAsked) {
  Rig rig("asked");
  ASSERT_TRUE(rig.experiment);
  rig.ledger->accept("asked-1", rig.request, *rig.experiment);
  const auto job = rig.ledger->find("asked-1");
  ASSERT_TRUE(job);
  // The cancel's stop reason is set while the job is still in the queue; a worker then takes it.
  ASSERT_TRUE(job->ask_stop(StopReason::cancel, "cancelled: test"));
  rig.start_workers(1);
  ASSERT_TRUE(rig.settled(std::chrono::seconds(20))) << "running " << rig.ledger->running();
  EXPECT_TRUE(rig.forgotten("asked-1", std::chrono::seconds(20)));  // ended, not left held
  const auto row = rig.journal->find("asked-1");
  ASSERT_TRUE(row);
  EXPECT_EQ(row->state, JobState::cancelled) << to_string(row->state);
  EXPECT_EQ(row->reason, "cancelled: test");
  EXPECT_EQ(row->attempt, 0);  // never started
}

TEST(JobLedger, ShutdownOfAJobTakenButNotStartedRequeuesIt) {
  // interrupt_running() stops the jobs taken by a worker but not started too: such a job is
  // queued again at once, not run in full after the drain.
  Rig rig("shutdown");
  ASSERT_TRUE(rig.experiment);
  rig.ledger->accept("shutdown-1", rig.request, *rig.experiment);
  rig.ledger->interrupt_running();
  rig.start_workers(1);
  ASSERT_TRUE(rig.settled(std::chrono::seconds(20)));
  const auto row = rig.journal->find("shutdown-1");
  ASSERT_TRUE(row);
  EXPECT_EQ(row->state, JobState::queued);
  EXPECT_NE(row->reason.find("interrupted by server shutdown"), std::string::npos) << row->reason;
  EXPECT_EQ(row->attempt, 0);
}

TEST(JobLedger, CancelThenDrainInterruptEndsCancelled) {
  // A cancel of a running job, then at once the drain's interrupt (its timeout, or a second
  // SIGTERM), before the worker has seen either: the cancel stands. Before, the interrupt
  // overwrote the stop reason and the job was requeued, to run again after a restart.
  Rig rig("cancel-interrupt");
  ASSERT_TRUE(rig.experiment);
  rig.start_workers(1);
  rig.ledger->accept("interrupted-1", rig.request, *rig.experiment);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (rig.journal->find("interrupted-1")->state != JobState::running && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // inside run_experiment
  ASSERT_TRUE(rig.ledger->cancel("interrupted-1", "cancelled: then the drain"));
  rig.ledger->interrupt_running();
  ASSERT_TRUE(rig.settled(std::chrono::seconds(20)));
  const auto row = rig.journal->find("interrupted-1");
  EXPECT_EQ(row->state, JobState::cancelled) << to_string(row->state) << ": " << row->reason;
  EXPECT_EQ(row->reason, "cancelled: then the drain");
}

TEST(JobLedger, CancelsRacingTheWorkersAlwaysEndTheJob) {
  // Two idle workers wake on each accept; the cancel follows after a random 0–100 µs, so it lands
  // before, during and after a worker takes the job. The old cancel set the stop reason before
  // taking the job out of the queue: a worker popping in between skipped it silently.
  Rig rig("race");
  ASSERT_TRUE(rig.experiment);
  rig.start_workers(2);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> delay_ns(0, 100'000);
  constexpr int jobs = 1000;
  for (int i = 0; i < jobs; ++i) {
    const std::string id = "race-" + std::to_string(i);
    rig.ledger->accept(id, rig.request, *rig.experiment);
    const auto until = std::chrono::steady_clock::now() + std::chrono::nanoseconds(delay_ns(rng));
    while (std::chrono::steady_clock::now() < until) {
    }
    ASSERT_TRUE(rig.ledger->cancel(id, "cancelled: race")) << id;
    // Let the workers finish the cancelled runs before the next pair (one at a time is the race).
    ASSERT_TRUE(rig.settled(std::chrono::seconds(20))) << id << ": running " << rig.ledger->running();
  }
  int cancelled = 0, other = 0;
  for (const auto& row : rig.journal->all()) {
    if (row.state == JobState::cancelled) {
      ++cancelled;
    } else {
      ++other;
      ADD_FAILURE() << row.job_id << " ended " << to_string(row.state) << " (attempt " << row.attempt << ")";
    }
  }
  EXPECT_EQ(cancelled, jobs);
  EXPECT_EQ(other, 0);
}

}  // namespace
}  // namespace winnow::server
