// SPDX-License-Identifier: MIT
#pragma once
// winnowd: joins a DDS domain, advertises itself (ServerInfo), accepts JobRequests, validates,
// journals and queues them, runs them on a worker pool, streams JobStatus and SeparationSample,
// archives each result to HDF5 and publishes JobResult (DESIGN §3). The README's "Service"
// section tells the life of one job.
//
// Lifecycle (named after rclcpp_lifecycle):
//   configuring — journal, archive folder, DDS entities; 1 s listening for another server with
//                 this server_id (one started earlier: run() returns 4 at once, README "duplicate
//                 server ids"); accepted jobs of a previous run requeued
//   active      — accepting and running jobs
//   draining    — SIGTERM/SIGINT seen: no new jobs; running ones get drain_timeout_s to finish,
//                 then are interrupted and stay queued in the journal (they run again on restart)
//   shutdown    — workers joined, DDS entities deleted; run() returns 0 (4: an older server with
//                 this server_id was found while active, and this one stepped back)
// Signals are blocked in every thread and taken by one thread with sigtimedwait, which wakes the
// main loop through a DDS guard condition: no global flags.

#include "winnow/server/server_config.hpp"

#include <memory>
#include <string_view>

namespace winnow::server {

enum class LifecycleState { configuring, active, draining, shutdown };
[[nodiscard]] std::string_view to_string(LifecycleState state);

class Server {
 public:
  /// Blocks SIGINT/SIGTERM in this thread (before any other thread exists), opens the journal,
  /// creates the DDS entities. Throws std::runtime_error naming what failed.
  explicit Server(ServerConfig config);
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;
  ~Server();

  /// Runs until SIGTERM/SIGINT (or request_stop()); returns the process exit code.
  int run();
  /// Asks run() to drain and return, as SIGTERM does (thread-safe).
  void request_stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

/// What main() needs from the command line: a configuration to run, or an exit code.
struct CommandLine {
  std::unique_ptr<ServerConfig> config;  ///< null: exit with exit_code
  int exit_code = 0;
};
/// winnowd [--config FILE] [--domain N] [--server-id ID] [--archive-dir DIR] [--workers N]
///         [--threads-per-job N] [--log-level L] [--log-file F] [--print-default-config] [--check]
[[nodiscard]] CommandLine parse_command_line(int argc, char** argv);

}  // namespace winnow::server
