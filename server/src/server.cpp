// SPDX-License-Identifier: MIT
// The server's DDS side and its lifecycle. This file sees IDL types and holds each job's
// ExperimentConfig as an opaque value; request_mapping.cpp (JSON → config) and job_runner.cpp
// (engine → plain reports) are the only places that look inside the engine's types.
#include "winnow/server/server.hpp"

#include "winnow/archive/archive.hpp"
#include "winnow/config/experiment_json.hpp"
#include "winnow/dds/domain_participant.hpp"
#include "winnow/dds/wait_set.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/msg/topics.hpp"
#include "winnow/server/archive_thread.hpp"
#include "winnow/server/claim_book.hpp"
#include "winnow/server/job_queue.hpp"
#include "winnow/server/job_runner.hpp"
#include "winnow/server/journal.hpp"
#include "winnow/server/request_mapping.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <dds/version.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <unistd.h>

#ifndef WINNOW_VERSION
#define WINNOW_VERSION "0.0.0"
#endif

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
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

std::int64_t unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string host_name() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof buffer - 1) != 0) return "winnowd";
  return buffer;
}

/// A printable, bounded form of an untrusted string for logs and reasons.
std::string shown(std::string_view s, std::size_t limit = 64) {
  std::string out;
  for (char c : s.substr(0, limit)) out += (c >= 32 && c < 127) ? c : '?';
  if (s.size() > limit) out += "…";
  return out;
}

bool valid_id_chars(std::string_view id) {
  if (id.front() == '.') return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                    c == '_' || c == '.';
    if (!ok) return false;
  }
  return true;
}

char* mutable_text(const std::string& s) { return const_cast<char*>(s.c_str()); }

std::string join(const std::vector<std::string>& parts, std::size_t limit = 4000) {
  std::string out;
  for (const auto& p : parts) {
    if (!out.empty()) out += "; ";
    out += p;
  }
  if (out.size() > limit) out = out.substr(0, limit) + "…";
  return out;
}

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

enum class StopReason : int { none = 0, cancel = 1, shutdown = 2, handover = 3 };

/// A newly started server decides no election before this: the other servers' transient-local
/// claims arrive within it on loopback and on a LAN.
constexpr std::chrono::milliseconds discovery_grace{1000};

struct Job {
  std::string id;
  std::int32_t priority = 0;
  std::uint64_t sequence = 0;
  std::string owner;
  experiment::ExperimentConfig config;
  std::string request_json;
  std::string config_json;
  std::string accepted_utc;
  std::int32_t attempt = 0;
  std::uint32_t round = 0;   ///< the election this server won (0 = not shared)
  std::stop_source stop;
  std::atomic<StopReason> stop_reason{StopReason::none};
  std::atomic<bool> running{false};
  std::string cancel_reason;
};

struct PendingRequest {
  json request;
  Clock::time_point deadline;
};

/// A valid job this server knows but does not own (work sharing): it bids for it, or stands by
/// while another server owns it and bids again when that owner's claim lapses.
struct Candidate {
  json request;
  experiment::ExperimentConfig config;
  bool bidding = false;             ///< our bid of `round` is on the bus and undecided
  std::uint32_t round = 0;
  std::int64_t load = 0;
  Clock::time_point decide_at{};
  std::string last_owner;           ///< who held it last (for the "taken over from" note)
  bool in_journal = false;          ///< our journal has a row (restart, or handed over earlier)
};

}  // namespace

struct Server::Impl {
  explicit Impl(ServerConfig c);
  ~Impl();
  int run();
  void request_stop() {
    m_stop_requested = true;
    m_wake.trigger();
  }

  // --- configuration and logging
  ServerConfig config;
  sigset_t signals;
  std::shared_ptr<spdlog::logger> log;
  std::string versions;
  std::atomic<LifecycleState> state{LifecycleState::configuring};

  // --- persistence
  Journal journal;
  ArchiveThread archive;

  // --- DDS (the participant first: everything else belongs to it)
  dds::DomainParticipant participant;
  msg::Topics topics;
  dds::DataReader<msg::CropParameterSet> crop_set_reader;
  dds::DataReader<msg::JobRequest> request_reader;
  dds::DataReader<msg::JobCancel> cancel_reader;
  dds::DataReader<msg::ServerInfo> info_reader;
  dds::DataReader<msg::JobClaim> claim_reader;
  dds::DataWriter<msg::JobStatus> status_writer;
  dds::DataWriter<msg::SeparationSample> sample_writer;
  dds::DataWriter<msg::JobResult> result_writer;
  dds::DataWriter<msg::ServerInfo> info_writer;
  dds::DataWriter<msg::JobClaim> claim_writer;
  dds::GuardCondition m_wake;
  dds::ReadCondition crop_set_ready, request_ready, cancel_ready, info_ready, claim_ready;
  dds::WaitSet waitset;

  // --- jobs
  JobQueue<Job> queue;
  std::mutex jobs_mutex;
  std::map<std::string, std::shared_ptr<Job>> jobs;  ///< queued or running here
  std::deque<std::pair<Clock::time_point, std::string>> finished;  ///< for retention, oldest first
  std::map<std::string, json> crop_sets;
  std::map<std::string, PendingRequest> pending;  ///< waiting for their crop set
  std::set<std::string> early_cancels;            ///< cancels of ids not seen yet
  std::set<std::string> other_servers;
  // --- work sharing (main thread only; README "Several servers on one domain")
  ClaimBook claims;                               ///< the other servers' claims
  std::map<std::string, Candidate> candidates;    ///< jobs we may have to run
  Clock::time_point started_at = Clock::now();
  std::atomic<int> running_count{0};
  std::atomic<std::uint64_t> done_count{0};
  std::atomic<bool> m_stop_requested{false};
  std::atomic<int> last_signal{0};
  std::int64_t started_ns = unix_ns();
  std::vector<std::jthread> workers;
  std::jthread signal_thread;

