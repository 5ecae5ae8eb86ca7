// SPDX-License-Identifier: MIT
#pragma once
// The server's configuration: a value built from JSON (the embedded default, overlaid by a file,
// overlaid by command-line flags), checked once by validate(), then immutable. Units in the names.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace winnow::server {

struct ServerConfig {
  std::uint32_t domain_id = 0;
  std::string server_id;              ///< empty = the host name; must stay the same across restarts
  /// Cyclone DDS configuration (XML, or file:// URIs, as CYCLONEDDS_URI takes them). Used only
  /// when the CYCLONEDDS_URI environment variable is unset; empty = the loopback-only default.
  std::string dds_config;
  int workers = 0;                    ///< jobs in parallel; 0 = one per core
  int threads_per_job = 1;            ///< engine threads of one job (a request may ask for fewer)
  std::filesystem::path archive_dir = "winnow-archive";
  /// empty = <archive_dir>/journal.sqlite. Each server needs its own: a second server on the same
  /// journal (or log file) refuses to start (README "Faults": several servers on one archive folder)
  std::filesystem::path journal_path;
  std::filesystem::path log_file;     ///< empty = <archive_dir>/winnowd.log; "-" = console only
  std::string log_level = "info";     ///< trace | debug | info | warn | error | critical | off
  double status_interval_s = 0.2;     ///< at most one JobStatus and one SeparationSample per job per interval
  double retention_s = 3600.0;        ///< finished jobs' DDS instances are disposed after this
  double drain_timeout_s = 10.0;      ///< on SIGTERM, running jobs get this long to finish
  double crop_set_wait_s = 2.0;       ///< a request naming an unknown crop set waits this long for it
  std::size_t max_string_bytes = 256; ///< longest job id, owner, preset or crop set id accepted
  std::size_t max_queue = 10000;      ///< queued jobs beyond this are rejected
  double max_simulated_s = 600.0;     ///< settle + agitation + duration of one job
  double max_bodies = 200000.0;       ///< grains + straw nodes of one job (experiment::body_count)
  /// Time steps of one job: (taps + settle_s + agitation_s + duration_s) / dt, an upper bound of
  /// what it steps. The default experiment takes 2.7e6 (dt 5.7 µs, 15 s with its taps); 1e8 is
  /// max_simulated_s = 600 s at that dt.
  double max_steps = 1e8;
  std::size_t max_snapshots = 200;    ///< settings.snapshot_times_s entries of one job
  /// The snapshots of one job held in memory until archived: count × (32 B per grain + 24 B per
  /// straw node + 8 B per straw + 16 B), experiment::body_count's bodies; 256 MiB is 200 snapshots
  /// of 0.5 MB, the default experiment's.
  double max_snapshot_bytes = 268435456.0;
  /// Runs of one job that may end with this server's death (SIGKILL, out of memory, a crash)
  /// before the job is failed instead of run again (counted in the journal).
  int max_attempts = 3;
  /// A finished run whose archive cannot be written (a full or failing disk: ENOSPC, EIO, a failed
  /// fsync) keeps its result in memory and is archived again, 1 s, 2 s, 4 s … 30 s apart, for this
  /// long; only then is the job failed, naming the error (README "Faults").
  double archive_retry_s = 600.0;
  /// A running job's whole state is written to `<archive_dir>/<id>.ckpt` every this many seconds
  /// of wall time and when the server stops it (drain, shutdown, hand-over); a job that runs again
  /// (restart, requeue, takeover with a shared archive folder) resumes from it. 0 = off.
  double checkpoint_interval_s = 300.0;
  bool share_work = true;             ///< elect one owner per job through JobClaim (README "Several servers on one domain")
  double claim_settle_s = 0.3;        ///< a bid is decided this long after it is written (the others' bids arrive)
  /// With DDS Security (README "Security"): a request's and a cancel's owner is the identity of
  /// its writer, read from its partition `owner.<name>` (the permissions let each client write
  /// only in its own). A request with another owner is rejected, a cancel of another's job ignored.
  bool owner_from_identity = false;

  [[nodiscard]] std::filesystem::path resolved_journal_path() const;
  [[nodiscard]] std::filesystem::path resolved_log_file() const;
  [[nodiscard]] int resolved_workers() const;
};

/// The embedded default configuration (the same as deploy/winnowd.json).
[[nodiscard]] const nlohmann::json& default_config_json();

/// Overlays `document` on `config`; every problem (unknown key, wrong type) is appended to errors.
void apply_json(const nlohmann::json& document, ServerConfig& config, std::vector<std::string>& errors);

/// Range checks, each error naming its field.
[[nodiscard]] std::vector<std::string> validate(const ServerConfig& config);

[[nodiscard]] nlohmann::json to_json(const ServerConfig& config);

/// The loopback-only Cyclone DDS configuration (deploy/cyclonedds-loopback.xml).
[[nodiscard]] const std::string& loopback_dds_config();

}  // namespace winnow::server
