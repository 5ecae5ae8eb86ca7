// SPDX-License-Identifier: MIT
#pragma once
// Server::Impl: the server's state and the rooms it owns, shared by the files that implement it:
//   server.cpp           construction, run() with its one main loop, signals and the drain
//   server_identity.cpp  the check that no other server on the domain has our id
//   server_arrivals.cpp  requests, crop sets and cancels as they arrive
//   server_sharing.cpp   the other servers' claims and the elections
//   server_recovery.cpp  the journal at start (recover), its rebuild and renewal, finished archives
// The main loop takes what arrives on the bus and hands it to the room that owns it:
//   bus.hpp          the DDS entities and every publish
//   admission.hpp    the verdict on a request (and the crop sets)
//   work_sharing.hpp the claims, bids and elections among servers
//   job_ledger.hpp   the jobs held here and every change of their state (job_state.hpp)
//   worker_pool.hpp  the threads that run them
// request_mapping.cpp (JSON → config) and job_runner.cpp (engine → plain reports) are the only
// places that look inside the engine's types.
#include "winnow/server/server.hpp"

#include "admission.hpp"
#include "bus.hpp"
#include "instance_lock.hpp"
#include "job_ledger.hpp"
#include "server_support.hpp"
#include "work_sharing.hpp"
#include "worker_pool.hpp"

#include "winnow/archive/archive.hpp"
#include "winnow/server/archive_thread.hpp"
#include "winnow/server/journal.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <tuple>

namespace winnow::server {

/// How long a starting server listens for another one with its id before it serves: the same
/// discovery time WorkSharing allows for the other servers' claims to arrive.
inline constexpr std::chrono::milliseconds identity_check{1000};
/// The exit status of a server that refused to serve because its id is taken (not 3, a fault:
/// restarting does not help, so deploy/winnowd.service does not restart on it).
inline constexpr int exit_duplicate_id = 4;

/// Runs the handler of one sample (`what` names it: "request <id>"). Whatever the handler throws
/// is that sample's problem, never the server's: it is logged in one line and returned (nullopt
/// when the handler returned normally), and the main loop goes on with the next sample.
template <class Fn>
std::optional<std::string> guarded(spdlog::logger& log, std::string_view what, Fn&& fn) noexcept {
  std::string error;
  try {
    fn();
    return std::nullopt;
  } catch (const std::exception& e) {
    error = shown(e.what(), 300);
  } catch (...) {
    error = "an exception of unknown type";
  }
  try {
    log.error("{}: {}; dropped, the server goes on", what, error);
  } catch (...) {
  }
  return error;
}

struct Server::Impl {
  explicit Impl(ServerConfig c);
  ~Impl();
  int run();
  void request_stop() {
    m_stop_requested = true;
    m_bus.wake();
  }

  // --- declared in the order they are built; the journal and the DDS entities outlive the rooms
  ServerConfig m_config;
  sigset_t m_signals;  ///< blocked before any thread exists (Cyclone's threads inherit the mask)
  InstanceLock m_lock;  ///< this server's journal and log, before either is opened
  std::shared_ptr<spdlog::logger> m_log;
  std::string m_versions;
  std::atomic<LifecycleState> m_state{LifecycleState::configuring};
  Journal m_journal;
  archive::TemporaryFolder m_temporaries;  ///< this process's half-written archives
  ArchiveThread m_archive;
  Bus m_bus;
  Admission m_admission;
  JobLedger m_ledger;
  WorkSharing m_sharing;
  WorkerPool m_workers;
  std::atomic<bool> m_stop_requested{false};
  std::atomic<int> m_last_signal{0};
  std::jthread m_signal_thread;
  /// Samples seen of each other process with our server id (README "duplicate server ids").
  std::map<std::tuple<std::int64_t, std::string, std::int64_t>, int> m_namesakes;
  std::set<std::tuple<std::int64_t, std::string, std::int64_t>> m_reported;  ///< younger namesakes logged
  bool m_must_step_back = false;  ///< an older server has our id: we refuse to serve
  bool m_serving = false;         ///< past the identity check: a namesake's sample no longer stops us
  int m_info_free = -1;           ///< the free workers our last ServerInfo announced
  Clock::time_point m_info_at{};  ///< when it was published

  void recover();
  /// After a damaged journal was moved aside: a done row for each finished archive in the folder.
  void rebuild_journal();
  /// The journal was found damaged while serving (Journal::damaged()): moved aside, and the new
  /// one holds the archive folder's done jobs, the jobs held here and the crop sets.
  void renew_journal();
  /// The journal's row of a job; a journal found damaged by the lookup is renewed first
  /// (renew_journal()), so the request is answered against the new one.
  std::optional<JournalEntry> journal_row(const std::string& id);
  /// Whether `id` has a finished archive here; a file of its name that is not one is logged.
  bool archived(const std::string& id);
  /// `writer`: the identity of the request's writer (Bus::writer_identity; "" when
  /// owner_from_identity is off), its owner when owner_from_identity is on.
  void handle_request(const msg::JobRequest& request, const std::string& writer);
  /// A request whose handling threw: rejected with `error`, unless the job is held here already.
  void answer_failed_request(const std::string& id, const std::string& error);
  void act_on(Verdict verdict);
  /// act_on() for one verdict, guarded: a verdict that throws answers its request with rejected.
  void act_on_guarded(Verdict verdict);
  void handle_crop_set(const msg::CropParameterSet& set);
  /// With owner_from_identity, only `writer` (the cancel's writer's identity) may cancel its own jobs.
  void handle_cancel(const msg::JobCancel& cancel, const std::string& writer);
  /// Logs a cancel of `owner`'s job by another identity, `writer`, which is ignored.
  void refuse_cancel(const std::string& id, const std::string& writer, const std::string& owner);
  void elect();
  void take_claims();
  /// Work stealing: offers the queued jobs no worker here starts now to the servers with free
  /// workers (all of them when `draining`).
  void offer_queued(bool draining);
  /// Our offers that nobody took: back into the queue.
  void settle_offers();
  void dispose_expired();
  void publish_info();
  /// Workers less running and queued jobs (withheld ones too), at least 0: what ServerInfo tells.
  [[nodiscard]] int free_workers_now() const;
  /// A ServerInfo of our own server id from another process (Bus::take_peers).
  void handle_namesake(const ServerProcess& other);
  void take_peers();
  /// Listens for `identity_check` before touching the journal's jobs or the bus: false when an
  /// older server with our id is on the domain.
  bool id_is_ours();
};

}  // namespace winnow::server