  // --- the life of a job
  void recover();
  void handle_request(const msg::JobRequest& request);
  void process_request(const std::string& id, const json& request);
  void accept(const std::string& id, const json& request, const experiment::ExperimentConfig& experiment_config,
              std::uint32_t round = 0, const std::string& note = {});
  void handle_cancel(const std::string& id, const std::string& reason);
  void handle_crop_set(const msg::CropParameterSet& set);
  void retry_pending(bool final_attempt_only);
  void reject(const std::string& id, const std::string& reason);
  void worker_loop(std::stop_token stop);
  void run_one(const std::shared_ptr<Job>& job);
  void forget(const std::string& id);
  void dispose_expired();

  // --- work sharing
  void offer(const std::string& id, const json& request, const experiment::ExperimentConfig& experiment_config,
             bool in_journal);
  void bid(const std::string& id, Candidate& candidate, std::uint32_t round);
  void elect();
  void take_claims();
  void resolve_conflict(const std::string& id);
  void hand_over(const std::shared_ptr<Job>& job, const std::string& holder);
  void write_claim(const std::string& id, ClaimState claim_state, std::uint32_t round, std::int64_t load);
  [[nodiscard]] std::int64_t load_milli() const;
  /// Takes a job we no longer own out of our transient-local status history (late readers must
  /// not get our stale status next to the owner's).
  void unregister_status(const std::string& id);

  // --- publishing
  void publish_status(const std::string& id, msg::JobState job_state, const std::string& reason,
                      const ProgressReport* report = nullptr, std::int32_t attempt = 0);
  void publish_points(const std::string& id, std::uint32_t first_index, std::span<const double> t,
                      std::span<const double> s);
  void publish_result(const std::string& id, msg::JobState job_state, const std::string& reason,
                      const archive::JobRecord& record, const std::string& archive_path);
  void publish_info();
};

Server::Impl::Impl(ServerConfig c)
    : config([&] {
        if (c.server_id.empty()) c.server_id = host_name();
        // The embedded default: loopback only, unless the environment says otherwise.
        msg::use_loopback_unless_configured(c.dds_config);
        return std::move(c);
      }()),
      signals(block_handled_signals()),
      log(make_logger(config)),
      versions(std::string("winnow ") + WINNOW_VERSION + "; Cyclone DDS " + DDS_VERSION + "; " +
               archive::hdf5_version()),
      journal(config.resolved_journal_path()),
      participant(config.domain_id),
      topics(participant),
      crop_set_reader(participant, topics.crop_set, msg::crop_set_qos()),
      request_reader(participant, topics.request, msg::request_qos()),
      cancel_reader(participant, topics.cancel, msg::cancel_qos()),
      info_reader(participant, topics.info, msg::server_info_qos()),
      claim_reader(participant, topics.claim, msg::claim_qos()),
      status_writer(participant, topics.status, msg::status_qos()),
      sample_writer(participant, topics.sample, msg::sample_qos()),
      result_writer(participant, topics.result, msg::result_qos()),
      info_writer(participant, topics.info, msg::server_info_qos()),
      claim_writer(participant, topics.claim, msg::claim_qos()),
      m_wake(participant),
      crop_set_ready(crop_set_reader),
      request_ready(request_reader),
      cancel_ready(cancel_reader),
      info_ready(info_reader),
      claim_ready(claim_reader),
      waitset(participant) {
  waitset.attach(m_wake.handle(), 0);
  waitset.attach(crop_set_ready.handle(), 1);
  waitset.attach(request_ready.handle(), 2);
  waitset.attach(cancel_ready.handle(), 3);
  waitset.attach(info_ready.handle(), 4);
  waitset.attach(claim_ready.handle(), 5);
  signal_thread = std::jthread([this](std::stop_token stop) {
    const timespec timeout{0, 200'000'000};
    while (!stop.stop_requested()) {
      const int signal = sigtimedwait(&signals, nullptr, &timeout);
      if (signal <= 0) continue;
      if (signal == SIGHUP) {
        log->info("SIGHUP ignored (restart the server to change its configuration)");
        continue;
      }
      last_signal = signal;
      m_wake.trigger();
    }
  });
  log->info("winnowd {} on domain {}, {} worker(s) × {} thread(s), archive {}", config.server_id, config.domain_id,
            config.resolved_workers(), config.threads_per_job, fs::absolute(config.archive_dir).string());
}

Server::Impl::~Impl() {
  signal_thread = {};
  workers.clear();
}

// ------------------------------------------------------------------------------------ publish

void Server::Impl::publish_status(const std::string& id, msg::JobState job_state, const std::string& reason,
                                  const ProgressReport* report, std::int32_t attempt) {
  const std::string phase = report ? report->phase : std::string(msg::is_final(job_state) ? "done" : "");
  msg::JobStatus s{};
  s.job_id = mutable_text(id);
  s.state = job_state;
  s.reason = mutable_text(reason);
  s.phase = mutable_text(phase);
  s.progress = report ? report->progress : (job_state == winnow_msg_JOB_DONE ? 1.0 : 0.0);
  s.simulated_s = report ? report->simulated_s : 0.0;
  s.wall_s = report ? report->wall_s : 0.0;
  s.eta_s = report ? report->eta_s : -1.0;
  s.separated_fraction = report ? report->separated_fraction : 0.0;
  s.steps = report ? report->steps : 0;
  s.server_id = mutable_text(config.server_id);
  s.attempt = attempt;
  s.updated_unix_ns = unix_ns();
  try {
    status_writer.write(s);
  } catch (const std::exception& e) {
    log->warn("cannot publish status of {}: {}", shown(id), e.what());
  }
}

void Server::Impl::publish_points(const std::string& id, std::uint32_t first_index, std::span<const double> t,
                                  std::span<const double> s) {
  msg::SeparationSample sample{};
  sample.job_id = mutable_text(id);
  sample.first_index = first_index;
  msg::borrow(sample.t_s, t.data(), t.size());
  msg::borrow(sample.fraction, s.data(), s.size());
  try {
    sample_writer.write(sample);
  } catch (const std::exception& e) {
    log->warn("cannot publish samples of {}: {}", shown(id), e.what());
  }
}

