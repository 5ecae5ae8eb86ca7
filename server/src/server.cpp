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
#include "instance_lock.hpp"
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
#include <map>
#include <set>
#include <thread>
#include <tuple>

#include <unistd.h>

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
  /// A ServerInfo of our own server id from another process (Bus::take_peers).
  void handle_namesake(const ServerProcess& other);
  void take_peers();
  /// Listens for `identity_check` before touching the journal's jobs or the bus: false when an
  /// older server with our id is on the domain.
  bool id_is_ours();
};

Server::Impl::Impl(ServerConfig c)
    : m_config([&] {
        if (c.server_id.empty()) c.server_id = host_name();
        // The embedded default: loopback only, unless the environment says otherwise.
        msg::use_loopback_unless_configured(c.dds_config);
        return std::move(c);
      }()),
      m_signals(block_handled_signals()),
      m_lock(m_config.resolved_journal_path(), m_config.resolved_log_file(),
             "pid " + std::to_string(::getpid()) + ", server " + m_config.server_id),
      m_log(make_logger(m_config)),
      m_versions(std::string("winnow ") + winnow_version + "; Cyclone DDS " + DDS_VERSION + "; " +
                 archive::hdf5_version()),
      m_journal(m_config.resolved_journal_path()),
      m_temporaries(m_config.archive_dir, "pid " + std::to_string(::getpid()) + ", server " + m_config.server_id),
      m_bus(m_config, *m_log),
      m_admission(m_config),
      m_ledger(m_config, m_journal, m_bus, *m_log),
      m_sharing(m_config, m_bus, m_ledger, *m_log),
      m_workers(m_config, m_ledger, m_bus, m_archive, m_temporaries, m_versions, *m_log) {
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

// ------------------------------------------------------------------------------- identity

namespace {
/// How long a starting server listens for another one with its id before it serves: the same
/// discovery time WorkSharing allows for the other servers' claims to arrive.
constexpr std::chrono::milliseconds identity_check{1000};
/// The exit status of a server that refused to serve because its id is taken (not 3, a fault:
/// restarting does not help, so deploy/winnowd.service does not restart on it).
constexpr int exit_duplicate_id = 4;
}  // namespace

void Server::Impl::handle_namesake(const ServerProcess& other) {
  // JobClaim instances are keyed by (job, server id), so two servers with one id read each other's
  // claims as their own and both run every job. A sample of another process with our id is a
  // live namesake when it was written after we started (or is the second we see from it: clocks
  // of two hosts may disagree); the one sample a dead earlier run of this server may have left
  // is neither. Of two namesakes the one that started later steps back (the earlier one holds
  // the jobs and claims already), as a second daemon on a port in use fails to start; both log
  // the conflict, naming the id, so the operator sees it on each host.
  const auto key = std::make_tuple(other.started_ns, other.host, other.pid);
  const int seen = ++m_namesakes[key];
  if (!other.fresh && seen < 2) return;
  const ServerProcess& self = m_bus.self();
  const bool other_is_older = key < std::make_tuple(self.started_ns, self.host, self.pid);
  if (other_is_older && m_serving) {
    // Once active, a sample is not enough to stop: without DDS Security any participant can write
    // a ServerInfo under our id and an early start time (the bus fuzzer did, and took the server
    // down). A real duplicate that missed the identity check is told in the log, once.
    if (m_reported.insert(key).second) {
      m_log->error("a server info names this server's id '{}' on domain {} (host {}, pid {}, started before this "
                   "one): not stopping, an active server is not taken down by a sample (forged, or a namesake "
                   "that missed the identity check); give each server its own server_id",
                   m_config.server_id, m_config.domain_id, other.host, other.pid);
    }
    return;
  }
  if (other_is_older) {
    if (!m_must_step_back) {
      m_log->error("another server with id '{}' is on domain {} (host {}, pid {}), started before this one "
                   "(host {}, pid {}): this one refuses to serve; give each server its own server_id",
                   m_config.server_id, m_config.domain_id, other.host, other.pid, self.host, self.pid);
    }
    m_must_step_back = true;
    return;
  }
  if (m_reported.insert(key).second) {
    m_log->error("another server with id '{}' is on domain {} (host {}, pid {}), started after this one: it must "
                 "refuse to serve, this one goes on; give each server its own server_id",
                 m_config.server_id, m_config.domain_id, other.host, other.pid);
    publish_info();  // a fresh sample at once tells the newcomer that we are alive
  }
}

void Server::Impl::take_peers() {
  m_bus.take_peers(
      [&](const std::string& id, bool alive) {
        guarded(*m_log, "server info of " + shown(id), [&] { m_sharing.note_peer(id, alive); });
      },
      [&](const ServerProcess& other) {
        guarded(*m_log, "server info of " + shown(m_config.server_id), [&] { handle_namesake(other); });
      });
}

bool Server::Impl::id_is_ours() {
  publish_info();  // configuring: an older namesake answers it with a fresh sample
  const auto until = Clock::now() + identity_check;
  while (Clock::now() < until && !m_must_step_back) {
    // Polled, not waited on: the other readers' conditions (requests already here) would wake it.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    take_peers();
  }
  return !m_must_step_back;
}

// ------------------------------------------------------------------------------- arrivals

void Server::Impl::handle_request(const msg::JobRequest& request) {
  act_on(m_admission.check(request, [&](const std::string& id) {
    if (m_ledger.find(id) || m_sharing.is_candidate(id)) return true;
    if (const auto finisher = m_sharing.finished_by(id)) {
      m_log->info("job {} was finished by server {}; not running it", id, *finisher);
      return true;
    }
    if (m_ledger.retains(id)) return true;  // finished here: its final status stands
    const auto row = journal_row(id);
    const bool finished_here = archived(id);
    if (row || finished_here) {
      m_log->debug("job {} already accepted: not run again", id);
      // Finished here before the retention we still keep: say so again on the claim topic while
      // the request lives, or a server that joins later would run it (issue 10, defect 8).
      if (m_config.share_work && (finished_here || (row && is_final(row->state))) && !m_ledger.retains(id)) {
        m_sharing.say_done_again(id);
      }
      return true;
    }
    return false;
  }));
}

std::optional<JournalEntry> Server::Impl::journal_row(const std::string& id) {
  try {
    return m_journal.find(id);
  } catch (const JournalError& e) {
    if (!m_journal.damaged()) throw;  // an I/O error: the request is answered with it
    m_log->error("request {}: {}", id, e.what());
    renew_journal();
    return m_journal.find(id);
  }
}

void Server::Impl::answer_failed_request(const std::string& id, const std::string& error) {
  if (m_ledger.find(id) || m_ledger.retains(id)) return;  // accepted before it threw, or finished: its status stands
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
      // Decided in the election (rejecting_load): another server may find the request valid and
      // run it, and then its verdict is the job's.
      if (m_config.share_work && verdict.keep) return m_sharing.offer_rejection(verdict.id, verdict.reason);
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
      if (job.rejection) return m_ledger.reject(job.id, *job.rejection, job.round);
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

void Server::Impl::dispose_expired() {
  const auto limit = Clock::now() - from_seconds(m_config.retention_s);
  for (const auto& id : m_ledger.expired(limit)) {
    m_bus.dispose(id);
    if (m_config.share_work) m_sharing.retention_over(id);
    m_log->debug("disposed instances of finished job {}", shown(id));
  }
  m_sharing.purge(limit);
}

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

// ------------------------------------------------------------------------------- lifecycle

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

int Server::Impl::run() {
  if (!id_is_ours()) {
    m_state = LifecycleState::shutdown;
    publish_info();
    m_log->error("not started: server_id '{}' is taken on domain {} (exit {})", m_config.server_id,
                 m_config.domain_id, exit_duplicate_id);
    return exit_duplicate_id;
  }
  m_serving = true;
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
    if (m_journal.damaged()) {
      guarded(*m_log, "renewing the damaged journal", [&] { renew_journal(); });
    }
    take_peers();
    if (m_config.share_work) {
      take_claims();
    } else {
      (void)m_bus.take_claims();  // other servers' claims mean nothing here, but must not pile up and wake us
    }
    if (m_state == LifecycleState::active) {
      m_bus.take_crop_sets([&](const msg::CropParameterSet& set) {
        guarded(*m_log, "crop set " + shown(msg::text(set.set_id)), [&] { handle_crop_set(set); });
      });
      m_bus.take_requests(
          [&](const msg::JobRequest& request) {
            const std::string_view id = msg::text(request.job_id);
            if (auto error = guarded(*m_log, "request " + shown(id), [&] { handle_request(request); })) {
              if (id.size() <= m_config.max_string_bytes) answer_failed_request(std::string(id), *error);
            }
          },
          [&](const std::string& id) {
            if (m_config.share_work) m_sharing.request_gone(id, m_ledger.retains(id));
          });
      for (auto& verdict : m_admission.check_waiting(true)) act_on_guarded(std::move(verdict));
      if (m_config.share_work) {
        // An election decides on the claims as they are now: taking a flood of requests can last
        // longer than claim_settle_s, and the other servers' bids and done claims written meanwhile
        // are what it must hear (the bus fuzzer's split verdicts, issue 10).
        take_claims();
        elect();
      }
    }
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
