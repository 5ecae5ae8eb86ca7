// SPDX-License-Identifier: MIT
#pragma once
// The job ledger: the jobs this server holds (queued or running here), their queue, and every
// change of a job's state (job_state.hpp says which may follow which). It is the one place that
// writes a job state into the journal. A job that ends here ends through finish(), which journals
// the state, writes the done claim and publishes the final status (and result) in that order; a
// request that is refused ends through reject(). It also keeps the finished ids for the retention.
// Thread-safe: the main thread and the workers share it.

#include "bus.hpp"
#include "server_support.hpp"

#include "winnow/archive/archive.hpp"
#include "winnow/experiment/experiment.hpp"
#include "winnow/server/job_queue.hpp"
#include "winnow/server/job_state.hpp"
#include "winnow/server/journal.hpp"
#include "winnow/server/request_mapping.hpp"
#include "winnow/server/server_config.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/logger.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stop_token>
#include <string>
#include <vector>

namespace winnow::server {

/// Why a job's run was asked to stop.
enum class StopReason : int { none = 0, cancel = 1, shutdown = 2, handover = 3 };

/// A job held here. The main thread asks it to stop (ask_stop), its worker settles how a stopped
/// job ends (settle); both under the job's own mutex, so a stop asked after the worker settled is
/// refused (the caller then finds the outcome in the journal) and the reason is never read half
/// written.
struct Job {
  std::string id;
  std::int32_t priority = 0;
  std::uint64_t sequence = 0;
  std::string owner;
  std::optional<experiment::ValidExperiment> config;  ///< set on acceptance or recovery
  std::string request_json;
  std::string config_json;
  std::string accepted_utc;
  std::string plan;  ///< JobLedger::plan_note(): the note of its queued and running statuses
  double elements = 0.0;  ///< kernels + straw segments (JobPlan::elements): the server's rate is per element-step
  std::int32_t attempt = 0;
  std::uint32_t round = 0;  ///< the election this server won (0 = not shared)
  /// Out of the queue while its election is re-opened (work stealing: an offered claim): no
  /// worker can take it. Main thread only (workers never see a withheld job).
  bool withheld = false;
  std::stop_source stop;
  std::atomic<JobState> state{JobState::queued};

  /// Asks the run to stop for `reason` (`note`: the reason published): a hand-over overrides any
  /// other (another server speaks for the job), a cancel overrides a shutdown, a shutdown only
  /// comes first. Requests the stop token. false when the worker has settled already.
  bool ask_stop(StopReason reason, const std::string& note) {
    std::lock_guard lock(m_stop_mutex);
    if (m_settled) return false;
    const bool stronger = reason == StopReason::handover ||
                          (reason == StopReason::cancel && m_stop_reason != StopReason::handover) ||
                          m_stop_reason == StopReason::none;
    if (stronger) {
      m_stop_reason = reason;
      m_stop_note = note;
    }
    stop.request_stop();
    return true;
  }
  [[nodiscard]] StopReason stop_reason() const {
    std::lock_guard lock(m_stop_mutex);
    return m_stop_reason;
  }
  /// The worker's last word on a stopped job: record(reason, note) runs under the job's mutex and
  /// ask_stop() is refused from then on.
  template <class Record>
  void settle(Record&& record) {
    std::lock_guard lock(m_stop_mutex);
    m_settled = true;
    record(m_stop_reason, m_stop_note);
  }

 private:
  mutable std::mutex m_stop_mutex;  ///< guards the three below
  StopReason m_stop_reason = StopReason::none;
  std::string m_stop_note;
  bool m_settled = false;
};

class JobLedger {
 public:
  JobLedger(const ServerConfig& config, Journal& journal, Bus& bus, spdlog::logger& log)
      : m_config(config), m_journal(journal), m_bus(bus), m_log(log) {}
  JobLedger(const JobLedger&) = delete;
  JobLedger& operator=(const JobLedger&) = delete;

