// SPDX-License-Identifier: MIT
// The server's lifecycle: construction (configuring), run() with its one main loop (active),
// signals, recovery from the journal, and the drain (draining → shutdown). The main loop takes
// what arrives on the bus and hands it to the room that owns it:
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
#include "job_ledger.hpp"
#include "server_support.hpp"
#include "work_sharing.hpp"
#include "worker_pool.hpp"

#include "winnow/archive/archive.hpp"
#include "winnow/config/experiment_json.hpp"
#include "winnow/server/archive_thread.hpp"
#include "winnow/server/journal.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <dds/version.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <thread>

namespace winnow::server {

std::string_view to_string(LifecycleState state) {
  switch (state) {
    case LifecycleState::configuring: return "configuring";
    case LifecycleState::active: return "active";
    case LifecycleState::draining: return "draining";
    case LifecycleState::shutdown: return "shutdown";
  }
  return "unknown";
}

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// Blocks the signals the server handles in the calling thread; threads created later inherit
/// the mask (Cyclone's included), so only the signal thread ever receives them.
sigset_t block_handled_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  return set;
}

std::shared_ptr<spdlog::logger> make_logger(const ServerConfig& config) {
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  const fs::path file = config.resolved_log_file();
  if (file != "-") {
    if (file.has_parent_path()) fs::create_directories(file.parent_path());
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file.string()));
  }
  auto logger = std::make_shared<spdlog::logger>("winnowd", sinks.begin(), sinks.end());
  logger->set_level(spdlog::level::from_str(config.log_level));
  logger->flush_on(spdlog::level::info);
  return logger;
}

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

}  // namespace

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
  std::shared_ptr<spdlog::logger> m_log;
  std::string m_versions;
  std::atomic<LifecycleState> m_state{LifecycleState::configuring};
  Journal m_journal;
  ArchiveThread m_archive;
  Bus m_bus;
  Admission m_admission;
  JobLedger m_ledger;
  WorkSharing m_sharing;
  WorkerPool m_workers;
  std::atomic<bool> m_stop_requested{false};
  std::atomic<int> m_last_signal{0};
  std::jthread m_signal_thread;

  void recover();
  void handle_request(const msg::JobRequest& request);
  /// A request whose handling threw: rejected with `error`, unless the job is held here already.
  void answer_failed_request(const std::string& id, const std::string& error);
  void act_on(Verdict verdict);
  /// act_on() for one verdict, guarded: a verdict that throws answers its request with rejected.
  void act_on_guarded(Verdict verdict);
  void handle_crop_set(const msg::CropParameterSet& set);
  void handle_cancel(const msg::JobCancel& cancel);
  void elect();
  void take_claims();
  void dispose_expired();
  void publish_info();
  /// The rejections held since claim_settle_s: each published unless another server bid for the
  /// job meanwhile. The servers' verdicts differ only by what they have received — a crop set
  /// that reached one of them, or another sample of the same set id — and two final states for
  /// one request (rejected by one server, done by the other) were the bus fuzzer's finding
  /// (issue 10). A job left to its bidder is not taken over here should the bidder die.
  void reject_due();
  struct PendingReject {
    Verdict verdict;
    Clock::time_point due;
  };
  std::map<std::string, PendingReject> m_pending_rejects;
};

Server::Impl::Impl(ServerConfig c)
    : m_config([&] {
        if (c.server_id.empty()) c.server_id = host_name();
        // The embedded default: loopback only, unless the environment says otherwise.
        msg::use_loopback_unless_configured(c.dds_config);
        return std::move(c);
      }()),
      m_signals(block_handled_signals()),
      m_log(make_logger(m_config)),
      m_versions(std::string("winnow ") + winnow_version + "; Cyclone DDS " + DDS_VERSION + "; " +
                 archive::hdf5_version()),
      m_journal(m_config.resolved_journal_path()),
      m_bus(m_config, *m_log),
      m_admission(m_config),
      m_ledger(m_config, m_journal, m_bus, *m_log),
      m_sharing(m_config, m_bus, m_ledger, *m_log),
      m_workers(m_config, m_ledger, m_bus, m_archive, m_versions, *m_log) {
  m_signal_thread = std::jthread([this](std::stop_token stop) {
    const timespec timeout{0, 200'000'000};
    while (!stop.stop_requested()) {
      const int signal = sigtimedwait(&m_signals, nullptr, &timeout);
      if (signal <= 0) continue;
      if (signal == SIGHUP) {
        m_log->info("SIGHUP ignored (restart the server to change its configuration)");
        continue;
      }
      m_last_signal = signal;
      m_bus.wake();
    }
  });
  m_log->info("winnowd {} on domain {}, {} worker(s) × {} thread(s), archive {}", m_config.server_id,
              m_config.domain_id, m_config.resolved_workers(), m_config.threads_per_job,
              fs::absolute(m_config.archive_dir).string());
}