void Server::Impl::publish_result(const std::string& id, msg::JobState job_state, const std::string& reason,
                                  const archive::JobRecord& record, const std::string& archive_path) {
  msg::JobResult r{};
  r.job_id = mutable_text(id);
  r.state = job_state;
  r.reason = mutable_text(reason);
  r.server_id = mutable_text(config.server_id);
  msg::borrow(r.t_s, record.t_s.data(), record.t_s.size());
  msg::borrow(r.fraction, record.fraction.data(), record.fraction.size());
  r.fit.model = mutable_text(record.fit.model);
  r.fit.a = record.fit.a;
  r.fit.b = record.fit.b;
  r.fit.a_stderr = record.fit.a_stderr;
  r.fit.b_stderr = record.fit.b_stderr;
  r.fit.r2 = record.fit.r2;
  r.fit.rmse = record.fit.rmse;
  r.fit.t50_fit_s = record.fit.t50_fit_s;
  r.fit.t80_fit_s = record.fit.t80_fit_s;
  r.fit.t90_fit_s = record.fit.t90_fit_s;
  r.fit.t80_raw_s = record.fit.t80_raw_s;
  r.fit.converged = record.fit.converged;
  const std::string empty;
  r.fit.message = mutable_text(empty);
  r.archive_path = mutable_text(archive_path);
  r.released_grain_mass_kg = record.released_grain_mass_kg;
  r.straw_mass_kg = record.straw_mass_kg;
  r.grain_count = static_cast<std::uint32_t>(record.grain_count);
  r.straw_count = static_cast<std::uint32_t>(record.straw_count);
  double straw_passed = 0.0;
  for (double m : record.straw_passed_mass_kg) straw_passed += m;
  r.straw_passed_mass_kg = straw_passed;
  r.steps = record.steps;
  r.dt_s = record.dt_s;
  r.wall_s = record.wall_s;
  r.reached_stop_fraction = record.reached_stop_fraction;
  try {
    result_writer.write(r);
  } catch (const std::exception& e) {
    log->warn("cannot publish result of {}: {}", shown(id), e.what());
  }
}

void Server::Impl::publish_info() {
  const std::string host = host_name();
  const std::string version = WINNOW_VERSION;
  const std::string lifecycle(to_string(state.load()));
  const std::string archive_dir = fs::absolute(config.archive_dir).string();
  std::vector<char*> names;
  for (const auto& [name, set] : crop_sets) names.push_back(const_cast<char*>(name.c_str()));
  msg::ServerInfo info{};
  info.server_id = mutable_text(config.server_id);
  info.host = mutable_text(host);
  info.pid = static_cast<std::int32_t>(getpid());
  info.version = mutable_text(version);
  info.state = mutable_text(lifecycle);
  info.workers = config.resolved_workers();
  info.threads_per_job = config.threads_per_job;
  info.queue_length = static_cast<std::int32_t>(queue.size());
  info.running = running_count.load();
  info.jobs_done = done_count.load();
  info.archive_dir = mutable_text(archive_dir);
  info.started_unix_ns = started_ns;
  info.crop_sets._buffer = names.data();
  info.crop_sets._length = info.crop_sets._maximum = static_cast<std::uint32_t>(names.size());
  info.crop_sets._release = false;
  try {
    info_writer.write(info);
  } catch (const std::exception& e) {
    log->warn("cannot publish server info: {}", e.what());
  }
}

// ------------------------------------------------------------------------------- requests

void Server::Impl::reject(const std::string& id, const std::string& reason) {
  log->warn("rejected job '{}': {}", shown(id), shown(reason, 500));
  publish_status(id, winnow_msg_JOB_REJECTED, reason);
  std::lock_guard lock(jobs_mutex);
  finished.emplace_back(Clock::now(), id);
}

void Server::Impl::handle_request(const msg::JobRequest& request) {
  const std::string_view id_view = msg::text(request.job_id);
  if (id_view.size() > config.max_string_bytes) {
    // No status can be published under a key this size without holding it for the retention.
    log->warn("dropped a request whose job id is {} bytes (at most {})", id_view.size(), config.max_string_bytes);
    return;
  }
  const std::string id(id_view);
  if (id.empty()) return reject(id, "job_id: empty; choose a unique id (winnow submit picks a UUID)");
  if (!valid_id_chars(id)) {
    return reject(id, "job_id = \"" + shown(id) + "\": use letters, digits, '-', '_' and '.', not starting with '.'");
  }
  {
    std::lock_guard lock(jobs_mutex);
    if (jobs.contains(id) || pending.contains(id)) return;
  }
  if (candidates.contains(id)) return;
  if (claims.finished(id)) {
    log->info("job {} was finished by server {}; not running it", id, claims.holder(id)->server_id);
    return;
  }
  if (journal.contains(id) || fs::exists(archive::archive_path(config.archive_dir, id))) {
    log->debug("job {} already accepted: not run again", id);
    return;
  }
  const std::pair<const char*, std::string_view> strings[] = {
      {"owner", msg::text(request.owner)},
      {"preset", msg::text(request.preset)},
      {"crop_set_id", msg::text(request.crop_set_id)},
      {"crop.grain_radius_spread", request.crop.grain_radius_spread ? msg::text(request.crop.grain_radius_spread) : ""},
      {"settings.lateral", request.settings.lateral ? msg::text(request.settings.lateral) : ""},
      {"settings.normal_model", request.settings.normal_model ? msg::text(request.settings.normal_model) : ""},
  };
  for (const auto& [field, value] : strings) {
    if (value.size() > config.max_string_bytes) {
      return reject(id, std::string(field) + ": " + std::to_string(value.size()) + " bytes, at most " +
                            std::to_string(config.max_string_bytes));
    }
  }
  if (request.settings.snapshot_times_s && request.settings.snapshot_times_s->_length > 1000) {
    return reject(id, "settings.snapshot_times_s: " + std::to_string(request.settings.snapshot_times_s->_length) +
                          " times, at most 1000");
  }
  json request_json = msg::to_json(request);
  const std::string set_id = request_json.value("crop_set_id", std::string());
  if (!set_id.empty() && !crop_sets.contains(set_id)) {
    // The set and the request travel on different topics: give the set a moment to arrive.
    std::lock_guard lock(jobs_mutex);
    pending[id] = PendingRequest{std::move(request_json),
                                 Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                    std::chrono::duration<double>(config.crop_set_wait_s))};
    return;
  }
  process_request(id, request_json);
}