  // --- a job arrives
  /// Accepts a valid job: its journal row is committed, only then is queued published and the job
  /// queued. `round` > 0: this server won the job's election (a row our journal holds unfinished
  /// or handed over is ours again). A re-delivery of an accepted job does nothing.
  void accept(const std::string& id, const nlohmann::json& request, const experiment::ValidExperiment& config,
              std::uint32_t round = 0, const std::string& note = {});
  /// Queues a job of our journal again after a restart (alone; with work sharing the server bids).
  /// A job whose runs ended with the server's death max_attempts times (entry.crashes) is failed
  /// instead, here and when an election gives it back (accept).
  void restore(const JournalEntry& entry, const experiment::ValidExperiment& config);
  /// Refuses a request: publishes rejected and keeps the id for the retention (`keep` false: the
  /// status is unregistered at once, for a key too long to hold). `won_round` > 0: this server
  /// won the job's election, so its done claim is the verdict every server follows.
  void reject(const std::string& id, const std::string& reason, std::uint32_t won_round = 0, bool keep = true);

  // --- the life of a job
  /// The next job to run, highest priority first; null when stop is requested. The job counts as
  /// running from the moment it leaves the queue (a drain waits for it) until stopped().
  [[nodiscard]] std::shared_ptr<Job> next(std::stop_token stop) {
    return m_queue.pop(stop, [&](const Job&) { ++m_running; });
  }
  /// queued → running: attempt + 1 in the journal, running published.
  void start(Job& job);
  /// Ends a job whose run was asked to stop (before it started, or the engine stopped): by its
  /// settled reason, cancelled, handed over or, for a shutdown, queued again. Returns the reason.
  StopReason end_stopped(Job& job);
  /// The worker is done with the job, whatever its outcome.
  void stopped(Job& job);
  /// The one way a held job ends here (done, failed, cancelled, handed_over): journals the state,
  /// then, unless handed over (another server speaks for it; our status is unregistered), writes
  /// the done claim and publishes the final status, with the result for done (`record`, archived
  /// at `archive_path`) and failed. The job is forgotten and kept for the retention.
  void finish(Job& job, JobState state, const std::string& reason, const archive::JobRecord* record = nullptr,
              const std::string& archive_path = {});
  /// running → queued: interrupted by shutdown; it runs again after a restart (or elsewhere).
  void requeue(Job& job, const std::string& reason);

  // --- asked from outside
  /// A client's cancel: a queued job is cancelled at once, a running one at the engine's next stop
  /// check. false when the job is not held here (or its worker has just recorded how it ended:
  /// the journal says).
  bool cancel(const std::string& id, const std::string& reason);
  /// A client's cancel of a job of our journal that is not held here and not finished (a drain
  /// interrupted it; it would run again after a restart): cancelled now.
  void cancel_row(const JournalEntry& entry, const std::string& reason);
  /// A cancel for a job not seen yet: applied if it is accepted later (at most 10 000 remembered),
  /// with owner_from_identity only if `writer` (its writer's identity) is the job's owner.
  void cancel_on_arrival(const std::string& id, const std::string& writer);
  /// Another server holds a job held here: a queued (or withheld) one is handed over at once, a running one
  /// stops at the engine's next check.
  void hand_over(Job& job, const std::string& reason);
  /// Work stealing: takes up to `count` jobs off the back of the queue for an offer (README
  /// "Several servers on one domain", offers). They stay held here (queued in the journal, counted
  /// by queued()) but no worker can start them until put_back(); a job a worker has taken is never
  /// among them.
  std::vector<std::shared_ptr<Job>> withhold(std::size_t count);
  /// A withheld job stays here (nobody took the offer): back into the queue.
  void put_back(const std::shared_ptr<Job>& job);
  /// Stops every job held here for shutdown (those taken by a worker but not started yet too);
  /// they stay queued in the journal.
  void interrupt_running();
  /// The state of a journal row whose job is not held here (nothing is published: another server
  /// speaks for it, or recovery republishes it).
  void set_row_state(const std::string& id, JobState state, const std::string& reason,
                     const std::string& archive_path = {});
  /// Writes every job held here (queued or running, with its attempts) into a journal renewed
  /// after damage; returns how many rows were written.
  std::size_t restore_journal();
  /// Republishes a finished row (status; result when done, from `record`) after a restart and
  /// keeps it for the rest of its retention.
  void republish(const JournalEntry& entry, const archive::JobRecord* record, Clock::time_point finished_at);