Server::Impl::~Impl() {
  m_signal_thread = {};
  m_workers.join();
}

void Server::Impl::publish_info() {
  m_bus.publish_info(ServerInfoFacts{.state = m_state.load(),
                                     .queue_length = m_ledger.queued(),
                                     .running = m_ledger.running(),
                                     .jobs_done = m_ledger.done(),
                                     .crop_sets = m_admission.crop_set_names()});
}

// ------------------------------------------------------------------------------- arrivals

void Server::Impl::handle_request(const msg::JobRequest& request) {
  act_on(m_admission.check(request, [&](const std::string& id) {
    if (m_ledger.find(id) || m_sharing.is_candidate(id) || m_pending_rejects.contains(id)) return true;
    if (const auto finisher = m_sharing.finished_by(id)) {
      m_log->info("job {} was finished by server {}; not running it", id, *finisher);
      return true;
    }
    if (m_journal.contains(id) || fs::exists(archive::archive_path(m_config.archive_dir, id))) {
      m_log->debug("job {} already accepted: not run again", id);
      return true;
    }
    return false;
  }));
}

void Server::Impl::answer_failed_request(const std::string& id, const std::string& error) {
  if (m_ledger.find(id)) return;  // accepted before it threw: its status stands
  guarded(*m_log, "rejecting request " + shown(id), [&] {
    m_sharing.withdraw(id);
    m_ledger.reject(id, "server error while admitting the request: " + error);
  });
}

void Server::Impl::act_on(Verdict verdict) {
  switch (verdict.kind) {
    case Verdict::Kind::ignore:
      if (!verdict.reason.empty()) m_log->warn("{}", verdict.reason);
      return;
    case Verdict::Kind::wait:
      return;
    case Verdict::Kind::reject:
      if (m_config.share_work && verdict.keep) {
        // Held for claim_settle_s, as a bid is (reject_due()): another server may find the request
        // valid and bid for it, and then its verdict is the job's.
        const std::string id = verdict.id;
        m_pending_rejects.emplace(id, PendingReject{std::move(verdict), Clock::now() + from_seconds(m_config.claim_settle_s)});
        return;
      }
      return m_ledger.reject(verdict.id, verdict.reason, 0, verdict.keep);
    case Verdict::Kind::admit:
      if (m_config.share_work) return m_sharing.offer(verdict.id, verdict.request, *verdict.config, false);
      if (auto full = m_admission.queue_full(m_ledger.queued(), false)) return m_ledger.reject(verdict.id, *full);
      return m_ledger.accept(verdict.id, verdict.request, *verdict.config);
  }
}

void Server::Impl::handle_crop_set(const msg::CropParameterSet& set) {
  std::string problem;
  const auto stored = m_admission.store_crop_set(set, problem);
  if (!stored) {
    m_log->warn("ignored crop set '{}': {}", shown(msg::text(set.set_id)), problem);
    return;
  }
  const auto& [id, value] = *stored;
  try {
    m_journal.put_crop_set(id, value.dump());
  } catch (const std::exception& e) {
    m_log->error("journal: cannot store crop set {}: {}", shown(id), e.what());
  }
  m_log->info("crop set '{}' stored", shown(id));
  for (auto& verdict : m_admission.check_waiting(false)) act_on_guarded(std::move(verdict));
}

void Server::Impl::act_on_guarded(Verdict verdict) {
  const std::string id = verdict.id;
  if (auto error = guarded(*m_log, "request " + shown(id), [&] { act_on(std::move(verdict)); })) {
    answer_failed_request(id, *error);
  }
}

