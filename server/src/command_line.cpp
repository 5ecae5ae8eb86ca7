// SPDX-License-Identifier: MIT
#include "winnow/server/server.hpp"

#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>

namespace winnow::server {

CommandLine parse_command_line(int argc, char** argv) {
  CLI::App app{"winnowd — the winnow DEM separation server over Cyclone DDS"};
  app.set_version_flag("--version", "winnowd " WINNOW_VERSION);
  std::string config_file, server_id, archive_dir, log_level, log_file;
  int domain = -1, workers = -1, threads_per_job = -1;
  bool print_default = false, check_only = false;
  // Each flag overrides its configuration field; the defaults are the embedded configuration's
  // (winnowd --print-default-config), told here.
  app.add_option("-c,--config", config_file, "JSON configuration file (over the embedded default)");
  app.add_option("-d,--domain", domain, "DDS domain id (0..232; default 0)");
  app.add_option("--server-id", server_id, "server id (default: host name); keep it across restarts");
  app.add_option("--archive-dir", archive_dir, "folder of the HDF5 archive, journal and log (default ./winnow-archive)");
  app.add_option("-w,--workers", workers, "jobs in parallel (0 = one per core; default 0)");
  app.add_option("--threads-per-job", threads_per_job, "engine threads of one job (default 1)");
  app.add_option("-l,--log-level", log_level, "trace, debug, info, warn, error, critical or off (default info)");
  app.add_option("--log-file", log_file, "log file ('-' = console only)");
  app.add_flag("--print-default-config", print_default, "print the embedded default configuration and exit");
  app.add_flag("--check", check_only, "load and validate the configuration, print it, and exit");
  CommandLine out;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a bad argument exits 2, as in winnow and winnow-run (README
    // "Exit codes"), not CLI11's own codes (105, 109, …).
    out.exit_code = app.exit(e) == 0 ? 0 : 2;
    return out;
  }
  if (print_default) {
    std::cout << default_config_json().dump(2) << '\n';
    return out;
  }
  auto config = std::make_unique<ServerConfig>();
  std::vector<std::string> errors;
  if (!config_file.empty()) {
    std::ifstream in(config_file);
    if (!in) {
      std::cerr << "winnowd: cannot open configuration " << config_file << "\n";
      out.exit_code = 2;
      return out;
    }
    try {
      apply_json(nlohmann::json::parse(in), *config, errors);
    } catch (const nlohmann::json::parse_error& e) {
      errors.push_back(config_file + ": not valid JSON: " + e.what());
    }
  }
  if (domain >= 0) config->domain_id = static_cast<std::uint32_t>(domain);
  if (!server_id.empty()) config->server_id = server_id;
  if (!archive_dir.empty()) config->archive_dir = archive_dir;
  if (workers >= 0) config->workers = workers;
  if (threads_per_job >= 0) config->threads_per_job = threads_per_job;
  if (!log_level.empty()) config->log_level = log_level;
  if (!log_file.empty()) config->log_file = log_file;
  for (const auto& e : validate(*config)) errors.push_back(e);
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << "winnowd: configuration: " << e << '\n';
    std::cerr << "winnowd: fix the configuration (see `winnowd --print-default-config`)\n";
    out.exit_code = 2;
    return out;
  }
  if (check_only) {
    std::cout << to_json(*config).dump(2) << '\n';
    return out;
  }
  out.config = std::move(config);
  return out;
}

}  // namespace winnow::server
