// SPDX-License-Identifier: MIT
// The server's lifecycle: construction (configuring), run() with its one main loop (active),
// signals and the drain (draining → shutdown). The rooms of Server::Impl: server_impl.hpp.
#include "server_impl.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <dds/version.h>

#include <cstring>
#include <filesystem>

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

}  // namespace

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

int Server::Impl::free_workers_now() const {
  return std::max(0, m_config.resolved_workers() - m_ledger.running() - static_cast<int>(m_ledger.queued()));
}

void Server::Impl::publish_info() {
  m_info_free = free_workers_now();
  m_info_at = Clock::now();
  m_bus.publish_info(ServerInfoFacts{.state = m_state.load(),
                                     .queue_length = m_ledger.queued(),
                                     .running = m_ledger.running(),
                                     .jobs_done = m_ledger.done(),
                                     .crop_sets = m_admission.crop_set_names()});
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
      if (m_config.share_work) {
        // Our queued jobs would wait for the drain, then for a takeover: offered to the others now
        // (README "Several servers on one domain", offers), and our undecided bids withdrawn.
        m_sharing.drain();
        guarded(*m_log, "offering the queued jobs at the drain", [&] { offer_queued(true); });
      }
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
          [&](const msg::JobRequest& request, const std::string& writer) {
            const std::string_view id = msg::text(request.job_id);
            if (auto error = guarded(*m_log, "request " + shown(id), [&] { handle_request(request, writer); })) {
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
        settle_offers();
        offer_queued(false);
      }
    } else if (m_state == LifecycleState::draining && m_config.share_work) {
      settle_offers();
    }
    m_bus.take_cancels([&](const msg::JobCancel& cancel, const std::string& writer) {
      guarded(*m_log, "cancel of job " + shown(msg::text(cancel.job_id)), [&] { handle_cancel(cancel, writer); });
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
    // Once a second, and at once (at most 5 times a second) when our free workers changed: the
    // others offer us queued jobs by it (work stealing), so a worker that became free says so.
    const bool free_changed = free_workers_now() != m_info_free;
    if (Clock::now() >= next_info || (free_changed && Clock::now() >= m_info_at + std::chrono::milliseconds(200))) {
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