void Server::Impl::handle_cancel(const msg::JobCancel& cancel) {
  const std::string_view id_view = msg::text(cancel.job_id);
  if (id_view.size() > m_config.max_string_bytes) return;  // no job has such an id
  if (auto problem = utf8_problem("job_id", id_view)) {
    m_log->warn("ignored a cancel: {}", *problem);  // no job has such an id either
    return;
  }
  const std::string id(id_view);
  const std::string_view reason = msg::text(cancel.reason);
  // The cancel stands whatever its reason says; a reason that is not UTF-8 is kept escaped.
  if (auto problem = utf8_problem("reason", reason)) m_log->warn("cancel of job {}: {}", shown(id), *problem);
  const std::string why = reason.empty() ? "cancelled by client" : "cancelled: " + shown(reason, 200);
  if (m_ledger.cancel(id, why)) return;
  // A job we only stand by for (another server owns it) is cancelled by its owner; the note
  // matters only if we take it over. Not seen yet: noted for its arrival.
  const auto row = m_journal.find(id);
  if (!row || m_sharing.is_candidate(id)) return m_ledger.cancel_on_arrival(id);
  // Finished here, or another server's now: nothing to do. Ours and unfinished but not held (a
  // drain interrupted it, or its worker requeued it as this cancel came): cancelled now, so it
  // does not run again after a restart.
  if (row->state == JobState::queued || row->state == JobState::running) m_ledger.cancel_row(*row, why);
}

// --------------------------------------------------------------------------- work sharing

void Server::Impl::elect() {
  Election election = m_sharing.elect();
  for (const auto& [id, reason] : election.handed_over) m_ledger.set_row_state(id, JobState::handed_over, reason);
  for (auto& job : election.won) {
    const auto error = guarded(*m_log, "job " + shown(job.id) + " (won)", [&] {
      if (auto full = m_admission.queue_full(m_ledger.queued(), true)) {
        m_ledger.reject(job.id, *full, job.round);  // elected, so the verdict is ours to give
        return;
      }
      m_sharing.own(job);
      m_ledger.accept(job.id, job.request, *job.config, job.round, job.note);
    });
    if (error && !m_ledger.find(job.id)) {
      guarded(*m_log, "rejecting job " + shown(job.id), [&] {
        m_ledger.reject(job.id, "server error while accepting the job: " + *error, job.round);
      });
    }
  }
}

void Server::Impl::take_claims() {
  for (const auto& id : m_sharing.take_claims()) {
    guarded(*m_log, "claims on job " + shown(id), [&] {
      const auto job = m_ledger.find(id);
      if (!job) return;
      const auto holder = m_sharing.overruled(id, job->round);
      if (!holder) return;
      const std::string why = "handed over to server " + shown(*holder) + " (it holds the job)";
      m_log->warn("job {}: {}", id, why);
      m_sharing.stand_by(*job, *holder);
      m_ledger.hand_over(*job, why);
    });
  }
}

void Server::Impl::reject_due() {
  const auto now = Clock::now();
  for (auto it = m_pending_rejects.begin(); it != m_pending_rejects.end();) {
    if (now < it->second.due) {
      ++it;
      continue;
    }
    const Verdict verdict = std::move(it->second.verdict);
    it = m_pending_rejects.erase(it);
    guarded(*m_log, "rejecting request " + shown(verdict.id), [&] {
      if (m_sharing.claimed_elsewhere(verdict.id)) {
        m_log->warn("job {}: not rejected here ({}): another server bid for it, the job is theirs", shown(verdict.id),
                    verdict.reason);
        return;
      }
      m_ledger.reject(verdict.id, verdict.reason, 0, verdict.keep);
    });
  }
}

void Server::Impl::dispose_expired() {
  const auto limit = Clock::now() - from_seconds(m_config.retention_s);
  for (const auto& id : m_ledger.expired(limit)) {
    m_bus.dispose(id);
    m_log->debug("disposed instances of finished job {}", shown(id));
  }
  m_sharing.purge(limit);
}

// ------------------------------------------------------------------------------- lifecycle

void Server::Impl::recover() {
  const std::size_t stale = archive::remove_stale_temporaries(m_config.archive_dir);
  if (stale > 0) m_log->warn("removed {} half-written archive file(s) left by a crash", stale);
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
    const fs::path archived = archive::archive_path(m_config.archive_dir, entry.job_id);
    if (unfinished && fs::exists(archived)) {
      // Crashed between archiving and journalling: the archive is the result.
      entry.state = JobState::done;
      entry.archive_path = fs::absolute(archived).string();
      m_ledger.set_row_state(entry.job_id, JobState::done, "", entry.archive_path);
    }
    if (entry.state == JobState::running) {
      // Its run ended with this server's death (SIGKILL, out of memory, a crash): counted, so a
      // job that kills its server is failed after max_attempts such runs (the ledger does it).
      entry.crashes = m_journal.note_crash(entry.job_id);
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
    const std::int64_t age_ns = unix_ns() - entry.updated_unix_ns;
    if (age_ns > retention_ns) continue;
    std::optional<archive::JobRecord> record;
    if (entry.state == JobState::done) {
      try {
        record = m_archive.run([&] { return archive::read_archive(entry.archive_path); }).get();
      } catch (const std::exception& e) {
        m_log->warn("cannot republish result of {}: {}", entry.job_id, e.what());
      }
    }
    m_ledger.republish(entry, record ? &*record : nullptr, Clock::now() - std::chrono::nanoseconds(age_ns));
  }
  if (requeued > 0) {
    m_log->info("{} {} unfinished job(s) from the journal", m_config.share_work ? "bidding again for" : "requeued",
                requeued);
  }
}