void Server::Impl::process_request(const std::string& id, const json& request) {
  Resolution resolution = resolve_request(request, crop_sets, config);
  if (!resolution.errors.empty()) return reject(id, join(resolution.errors));
  if (config.share_work) return offer(id, request, resolution.config, false);
  if (queue.size() >= config.max_queue) {
    return reject(id, "server " + config.server_id + " queue is full (" + std::to_string(config.max_queue) +
                          " jobs); submit later or to another server");
  }
  accept(id, request, resolution.config);
}

void Server::Impl::accept(const std::string& id, const json& request, const experiment::ExperimentConfig& experiment_config,
                          std::uint32_t round, const std::string& note) {
  auto job = std::make_shared<Job>();
  job->id = id;
  job->priority = request.value("priority", 0);
  job->owner = request.value("owner", std::string());
  job->config = experiment_config;
  job->request_json = request.dump();
  job->config_json = config::to_json(experiment_config).dump();
  job->accepted_utc = utc_now();
  job->round = round;
  JournalEntry entry;
  entry.job_id = id;
  entry.priority = job->priority;
  entry.owner = job->owner;
  entry.request_json = job->request_json;
  entry.config_json = job->config_json;
  try {
    if (!journal.accept(entry)) {
      // Accepted before. Alone, a re-delivery: never twice. Sharing, an election won for a job
      // our journal holds unfinished (a restart) or handed over: it is ours again.
      auto existing = journal.find(id);
      const bool resumable = existing && (existing->state == "queued" || existing->state == "running" ||
                                          existing->state == "handed_over");
      if (!config.share_work || !resumable) return;
      journal.set_state(id, "queued", note);
      job->priority = existing->priority;
      job->attempt = existing->attempt;
      entry = *existing;
    }
  } catch (const std::exception& e) {
    log->error("journal: cannot accept {}: {}", id, e.what());
    if (config.share_work) write_claim(id, ClaimState::done, round, 0);
    return reject(id, std::string("server cannot record the job: ") + e.what());
  }
  job->sequence = entry.sequence;
  // Accepted: the row is committed. Only now say so.
  if (early_cancels.erase(id) > 0) {
    journal.set_state(id, "cancelled", "cancelled before it was accepted");
    if (config.share_work) write_claim(id, ClaimState::done, round, 0);
    publish_status(id, winnow_msg_JOB_CANCELLED, "cancelled before it was accepted");
    std::lock_guard lock(jobs_mutex);
    finished.emplace_back(Clock::now(), id);
    return;
  }
  {
    std::lock_guard lock(jobs_mutex);
    jobs[id] = job;
  }
  publish_status(id, winnow_msg_JOB_QUEUED, note, nullptr, job->attempt);
  queue.push(job->priority, job->sequence, job);
  log->info("accepted job {} (priority {}, owner '{}'{}{})", id, job->priority, shown(job->owner),
            round > 0 ? ", election round " + std::to_string(round) : std::string(), note.empty() ? "" : "; " + note);
}

void Server::Impl::handle_crop_set(const msg::CropParameterSet& set) {
  const std::string_view id = msg::text(set.set_id);
  if (id.empty() || id.size() > config.max_string_bytes || msg::text(set.preset).size() > config.max_string_bytes) {
    log->warn("ignored a crop set with an empty or oversized id or preset");
    return;
  }
  json value{{"preset", std::string(msg::text(set.preset))},
             {"description", std::string(msg::text(set.description).substr(0, config.max_string_bytes))},
             {"crop", msg::to_json(set.crop)}};
  crop_sets[std::string(id)] = value;
  try {
    journal.put_crop_set(std::string(id), value.dump());
  } catch (const std::exception& e) {
    log->error("journal: cannot store crop set {}: {}", shown(id), e.what());
  }
  log->info("crop set '{}' stored", shown(id));
  retry_pending(false);
}