  // --- what it knows
  [[nodiscard]] std::shared_ptr<Job> find(const std::string& id) const;
  /// Every job held here (queued, withheld or running).
  [[nodiscard]] std::vector<std::shared_ptr<Job>> held() const;
  /// Jobs held here and not running: in the queue, or withheld for an offer.
  [[nodiscard]] std::size_t queued() const { return m_queue.size() + m_withheld.load(); }
  /// Jobs in the queue, that a free worker would start now.
  [[nodiscard]] std::size_t waiting() const { return m_queue.size(); }
  [[nodiscard]] int running() const { return m_running.load(); }
  [[nodiscard]] std::uint64_t done() const { return m_done.load(); }
  /// What a job will simulate and how long it should take here, as told on acceptance (the
  /// queued status's note): its preset, bodies, simulated time, steps and the wall time estimated
  /// from this server's rate (element-steps per second of its finished jobs).
  /// The rate is element-steps per second, measured over this server's finished jobs (a running
  /// mean, the last ones weighing most), or default_rate before the first.
  [[nodiscard]] std::string plan_note(const nlohmann::json& request, const JobPlan& plan) const;
  /// The estimate before any job finished here: the straw bed with its grain on one core of this
  /// machine (README "Performance", workload (c): 4.33 M element-steps/s).
  static constexpr double default_rate = 4.0e6;
  /// The ids of jobs finished before `limit`, taken off the retention list.
  [[nodiscard]] std::vector<std::string> expired(Clock::time_point limit);
  /// Whether the job is on the retention list (finished here, not expired yet).
  [[nodiscard]] bool retains(const std::string& id) const;

 private:
  void enqueue(const std::shared_ptr<Job>& job, const std::string& note);
  /// Out of the queue, or out of the withheld ones: true when no worker has the job.
  bool take_out(Job& job);
  /// The reason a job is failed after max_attempts runs that ended with the server's death.
  [[nodiscard]] std::string attempts_spent(const JournalEntry& entry) const;
  void publish_end(const Job& job, JobState state, const std::string& reason, const archive::JobRecord* record,
                   const std::string& archive_path);
  void forget(const std::string& id, Clock::time_point finished_at = Clock::now());

  const ServerConfig& m_config;
  Journal& m_journal;
  Bus& m_bus;
  spdlog::logger& m_log;
  JobQueue<Job> m_queue;
  mutable std::mutex m_mutex;  ///< guards the four below
  std::map<std::string, std::shared_ptr<Job>> m_jobs;                  ///< queued or running here
  std::deque<std::pair<Clock::time_point, std::string>> m_finished;    ///< for the retention, oldest first
  std::multiset<std::string> m_retained;                               ///< the ids in m_finished
  std::map<std::string, std::string> m_early_cancels;                  ///< cancels of ids not seen yet → their writer
  std::atomic<int> m_running{0};
  std::atomic<std::size_t> m_withheld{0};  ///< jobs out of the queue for an offer
  std::atomic<std::uint64_t> m_done{0};
  mutable std::mutex m_rate_mutex;  ///< guards the two below
  double m_rate = 0.0;              ///< element-steps/s, a running mean (0 = no job finished yet)
  std::uint64_t m_rated_jobs = 0;
};

}  // namespace winnow::server