int Server::Impl::run() {
  recover();
  m_workers.start(m_config.resolved_workers());
  m_state = LifecycleState::active;
  publish_info();
  m_log->info("active");
  auto next_info = Clock::now() + std::chrono::seconds(1);
  Clock::time_point drain_deadline{};
  bool interrupted = false;
  for (;;) {
    m_bus.wait(std::chrono::milliseconds(100));
    const int signal = m_last_signal.exchange(0);
    if ((signal != 0 || m_stop_requested) && m_state == LifecycleState::active) {
      m_stop_requested = false;
      m_state = LifecycleState::draining;
      drain_deadline = Clock::now() + from_seconds(m_config.drain_timeout_s);
      m_log->info("{}: draining (no new jobs; {} running get {} s to finish)",
                  signal ? strsignal(signal) : "stop requested", m_ledger.running(), m_config.drain_timeout_s);
      m_workers.request_stop();  // idle workers leave; busy ones finish their job
      m_bus.take_requests_from_now(false);  // left to a restart or another server: they must not wake us
      publish_info();
    } else if (signal != 0 && m_state == LifecycleState::draining && !interrupted) {
      drain_deadline = Clock::now();  // a second signal: interrupt now
    }
    // Each sample is handled on its own: whatever one of them throws is logged and dropped
    // (a request is answered with rejected), and the loop goes on (README "Service", faults).
    m_bus.take_peers([&](const std::string& id, bool alive) {
      guarded(*m_log, "server info of " + shown(id), [&] { m_sharing.note_peer(id, alive); });
    });
    if (m_config.share_work) {
      take_claims();
    } else {
      (void)m_bus.take_claims();  // other servers' claims mean nothing here, but must not pile up and wake us
    }
    if (m_state == LifecycleState::active) {
      m_bus.take_crop_sets([&](const msg::CropParameterSet& set) {
        guarded(*m_log, "crop set " + shown(msg::text(set.set_id)), [&] { handle_crop_set(set); });
      });
      m_bus.take_requests([&](const msg::JobRequest& request) {
        const std::string_view id = msg::text(request.job_id);
        if (auto error = guarded(*m_log, "request " + shown(id), [&] { handle_request(request); })) {
          if (id.size() <= m_config.max_string_bytes) answer_failed_request(std::string(id), *error);
        }
      });
      for (auto& verdict : m_admission.check_waiting(true)) act_on_guarded(std::move(verdict));
      if (m_config.share_work) elect();
    }
    reject_due();
    m_bus.take_cancels([&](const msg::JobCancel& cancel) {
      guarded(*m_log, "cancel of job " + shown(msg::text(cancel.job_id)), [&] { handle_cancel(cancel); });
    });
    if (m_state == LifecycleState::draining) {
      if (m_ledger.running() == 0) break;
      if (!interrupted && Clock::now() >= drain_deadline) {
        interrupted = true;
        m_ledger.interrupt_running();
        m_log->info("drain timeout: interrupting {} running job(s); they stay queued", m_ledger.running());
      }
    }
    dispose_expired();
    if (Clock::now() >= next_info) {
      publish_info();
      next_info = Clock::now() + std::chrono::seconds(1);
    }
  }
  m_state = LifecycleState::shutdown;
  publish_info();
  m_workers.join();
  m_log->info("shutdown complete");
  return 0;
}

// ---------------------------------------------------------------------------------- Server

Server::Server(ServerConfig config) : m_impl(std::make_unique<Impl>(std::move(config))) {}
Server::~Server() = default;
int Server::run() { return m_impl->run(); }
void Server::request_stop() { m_impl->request_stop(); }

}  // namespace winnow::server