void Server::Impl::retry_pending(bool expired_only) {
  std::vector<std::pair<std::string, json>> ready;
  {
    std::lock_guard lock(jobs_mutex);
    const auto now = Clock::now();
    for (auto it = pending.begin(); it != pending.end();) {
      const bool known = crop_sets.contains(it->second.request.value("crop_set_id", std::string()));
      if ((!expired_only && known) || now >= it->second.deadline) {
        ready.emplace_back(it->first, std::move(it->second.request));
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (const auto& [id, request] : ready) process_request(id, request);
}

void Server::Impl::handle_cancel(const std::string& id, const std::string& reason) {
  std::shared_ptr<Job> job;
  {
    std::lock_guard lock(jobs_mutex);
    if (auto it = jobs.find(id); it != jobs.end()) job = it->second;
  }
  const std::string why = reason.empty() ? "cancelled by client" : "cancelled: " + shown(reason, 200);
  if (job) {
    job->cancel_reason = why;
    job->stop_reason = StopReason::cancel;
    if (queue.remove(id)) {
      journal.set_state(id, "cancelled", why);
      if (config.share_work) write_claim(id, ClaimState::done, job->round, 0);
      publish_status(id, winnow_msg_JOB_CANCELLED, why, nullptr, job->attempt);
      forget(id);
      log->info("cancelled queued job {}", id);
    } else {
      job->stop.request_stop();  // the worker publishes the outcome (within one engine check)
      log->info("cancelling running job {}", id);
    }
    return;
  }
  // Finished here already: nothing to do. A job we only stand by for (another server owns it) is
  // cancelled by its owner; the note matters only if we take it over.
  if (journal.contains(id) && !candidates.contains(id)) return;
  if (early_cancels.size() < 10000) early_cancels.insert(id);
}

void Server::Impl::forget(const std::string& id) {
  std::lock_guard lock(jobs_mutex);
  jobs.erase(id);
  finished.emplace_back(Clock::now(), id);
}

void Server::Impl::dispose_expired() {
  const auto limit = Clock::now() - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config.retention_s));
  std::vector<std::string> expired;
  {
    std::lock_guard lock(jobs_mutex);
    while (!finished.empty() && finished.front().first <= limit) {
      expired.push_back(std::move(finished.front().second));
      finished.pop_front();
    }
  }
  for (const auto& id : expired) {
    msg::JobStatus status{};
    status.job_id = mutable_text(id);
    msg::JobResult result{};
    result.job_id = mutable_text(id);
    msg::SeparationSample sample{};
    sample.job_id = mutable_text(id);
    // Errors here mean "no such instance" (e.g. a rejected job has no result): ignore them.
    (void)dds_dispose(status_writer.handle(), &status);
    (void)dds_unregister_instance(status_writer.handle(), &status);
    (void)dds_dispose(result_writer.handle(), &result);
    (void)dds_unregister_instance(result_writer.handle(), &result);
    (void)dds_unregister_instance(sample_writer.handle(), &sample);
    if (config.share_work) {
      msg::JobClaim claim{};
      claim.job_id = mutable_text(id);
      claim.server_id = mutable_text(config.server_id);
      (void)dds_dispose(claim_writer.handle(), &claim);
      (void)dds_unregister_instance(claim_writer.handle(), &claim);
    }
    log->debug("disposed instances of finished job {}", shown(id));
  }
  claims.purge(limit);
}

// --------------------------------------------------------------------------- work sharing
// README "Several servers on one domain". Every server that sees a valid request bids for it on
// JobClaim; after claim_settle_s the alive bids elect one owner (ClaimBook's rules), which alone
// journals, queues, runs and publishes the job. The others stand by; when the owner's claim loses
// liveliness (its process died) or is disposed (it stopped) before the job is done, they bid again
// in the next round and the winner takes the job over.

void Server::Impl::write_claim(const std::string& id, ClaimState claim_state, std::uint32_t round, std::int64_t load) {
  msg::JobClaim claim{};
  claim.job_id = mutable_text(id);
  claim.server_id = mutable_text(config.server_id);
  claim.state = claim_state == ClaimState::owner  ? winnow_msg_CLAIM_OWNER
                : claim_state == ClaimState::done ? winnow_msg_CLAIM_DONE
                                                  : winnow_msg_CLAIM_BID;
  claim.round = round;
  claim.load = load;
  claim.claimed_unix_ns = unix_ns();
  try {
    claim_writer.write(claim);
  } catch (const std::exception& e) {
    log->warn("cannot publish claim on {}: {}", shown(id), e.what());
  }
}

void Server::Impl::unregister_status(const std::string& id) {
  msg::JobStatus status{};
  status.job_id = mutable_text(id);
  (void)dds_unregister_instance(status_writer.handle(), &status);
}

std::int64_t Server::Impl::load_milli() const {
  std::int64_t bidding = 0;
  for (const auto& [id, candidate] : candidates) bidding += candidate.bidding ? 1 : 0;
  const auto busy = static_cast<std::int64_t>(queue.size()) + running_count.load() + bidding;
  return busy * 1000 / std::max(1, config.resolved_workers());
}

void Server::Impl::offer(const std::string& id, const json& request, const experiment::ExperimentConfig& experiment_config,
                         bool in_journal) {
  Candidate candidate;
  candidate.request = request;
  candidate.config = experiment_config;
  candidate.in_journal = in_journal;
  auto& c = candidates[id] = std::move(candidate);
  if (claims.holder(id) != nullptr) return;  // elect() settles it: finished → dropped, owned → stand by
  bid(id, c, std::max<std::uint32_t>(1, claims.max_round(id)));
}

void Server::Impl::bid(const std::string& id, Candidate& c, std::uint32_t round) {
  c.bidding = true;
  c.round = round;
  c.load = load_milli();
  write_claim(id, ClaimState::bid, round, c.load);
  const auto now = Clock::now();
  const auto settle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config.claim_settle_s));
  // Alone on the domain (no other ServerInfo) a bid needs no settling; a new server waits for
  // discovery first either way.
  c.decide_at = std::max(other_servers.empty() ? now : now + settle, started_at + discovery_grace);
  log->debug("bid for job {} (round {}, load {})", id, round, c.load);
}

