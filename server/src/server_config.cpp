// SPDX-License-Identifier: MIT
#include "winnow/server/server_config.hpp"

#include "winnow/msg/topics.hpp"

#include <thread>

namespace winnow::server {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string& loopback_dds_config() { return msg::loopback_dds_config(); }

const json& default_config_json() {
  static const json config = to_json(ServerConfig{});
  return config;
}

fs::path ServerConfig::resolved_journal_path() const {
  return journal_path.empty() ? archive_dir / "journal.sqlite" : journal_path;
}
fs::path ServerConfig::resolved_log_file() const {
  return log_file.empty() ? archive_dir / "winnowd.log" : log_file;
}
int ServerConfig::resolved_workers() const {
  if (workers > 0) return workers;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

namespace {

template <class T>
void read_field(const json& document, const char* key, T& target, std::vector<std::string>& errors) {
  const auto it = document.find(key);
  if (it == document.end()) return;
  try {
    if constexpr (std::is_same_v<T, fs::path>) {
      target = it->template get<std::string>();
    } else if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      if (!it->is_number_integer()) throw std::invalid_argument("expected an integer");
      if (std::is_unsigned_v<T> && it->template get<std::int64_t>() < 0) throw std::invalid_argument("expected ≥ 0");
      target = it->template get<T>();
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!it->is_boolean()) throw std::invalid_argument("expected true or false");
      target = it->template get<bool>();
    } else if constexpr (std::is_same_v<T, double>) {
      if (!it->is_number()) throw std::invalid_argument("expected a number");
      target = it->template get<double>();
    } else {
      if (!it->is_string()) throw std::invalid_argument("expected a string");
      target = it->template get<T>();
    }
  } catch (const std::exception& e) {
    errors.push_back(std::string(key) + ": " + e.what());
  }
}

}  // namespace

void apply_json(const json& document, ServerConfig& config, std::vector<std::string>& errors) {
  if (!document.is_object()) {
    errors.emplace_back("configuration: expected a JSON object");
    return;
  }
  const json known = to_json(ServerConfig{});
  for (const auto& [key, value] : document.items()) {
    if (!known.contains(key)) errors.push_back(key + ": unknown setting (known: see `winnowd --print-default-config`)");
  }
  read_field(document, "domain_id", config.domain_id, errors);
  read_field(document, "server_id", config.server_id, errors);
  read_field(document, "dds_config", config.dds_config, errors);
  read_field(document, "workers", config.workers, errors);
  read_field(document, "threads_per_job", config.threads_per_job, errors);
  read_field(document, "archive_dir", config.archive_dir, errors);
  read_field(document, "journal_path", config.journal_path, errors);
  read_field(document, "log_file", config.log_file, errors);
  read_field(document, "log_level", config.log_level, errors);
  read_field(document, "status_interval_s", config.status_interval_s, errors);
  read_field(document, "retention_s", config.retention_s, errors);
  read_field(document, "drain_timeout_s", config.drain_timeout_s, errors);
  read_field(document, "crop_set_wait_s", config.crop_set_wait_s, errors);
  read_field(document, "max_string_bytes", config.max_string_bytes, errors);
  read_field(document, "max_queue", config.max_queue, errors);
  read_field(document, "max_simulated_s", config.max_simulated_s, errors);
  read_field(document, "max_bodies", config.max_bodies, errors);
  read_field(document, "max_steps", config.max_steps, errors);
  read_field(document, "max_snapshots", config.max_snapshots, errors);
  read_field(document, "max_snapshot_bytes", config.max_snapshot_bytes, errors);
  read_field(document, "max_attempts", config.max_attempts, errors);
  read_field(document, "archive_retry_s", config.archive_retry_s, errors);
  read_field(document, "checkpoint_interval_s", config.checkpoint_interval_s, errors);
  read_field(document, "share_work", config.share_work, errors);
  read_field(document, "claim_settle_s", config.claim_settle_s, errors);
  read_field(document, "owner_from_identity", config.owner_from_identity, errors);
}

