// SPDX-License-Identifier: MIT
// winnow: the client CLI of the winnow service (README "Client CLI").
#include "archive_commands.hpp"
#include "bus_commands.hpp"
#include "completion.hpp"
#include "exit_codes.hpp"
#include "study_commands.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <iostream>
#include <string_view>

namespace {
std::int64_t now_unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

int main(int argc, char** argv) {
  using namespace winnow::client;
  CLI::App app{"winnow — submit, watch and analyse DEM separation experiments on winnowd servers"};
  app.set_version_flag("--version", "winnow " WINNOW_VERSION);
  app.require_subcommand(1);
  // Defaults in --help; global options (--domain, --timeout) also after the subcommand.
  app.option_defaults()->always_capture_default();
  app.fallthrough();
  Options options;
  app.add_option("-d,--domain", options.domain_id, "DDS domain id (default $WINNOW_DOMAIN or 0)")
      ->envname("WINNOW_DOMAIN")
      ->check(CLI::Range(0, 232));  // Cyclone DDS 0.10's domain ids (its port mapping)
  app.add_option("-t,--timeout", options.timeout_s, "seconds to wait for a server or an answer")->check(CLI::PositiveNumber);
  app.add_option("--settle", options.settle_s, "status/list with no ids: seconds the servers' statuses get after the first match")->check(CLI::PositiveNumber);
  app.add_option("--identity", options.identity,
                 "with DDS Security: this client's identity (its certificate's CN); requests, cancels and crop sets "
                 "go in the partition owner.<identity>, and it is a request's default owner (default $WINNOW_IDENTITY)")
      ->envname("WINNOW_IDENTITY")
      ->check([](const std::string& name) -> std::string {
        // A partition name, not a pattern: no '*', '?' or '[' (deploy/security/make-identities.sh's names).
        for (char c : name) {
          const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                          c == '.' || c == '-';
          if (!ok) return "'" + name + "': use letters, digits, '_', '.' and '-' (a certificate CN)";
        }
        return {};
      });

  SubmitArgs submit_args;
  auto* submit_cmd = app.add_subcommand("submit", "submit a job; prints its id");
  submit_cmd->add_option("-f,--file", submit_args.file, "JSON job file: {\"preset\", \"crop\", \"settings\", \"job_id\", \"priority\", \"owner\"}");
  submit_cmd->add_option("--id", submit_args.job_id, "job id (default: a new UUID)");
  submit_cmd->add_option("-p,--preset", submit_args.preset, "preset under the job: default or small");
  submit_cmd->add_option("--crop-set", submit_args.crop_set, "a named crop set the server knows");
  submit_cmd->add_option("--crop-file", submit_args.crop_file, "publish this crop set file first");
  submit_cmd->add_option("-s,--set", submit_args.sets, "crop.<field>=<value> or settings.<field>=<value>");
  submit_cmd->add_option("--priority", submit_args.priority, "higher runs first")->each([&](const std::string&) { submit_args.priority_given = true; });
  submit_cmd->add_option("--owner", submit_args.owner, "owner (default --identity, else $USER, else the account name)");
  submit_cmd->add_flag("-w,--wait", submit_args.wait, "wait until the job ends; print the fit");
  submit_cmd->add_flag("--watch", submit_args.watch, "watch the live curve until the job ends");
  submit_cmd->add_flag("--json", submit_args.json, "with --wait: print the result as JSON");

  std::vector<std::string> status_ids;
  bool json = false, plain = false, curve = false, wait = false;
  JobFilter filter;
  std::string since;
  const std::vector<std::string> states{"queued", "running", "done", "failed", "cancelled", "rejected"};
  auto add_filters = [&](CLI::App* cmd) {
    cmd->add_option("--state", filter.state, "only jobs in this state")->check(CLI::IsMember(states));
    cmd->add_option("--owner", filter.owner, "only jobs of this owner (submit --owner, default $USER)");
    cmd->add_option("--since", since, "only jobs updated (history: finished) since: an age (30s, 10min, 2h, 3d) or a UTC time (2026-12-15T09:00:00Z)");
  };
  auto* status_cmd = app.add_subcommand("status", "state of jobs (all known when no id is given)");
  status_cmd->add_option("job_ids", status_ids, "job ids");
  status_cmd->add_flag("--json", json, "one JSON object per line");
  add_filters(status_cmd);

  auto* list_cmd = app.add_subcommand("list", "servers and every job they report");
  list_cmd->add_flag("--json", json, "one JSON object per line");
  add_filters(list_cmd);

  std::string history_archive = "winnow-archive";
  auto* history_cmd = app.add_subcommand("history", "finished jobs read from an archive folder, beyond the servers' retention (like sacct)");
  history_cmd->add_option("--archive", history_archive, "the servers' archive folder");
  history_cmd->add_flag("--json", json, "one JSON object per line");
  add_filters(history_cmd);

  std::string job_id, reason, format = "csv", archive, output, preset, settings_file, design;
  auto* watch_cmd = app.add_subcommand("watch", "live curve S(t) and progress until the job ends");
  watch_cmd->add_option("job_id", job_id)->required();
  watch_cmd->add_flag("--plain", plain, "no redrawing (for logs)");
  watch_cmd->add_flag("--json", json, "one JSON line per update, then {\"result\": …}");

  std::vector<std::string> cancel_ids;
  auto* cancel_cmd = app.add_subcommand("cancel", "cancel queued or running jobs");
  cancel_cmd->add_option("job_ids", cancel_ids, "job ids")->required();
  cancel_cmd->add_option("--reason", reason, "why (shown in the status)");

  auto* result_cmd = app.add_subcommand("result", "fit and curve of a finished job");
  result_cmd->add_option("job_id", job_id)->required();
  result_cmd->add_flag("--json", json, "as JSON, with the curve");
  result_cmd->add_flag("--curve", curve, "print the curve as t,S lines");
  result_cmd->add_flag("-w,--wait", wait, "wait until the job ends");

  auto* export_cmd = app.add_subcommand("export", "write a job's curve as CSV or JSON");
  export_cmd->add_option("job_id", job_id)->required();
  export_cmd->add_option("--format", format, "csv or json");
  export_cmd->add_option("--archive", archive, "read the HDF5 archive (file or archive folder) instead of the bus");
  export_cmd->add_option("-o,--output", output, "output file (default stdout)");

  std::string crop_file;
  auto* crop_cmd = app.add_subcommand("crop-set", "publish a named crop set: {\"set_id\", \"preset\", \"crop\": {…}}");
  crop_cmd->add_option("file", crop_file)->required();

  int parallel = 0;
  auto* eval_cmd = app.add_subcommand("eval", "JSON lines of crop sets on stdin → one JSON result line each, in order, as each is done");
  eval_cmd->add_option("-p,--preset", preset, "preset under every line that names none (default: default)");
  eval_cmd->add_option("--settings", settings_file, "JSON object of settings for every line");
  eval_cmd->add_option("--parallel", parallel, "at most this many jobs in flight (0: every line as soon as it is read)")
      ->check(CLI::NonNegativeNumber);

  auto* sweep_cmd = app.add_subcommand("sweep", "expand a design into jobs, run them, write a table");
  sweep_cmd->add_option("design", design, "design file (README \"Client CLI\")")->required();
  sweep_cmd->add_option("-o,--output", output, "sweep file for `winnow analyse` (JSON)");
  sweep_cmd->add_flag("--json", json, "print the table as JSON lines");

  AnalyseArgs analyse_args;
  auto* analyse_cmd = app.add_subcommand("analyse", "sensitivity analysis of a finished sweep");
  analyse_cmd->add_option("sweep", analyse_args.sweep_file, "sweep file written by `winnow sweep -o`")->required();
  analyse_cmd->add_option("-r,--response", analyse_args.response,
                          "t80_raw_s (default), t80_fit_s, t50_fit_s, t90_fit_s, t80_weibull_s (extrapolated beyond a curve), "
                          "S (with --at-s), a, b, r2, rmse");
  analyse_cmd->add_option("--at-s", analyse_args.at_s, "with --response S: seconds after release at which S is read");
  analyse_cmd->add_flag("--allow-missing", analyse_args.allow_missing,
                        "analyse the runs that have the response (the others are named); default: refuse");
  analyse_cmd->add_flag("--main-effects-only", analyse_args.main_effects_only, "no two-factor interactions");
  analyse_cmd->add_flag("--json", analyse_args.json, "as JSON");

  std::string measured_file, sweep_file, compare_archive = "winnow-archive";
  std::vector<std::string> compare_ids;
  double tolerance = 0.0;
  auto* compare_cmd = app.add_subcommand("compare", "a measured curve (CSV t,S) against archived jobs: RMSE, t_0.8, envelope");
  compare_cmd->add_option("measured", measured_file, "CSV of t,S (header optional, # comments)")->required();
  compare_cmd->add_option("job_ids", compare_ids, "archived jobs to compare with");
  compare_cmd->add_option("--sweep", sweep_file, "take the finished runs of this sweep file");
  compare_cmd->add_option("--archive", compare_archive, "archive folder (default ./winnow-archive)");
  compare_cmd->add_option("--tolerance", tolerance, "envelope tolerance in S")->check(CLI::NonNegativeNumber);
  compare_cmd->add_flag("--json", json, "as JSON");

  std::string completion_shell;
  auto* completion_cmd = app.add_subcommand("completion", "print a shell completion script: source <(winnow completion bash)");
  completion_cmd->add_option("shell", completion_shell, "the shell")->required()->check(CLI::IsMember({"bash"}));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? exit_code::ok : exit_code::usage;
  }
  // One source for a request's default owner (fill_request), whether --identity or the variable gave it.
  if (!options.identity.empty()) setenv("WINNOW_IDENTITY", options.identity.c_str(), 1);
  if (!since.empty()) {
    std::string error;
    filter.since_ns = parse_since(since, now_unix_ns(), error);
    if (!filter.since_ns) {
      std::cerr << "winnow: " << error << "\n";
      return exit_code::usage;
    }
  }
  if (completion_cmd->parsed()) {
    std::cout << bash_completion(app, "winnow");
    return exit_code::ok;
  }
  try {
    if (submit_cmd->parsed()) return submit(options, submit_args);
    if (status_cmd->parsed()) return status(options, status_ids, filter, json);
    if (list_cmd->parsed()) return list(options, filter, json);
    if (history_cmd->parsed()) return history(history_archive, filter, json);
    if (watch_cmd->parsed()) return watch(options, job_id, plain, json);
    if (cancel_cmd->parsed()) return cancel(options, cancel_ids, reason);
    if (result_cmd->parsed()) return result(options, job_id, json, curve, wait);
    if (export_cmd->parsed()) return export_curve(options, job_id, format, archive, output);
    if (crop_cmd->parsed()) return put_crop_set(options, crop_file);
    if (eval_cmd->parsed()) return eval(options, preset.empty() ? "default" : preset, settings_file, parallel);
    if (sweep_cmd->parsed()) return sweep(options, design, output, json);
    if (analyse_cmd->parsed()) return analyse(options, analyse_args);
    if (compare_cmd->parsed()) return compare(measured_file, compare_ids, sweep_file, compare_archive, tolerance, json);
  } catch (const winnow::dds::Error& e) {
    const bool refused = std::string_view(e.what()).find("Not Allowed By Security") != std::string_view::npos;
    std::cerr << "winnow: DDS error: " << e.what()
              << (refused ? " (this identity's DDS Security permissions do not allow it: --identity must be the CN of "
                            "the certificate in CYCLONEDDS_URI, and a client may only write requests, cancels and "
                            "crop sets; README \"Security\")\n"
                          : " (check CYCLONEDDS_URI and the domain id; ids above 232 do not work)\n");
    return exit_code::bus_error;
  } catch (const std::exception& e) {
    std::cerr << "winnow: " << e.what() << "\n";
    return exit_code::bus_error;
  }
  return exit_code::usage;
}