void Server::Impl::elect() {
  const auto now = Clock::now();
  const auto settle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config.claim_settle_s));
  std::vector<std::string> won, dropped;
  for (auto& [id, c] : candidates) {
    if (const Claim* holder = claims.holder(id)) {
      if (holder->state == ClaimState::done) {
        if (c.in_journal) journal.set_state(id, "handed_over", "finished by server " + holder->server_id);
        log->info("job {} was finished by server {}; not running it", id, holder->server_id);
        dropped.push_back(id);
        continue;
      }
      if (c.bidding || c.last_owner != holder->server_id) {
        log->info("job {} is owned by server {} (round {}); standing by", id, holder->server_id, holder->round);
        if (c.in_journal) journal.set_state(id, "handed_over", "taken over by server " + holder->server_id);
      }
      c.bidding = false;
      c.last_owner = holder->server_id;
      c.round = std::max(c.round, holder->round);  // its claim is forgotten once it lapses
      continue;
    }
    if (!c.bidding) {  // the owner is gone before the job was done: the next round
      log->info("job {}: the claim of server {} lapsed; bidding to take it over", id, c.last_owner);
      bid(id, c, std::max(claims.max_round(id), c.round) + 1);
      continue;
    }
    if (now < c.decide_at) continue;
    if (const auto top = claims.max_bid_round(id); top > c.round) {
      bid(id, c, top);  // others already moved on to a later round: join it
      continue;
    }
    Claim mine;
    mine.server_id = config.server_id;
    mine.round = c.round;
    mine.load = c.load;
    if (claims.winner(id, mine) == config.server_id) {
      won.push_back(id);
    } else {
      c.decide_at = now + settle;  // the winner claims ownership (or its bid lapses) meanwhile
    }
  }
  for (const auto& id : dropped) candidates.erase(id);
  for (const auto& id : won) {
    auto node = candidates.extract(id);
    Candidate& c = node.mapped();
    if (queue.size() >= config.max_queue) {
      write_claim(id, ClaimState::done, c.round, c.load);  // elected, so the verdict is ours to give
      reject(id, "server " + config.server_id + " queue is full (" + std::to_string(config.max_queue) +
                     " jobs); submit later");
      continue;
    }
    write_claim(id, ClaimState::owner, c.round, c.load);
    std::string note;
    if (!c.last_owner.empty()) {
      note = "taken over from server " + c.last_owner;
    } else if (c.in_journal) {
      note = "resumed after a server restart";
    }
    accept(id, c.request, c.config, c.round, note);
  }
}

void Server::Impl::take_claims() {
  std::set<std::string> changed;
  claim_reader.take([&](const msg::JobClaim& claim, const dds_sample_info_t& info) {
    const std::string_view job_id = msg::text(claim.job_id);
    const std::string_view server_id = msg::text(claim.server_id);
    if (server_id == config.server_id || job_id.empty() || job_id.size() > config.max_string_bytes ||
        server_id.size() > config.max_string_bytes) {
      return;
    }
    const std::string id(job_id);
    if (info.valid_data) {
      Claim c;
      c.server_id = std::string(server_id);
      c.state = claim.state == winnow_msg_CLAIM_OWNER  ? ClaimState::owner
                : claim.state == winnow_msg_CLAIM_DONE ? ClaimState::done
                                                       : ClaimState::bid;
      c.round = claim.round;
      c.load = claim.load;
      c.seen = Clock::now();
      claims.update(id, std::move(c));
    }
    if (info.instance_state != DDS_IST_ALIVE) {
      log->debug("claim of server {} on job {} lapsed", shown(server_id), shown(job_id));
      claims.lapse(id, std::string(server_id));
    }
    changed.insert(id);
  });
  for (const auto& id : changed) resolve_conflict(id);
}

void Server::Impl::resolve_conflict(const std::string& id) {
  std::shared_ptr<Job> job;
  {
    std::lock_guard lock(jobs_mutex);
    if (auto it = jobs.find(id); it != jobs.end()) job = it->second;
  }
  if (!job) return;
  const Claim* holder = claims.holder(id);
  if (holder == nullptr) return;
  // Two owners (claims crossed, or a lease lapsed while the owner was alive): the same rule on
  // every server keeps one. Ours loses to a done claim or to a lower (round, server id).
  const bool we_lose = holder->state == ClaimState::done ||
                       std::tie(holder->round, holder->server_id) < std::tie(job->round, config.server_id);
  if (we_lose) hand_over(job, holder->server_id);
}

void Server::Impl::hand_over(const std::shared_ptr<Job>& job, const std::string& holder) {
  const std::string why = "handed over to server " + holder + " (it holds the job)";
  log->warn("job {}: {}", job->id, why);
  write_claim(job->id, ClaimState::bid, job->round, 0);
  job->cancel_reason = why;
  job->stop_reason = StopReason::handover;
  if (queue.remove(job->id)) {
    journal.set_state(job->id, "handed_over", why);
    forget(job->id);
  } else {
    job->stop.request_stop();  // the worker journals it and publishes nothing
  }
  unregister_status(job->id);
  Candidate c;
  try {
    c.request = json::parse(job->request_json);
  } catch (const std::exception&) {
    c.request = json::object();
  }
  c.config = job->config;
  c.in_journal = true;
  c.round = job->round;
  c.last_owner = holder;
  candidates[job->id] = std::move(c);
}

// -------------------------------------------------------------------------------- workers


void Server::Impl::worker_loop(std::stop_token stop) {
  while (auto job = queue.pop(stop)) {
    if (job->stop_reason == StopReason::cancel) continue;
    if (job->stop_reason == StopReason::handover) {
      journal.set_state(job->id, "handed_over", job->cancel_reason);
      forget(job->id);
      continue;
    }
    run_one(job);
  }
}