std::vector<std::string> validate(const ServerConfig& c) {
  std::vector<std::string> errors;
  auto require = [&](bool ok, const std::string& field, const std::string& expected) {
    if (!ok) errors.push_back(field + ": expected " + expected);
  };
  require(c.domain_id <= 232, "domain_id = " + std::to_string(c.domain_id), "0..232");
  require(c.workers >= 0 && c.workers <= 1024, "workers = " + std::to_string(c.workers), "0 (one per core) .. 1024");
  require(c.threads_per_job >= 1 && c.threads_per_job <= 256, "threads_per_job", "1..256");
  require(!c.archive_dir.empty(), "archive_dir", "a folder");
  static const std::vector<std::string> levels{"trace", "debug", "info", "warn", "error", "critical", "off"};
  require(std::find(levels.begin(), levels.end(), c.log_level) != levels.end(), "log_level = " + c.log_level,
          "trace, debug, info, warn, error, critical or off");
  require(c.status_interval_s >= 0.01 && c.status_interval_s <= 60, "status_interval_s", "0.01..60");
  require(c.retention_s >= 0, "retention_s", "≥ 0");
  require(c.drain_timeout_s >= 0 && c.drain_timeout_s <= 3600, "drain_timeout_s", "0..3600");
  require(c.crop_set_wait_s >= 0 && c.crop_set_wait_s <= 60, "crop_set_wait_s", "0..60");
  require(c.max_string_bytes >= 16 && c.max_string_bytes <= 65536, "max_string_bytes", "16..65536");
  require(c.max_queue >= 1, "max_queue", "≥ 1");
  require(c.max_simulated_s > 0, "max_simulated_s", "> 0");
  require(c.max_bodies > 0, "max_bodies", "> 0");
  require(c.max_steps >= 1, "max_steps", "≥ 1");
  require(c.max_snapshots <= 100000, "max_snapshots = " + std::to_string(c.max_snapshots), "0..100000");
  require(c.max_snapshot_bytes >= 0, "max_snapshot_bytes", "≥ 0");
  require(c.max_attempts >= 1 && c.max_attempts <= 1000, "max_attempts = " + std::to_string(c.max_attempts),
          "1..1000");
  require(c.archive_retry_s >= 0 && c.archive_retry_s <= 86400, "archive_retry_s", "0..86400");
  require(c.checkpoint_interval_s >= 0 && c.checkpoint_interval_s <= 86400,
          "checkpoint_interval_s = " + json(c.checkpoint_interval_s).dump(), "0 (off) .. 86400 seconds");
  require(c.claim_settle_s >= 0 && c.claim_settle_s <= 10, "claim_settle_s", "0..10");
  return errors;
}

json to_json(const ServerConfig& c) {
  return json{{"domain_id", c.domain_id},
              {"server_id", c.server_id},
              {"dds_config", c.dds_config},
              {"workers", c.workers},
              {"threads_per_job", c.threads_per_job},
              {"archive_dir", c.archive_dir.string()},
              {"journal_path", c.journal_path.string()},
              {"log_file", c.log_file.string()},
              {"log_level", c.log_level},
              {"status_interval_s", c.status_interval_s},
              {"retention_s", c.retention_s},
              {"drain_timeout_s", c.drain_timeout_s},
              {"crop_set_wait_s", c.crop_set_wait_s},
              {"max_string_bytes", c.max_string_bytes},
              {"max_queue", c.max_queue},
              {"max_simulated_s", c.max_simulated_s},
              {"max_bodies", c.max_bodies},
              {"max_steps", c.max_steps},
              {"max_snapshots", c.max_snapshots},
              {"max_snapshot_bytes", c.max_snapshot_bytes},
              {"max_attempts", c.max_attempts},
              {"archive_retry_s", c.archive_retry_s},
              {"checkpoint_interval_s", c.checkpoint_interval_s},
              {"share_work", c.share_work},
              {"claim_settle_s", c.claim_settle_s},
              {"owner_from_identity", c.owner_from_identity}};
}

}  // namespace winnow::server