void Server::Impl::run_one(const std::shared_ptr<Job>& job) {
  job->running = true;
  ++running_count;
  job->attempt = journal.start_attempt(job->id);
  const std::string started = utc_now();
  ProgressReport first;
  first.phase = "filling";
  publish_status(job->id, winnow_msg_JOB_RUNNING, "", &first, job->attempt);
  log->info("running job {} (attempt {})", job->id, job->attempt);
  // The engine's reports, straight onto the bus (Cyclone's writers are thread-safe).
  class BusSink final : public JobSink {
   public:
    BusSink(Impl& server, const Job& job) : m_server(server), m_job(job) {}
    void on_progress(const ProgressReport& report) override {
      if (m_job.stop_reason == StopReason::handover) return;  // another server speaks for it now
      m_server.publish_status(m_job.id, winnow_msg_JOB_RUNNING, "", &report, m_job.attempt);
    }
    void on_points(std::uint32_t first_index, std::span<const double> t, std::span<const double> s) override {
      if (m_job.stop_reason == StopReason::handover) return;
      m_server.publish_points(m_job.id, first_index, t, s);
    }

   private:
    Impl& m_server;
    const Job& m_job;
  } sink(*this, *job);
  try {
    RunOutcome outcome = run_job(job->config, sink, job->stop.get_token(),
                                 std::chrono::duration<double>(config.status_interval_s));
    if (outcome.cancelled) {
      if (job->stop_reason == StopReason::handover) {
        // Another server holds the job (README "conflicts"): it publishes; we say nothing more.
        journal.set_state(job->id, "handed_over", job->cancel_reason);
        unregister_status(job->id);  // a progress report may have raced hand_over()'s
        log->info("job {} stopped after {:.2f} s: {}", job->id, outcome.record.wall_s, job->cancel_reason);
      } else if (job->stop_reason == StopReason::shutdown) {
        const std::string why = config.share_work
                                    ? "interrupted by server shutdown; another server takes it over, or " +
                                          config.server_id + " when it restarts"
                                    : "interrupted by server shutdown; runs again when " + config.server_id + " restarts";
        journal.set_state(job->id, "queued", why);
        publish_status(job->id, winnow_msg_JOB_QUEUED, why, nullptr, job->attempt);
        log->info("job {} interrupted by shutdown; stays queued", job->id);
      } else {
        journal.set_state(job->id, "cancelled", job->cancel_reason);
        if (config.share_work) write_claim(job->id, ClaimState::done, job->round, 0);
        publish_status(job->id, winnow_msg_JOB_CANCELLED, job->cancel_reason, nullptr, job->attempt);
        log->info("job {} cancelled after {:.2f} s", job->id, outcome.record.wall_s);
      }
    } else {
      auto& record = outcome.record;
      record.job_id = job->id;
      record.request_json = job->request_json;
      record.crop_json = config::to_json(job->config.crop).dump();
      record.settings_json = config::to_json(job->config.settings).dump();
      record.server_id = config.server_id;
      record.versions = versions;
      record.accepted_utc = job->accepted_utc;
      record.started_utc = started;
      record.finished_utc = utc_now();
      std::string path;
      try {
        path = archive.run([&] { return archive::write_archive(config.archive_dir, record).string(); }).get();
      } catch (const archive::ArchiveExists& e) {
        // Never overwrite: the first archived result stands.
        path = archive::archive_path(config.archive_dir, job->id).string();
        log->warn("{}; keeping it", e.what());
      }
      path = fs::absolute(path).string();
      journal.set_state(job->id, "done", "", path);
      if (config.share_work) write_claim(job->id, ClaimState::done, job->round, 0);
      publish_result(job->id, winnow_msg_JOB_DONE, "", record, path);
      ProgressReport last;
      last.phase = "done";
      last.progress = 1.0;
      last.simulated_s = record.t_s.empty() ? 0.0 : record.t_s.back();
      last.separated_fraction = record.fraction.empty() ? 0.0 : record.fraction.back();
      last.steps = record.steps;
      last.wall_s = record.wall_s;
      last.eta_s = 0.0;
      publish_status(job->id, winnow_msg_JOB_DONE, "", &last, job->attempt);
      ++done_count;
      log->info("job {} done in {:.2f} s ({} steps, {:.0f} steps/s), t80 = {:.3f} s, archive {}", job->id,
                record.wall_s, record.steps, record.wall_s > 0 ? static_cast<double>(record.steps) / record.wall_s : 0.0,
                record.fit.t80_raw_s, path);
    }
  } catch (const std::exception& e) {
    const std::string why = std::string("failed: ") + e.what();
    log->error("job {} {}", job->id, why);
    try {
      journal.set_state(job->id, "failed", why);
    } catch (const std::exception& journal_error) {
      log->error("journal: {}", journal_error.what());
    }
    if (config.share_work) write_claim(job->id, ClaimState::done, job->round, 0);
    archive::JobRecord empty;
    empty.fit = fit_record({}, {});
    publish_result(job->id, winnow_msg_JOB_FAILED, why, empty, "");
    publish_status(job->id, winnow_msg_JOB_FAILED, why, nullptr, job->attempt);
  }
  job->running = false;
  --running_count;
  forget(job->id);
  m_wake.trigger();  // the main loop may be draining and waiting for this
}

// ------------------------------------------------------------------------------- lifecycle

void Server::Impl::recover() {
  const std::size_t stale = archive::remove_stale_temporaries(config.archive_dir);
  if (stale > 0) log->warn("removed {} half-written archive file(s) left by a crash", stale);
  for (const auto& [id, text] : journal.crop_sets()) {
    try {
      crop_sets[id] = json::parse(text);
    } catch (const std::exception&) {
      log->warn("journal: crop set {} is not valid JSON; ignored", id);
    }
  }
  const auto retention_ns = static_cast<std::int64_t>(config.retention_s * 1e9);
  std::size_t requeued = 0;
  for (auto& entry : journal.all()) {
    const bool unfinished = entry.state == "queued" || entry.state == "running";
    const fs::path archived = archive::archive_path(config.archive_dir, entry.job_id);
    if (unfinished && fs::exists(archived)) {
      // Crashed between archiving and journalling: the archive is the result.
      journal.set_state(entry.job_id, "done", "", fs::absolute(archived).string());
      entry.state = "done";
      entry.archive_path = fs::absolute(archived).string();
    }
    if (entry.state == "queued" || entry.state == "running") {
      auto job = std::make_shared<Job>();
      job->id = entry.job_id;
      job->priority = entry.priority;
      job->sequence = entry.sequence;
      job->owner = entry.owner;
      job->request_json = entry.request_json;
      job->config_json = entry.config_json;
      job->attempt = entry.attempt;
      job->accepted_utc = utc_now();
      try {
        job->config = config::experiment_from_json(json::parse(entry.config_json));
      } catch (const std::exception& e) {
        const std::string why = std::string("failed: journal holds an unreadable configuration: ") + e.what();
        journal.set_state(entry.job_id, "failed", why);
        publish_status(entry.job_id, winnow_msg_JOB_FAILED, why);
        continue;
      }
      if (config.share_work) {
        // Another server may have taken it over while we were down: run it only if we win it again.
        json request = json::object();
        try {
          request = json::parse(entry.request_json);
        } catch (const std::exception&) {
        }
        offer(entry.job_id, request, job->config, true);
        ++requeued;
        continue;
      }
      {
        std::lock_guard lock(jobs_mutex);
        jobs[job->id] = job;
      }
      publish_status(job->id, winnow_msg_JOB_QUEUED, entry.attempt > 0 ? "resumed after a server restart" : "",
                     nullptr, entry.attempt);
      queue.push(job->priority, job->sequence, job);
      ++requeued;
      continue;
    }
    // Finished: republish the final status (and result) while inside the retention. A job
    // another server took over is that server's to publish.
    if (entry.state == "handed_over") continue;
    const std::int64_t age_ns = unix_ns() - entry.updated_unix_ns;
    if (age_ns > retention_ns) continue;
    if (config.share_work) write_claim(entry.job_id, ClaimState::done, 0, 0);
    msg::JobState final_state = winnow_msg_JOB_FAILED;
    (void)msg::parse_state(entry.state, final_state);
    if (final_state == winnow_msg_JOB_DONE) {
      try {
        auto record = archive.run([&] { return archive::read_archive(entry.archive_path); }).get();
        publish_result(entry.job_id, winnow_msg_JOB_DONE, "", record, entry.archive_path);
      } catch (const std::exception& e) {
        log->warn("cannot republish result of {}: {}", entry.job_id, e.what());
      }
    }
    ProgressReport last;
    last.phase = "done";
    last.progress = final_state == winnow_msg_JOB_DONE ? 1.0 : 0.0;
    publish_status(entry.job_id, final_state, entry.reason, &last, entry.attempt);
    std::lock_guard lock(jobs_mutex);
    finished.emplace_back(Clock::now() - std::chrono::nanoseconds(age_ns), entry.job_id);
  }
  if (requeued > 0) {
    log->info("{} {} unfinished job(s) from the journal", config.share_work ? "bidding again for" : "requeued", requeued);
  }
}

int Server::Impl::run() {
  recover();
  for (int i = 0; i < config.resolved_workers(); ++i) {
    workers.emplace_back([this](std::stop_token stop) { worker_loop(stop); });
  }
  state = LifecycleState::active;
  publish_info();
  log->info("active");
  auto next_info = Clock::now() + std::chrono::seconds(1);
  Clock::time_point drain_deadline{};
  bool interrupted = false;
  for (;;) {
    (void)waitset.wait(std::chrono::milliseconds(100));
    (void)m_wake.take_triggered();
    const int signal = last_signal.exchange(0);
    if ((signal != 0 || m_stop_requested) && state == LifecycleState::active) {
      m_stop_requested = false;
      state = LifecycleState::draining;
      drain_deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(config.drain_timeout_s));
      log->info("{}: draining (no new jobs; {} running get {} s to finish)", signal ? strsignal(signal) : "stop requested",
                running_count.load(), config.drain_timeout_s);
      for (auto& worker : workers) worker.request_stop();  // idle workers leave; busy ones finish their job
      publish_info();
    } else if (signal != 0 && state == LifecycleState::draining && !interrupted) {
      drain_deadline = Clock::now();  // a second signal: interrupt now
    }
    info_reader.take([&](const msg::ServerInfo& info, const dds_sample_info_t& sample_info) {
      const std::string id(msg::text(info.server_id));
      if (id == config.server_id) return;
      if (sample_info.instance_state == DDS_IST_ALIVE && sample_info.valid_data) {
        if (other_servers.insert(id).second) log->info("sees server {}", shown(id));
      } else if (sample_info.instance_state != DDS_IST_ALIVE) {
        if (other_servers.erase(id) > 0) log->info("server {} is gone", shown(id));
      }
    });
    if (config.share_work) take_claims();
    if (state == LifecycleState::active) {
      crop_set_reader.take([&](const msg::CropParameterSet& set, const dds_sample_info_t& info) {
        if (info.valid_data) handle_crop_set(set);
      });
      request_reader.take([&](const msg::JobRequest& request, const dds_sample_info_t& info) {
        if (!info.valid_data) return;
        try {
          handle_request(request);
        } catch (const std::exception& e) {
          log->error("request {}: {}", shown(msg::text(request.job_id)), e.what());
        }
      });
      retry_pending(true);
      if (config.share_work) elect();
    }
    cancel_reader.take([&](const msg::JobCancel& cancel, const dds_sample_info_t& info) {
      if (info.valid_data && msg::text(cancel.job_id).size() <= config.max_string_bytes) {
        handle_cancel(std::string(msg::text(cancel.job_id)), std::string(msg::text(cancel.reason)));
      }
    });
    if (state == LifecycleState::draining) {
      if (running_count == 0) break;
      if (!interrupted && Clock::now() >= drain_deadline) {
        interrupted = true;
        std::lock_guard lock(jobs_mutex);
        for (auto& [id, job] : jobs) {
          if (job->running) {
            job->stop_reason = StopReason::shutdown;
            job->stop.request_stop();
          }
        }
        log->info("drain timeout: interrupting {} running job(s); they stay queued", running_count.load());
      }
    }
    dispose_expired();
    if (Clock::now() >= next_info) {
      publish_info();
      next_info = Clock::now() + std::chrono::seconds(1);
    }
  }
  state = LifecycleState::shutdown;
  publish_info();
  workers.clear();  // joins
  log->info("shutdown complete");
  return 0;
}

// ---------------------------------------------------------------------------------- Server

Server::Server(ServerConfig config) : m_impl(std::make_unique<Impl>(std::move(config))) {}
Server::~Server() = default;
int Server::run() { return m_impl->run(); }
void Server::request_stop() { m_impl->request_stop(); }

}  // namespace winnow::server
