// SPDX-License-Identifier: MIT
#include "winnow/runner/runner.hpp"

#include "winnow/analysis/curve_summary.hpp"
#include "winnow/archive/checkpoint.hpp"
#include "winnow/analysis/fit_json.hpp"
#include "winnow/config/experiment_json.hpp"
#include "winnow/config/field_reference.hpp"
#include "winnow/engine/straw.hpp"
#include "winnow/experiment/bending_test.hpp"
#include "winnow/experiment/bulk_density_test.hpp"
#include "winnow/experiment/experiment.hpp"
#include "winnow/experiment/repose_test.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <sstream>
#include <utility>

namespace winnow::runner {
namespace {

using nlohmann::json;

// Progress on stderr, at most a few times a second; with a checkpoint file, the run's state
// written there every `interval` of wall time (at the end of a sample interval).
class ConsoleProgress final : public experiment::ExperimentObserver {
 public:
  explicit ConsoleProgress(bool quiet, std::string checkpoint = {}, double interval_s = 300.0)
      : m_quiet(quiet), m_checkpoint(std::move(checkpoint)), m_interval(interval_s), m_last_checkpoint(std::chrono::steady_clock::now()) {}
  bool checkpoint_due() override {
    return !m_checkpoint.empty() &&
           std::chrono::steady_clock::now() - m_last_checkpoint >= std::chrono::duration<double>(m_interval);
  }
  void on_checkpoint(const engine::StateRecord& record) override {
    const auto start = std::chrono::steady_clock::now();
    std::uintmax_t bytes = 0;
    try {
      bytes = archive::write_checkpoint(m_checkpoint, record);
    } catch (const std::exception& e) {
      // The run goes on (the previous checkpoint, if any, is still whole); the next interval tries again.
      std::fprintf(stderr, "\nwinnow-run: the checkpoint was not written: %s\n", e.what());
      m_last_checkpoint = std::chrono::steady_clock::now();
      return;
    }
    m_last_checkpoint = std::chrono::steady_clock::now();
    if (m_quiet) return;
    std::fprintf(stderr, "\nwinnow-run: checkpoint %s: step %llu, t = %.3f s, %.1f MB in %.0f ms\n", m_checkpoint.c_str(),
                 static_cast<unsigned long long>(record.scalar<std::uint64_t>("engine.steps")),
                 record.scalar<double>("engine.time_s"), 1e-6 * static_cast<double>(bytes),
                 1e3 * std::chrono::duration<double>(m_last_checkpoint - start).count());
  }
  void on_progress(const experiment::Progress& p) override {
    if (m_quiet) return;
    const auto now = std::chrono::steady_clock::now();
    if (p.phase != experiment::Phase::done && now - m_last < std::chrono::milliseconds(250)) return;
    m_last = now;
    std::fprintf(stderr, "\r%-10s %5.1f %%  t = %7.3f s  S = %5.3f  steps = %llu", experiment::to_string(p.phase),
                 100.0 * p.fraction_done, p.simulated_s, p.separated_fraction,
                 static_cast<unsigned long long>(p.steps));
    if (p.phase == experiment::Phase::done) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  bool m_quiet;
  std::string m_checkpoint;
  double m_interval;
  std::chrono::steady_clock::time_point m_last{}, m_last_checkpoint;
};

// The curve summary (analysis::summarize_curve, as winnowd reports it) as the fit object of every
// output (analysis/fit_json.hpp).
json fit_json(const experiment::ExperimentResult& result) {
  std::vector<double> t, s;
  for (const auto& p : result.curve) {
    t.push_back(p.t_s);
    s.push_back(p.fraction);
  }
  return analysis::fit_json(analysis::summarize_curve(t, s));
}

// The virtual three-point bending test of the crop set's straw (calibration, DESIGN §2.1).
int bending_test(const experiment::CropParameters& crop, int segments, double span_m, double load_n) {
  const auto properties = experiment::straw_properties(crop);
  if (span_m <= 0.0) span_m = 0.8 * crop.straw_length_m;
  if (load_n <= 0.0) {
    // A load that bends the straw by about 1 % of the span: small deflection, linear theory holds.
    const double i_b = engine::straw_second_moment_m4(properties);
    load_n = 48.0 * crop.straw_bending_modulus_pa * i_b * (0.01 * span_m) / std::pow(span_m, 3);
  }
  try {
    const auto r = experiment::three_point_bending_test(properties, crop.straw_length_m, segments, span_m, load_n);
    const json out = {{"type", "bending_test"},
                      {"segments", segments},
                      {"span_m", r.span_m},
                      {"load_n", load_n},
                      {"deflection_m", r.deflection_m},
                      {"slope_n_per_m", r.slope_n_per_m},
                      {"theory_slope_n_per_m", r.theory_slope_n_per_m},
                      {"implied_bending_modulus_pa", r.implied_bending_modulus_pa},
                      {"crop_bending_modulus_pa", crop.straw_bending_modulus_pa},
                      {"relative_difference", r.implied_bending_modulus_pa / crop.straw_bending_modulus_pa - 1.0},
                      {"converged", r.converged},
                      {"steps", r.steps}};
    std::cout << out.dump() << "\n";
    return r.converged ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "winnow-run: the bending test is rejected: " << e.what() << "\n";
    return 2;
  }
}

// The model's inputs the kernel-only calibration tests (bulk density, repose) print beside their figure.
json kernel_test_inputs(const experiment::ExperimentConfig& config, std::uint64_t seed) {
  const auto& c = config.crop;
  const char* spread = c.grain_radius_spread == experiment::SpreadKind::none      ? "none"
                       : c.grain_radius_spread == experiment::SpreadKind::uniform ? "uniform"
                                                                                  : "normal";
  return {{"grain_radius_m", c.grain_radius_m},
          {"grain_mass_kg", c.grain_mass_kg},
          {"grain_radius_spread", spread},
          {"grain_radius_spread_m", c.grain_radius_spread_m},
          {"grain_youngs_modulus_pa", c.grain_youngs_modulus_pa},
          {"steel_youngs_modulus_pa", c.steel_youngs_modulus_pa},
          {"grain_grain_friction", c.grain_grain_friction},
          {"grain_steel_friction", c.grain_steel_friction},
          {"grain_grain_restitution", c.grain_grain_restitution},
          {"grain_steel_restitution", c.grain_steel_restitution},
          {"grain_rolling_friction", c.grain_rolling_friction},
          {"normal_model", config.settings.normal_model == engine::NormalModel::hertz ? "hertz" : "linear"},
          {"seed", seed}};
}

// The virtual bulk density test of the crop set's kernels (calibration, DESIGN §6).
int bulk_density_test(const experiment::ExperimentConfig& config, std::size_t kernels, bool periodic, bool quiet) {
  experiment::BulkDensityTestSettings settings;
  settings.kernel_count = kernels;
  settings.lateral = periodic ? engine::LateralBoundary::periodic : engine::LateralBoundary::walls;
  settings.seed = config.settings.seed;
  settings.threads = config.settings.threads;
  const auto& c = config.crop;
  try {
    const auto start = std::chrono::steady_clock::now();
    const auto r = experiment::bulk_density_test(c, config.settings.normal_model, settings);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto vec = [](const engine::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); };
    const json out = {
        {"type", "bulk_density_test"},
        {"bulk_density_kg_per_m3", r.bulk_density_kg_per_m3},
        {"solid_fraction", r.solid_fraction},
        {"kernel_density_kg_per_m3", r.kernel_density_kg_per_m3},
        {"whole_bed_density_kg_per_m3", r.whole_bed_density_kg_per_m3},
        {"bed_height_m", r.bed_height_m},
        {"region", {{"lower_m", vec(r.region.lower)}, {"upper_m", vec(r.region.upper)}}},
        {"kernels_centred_in_region", r.kernels_centred_in_region},
        {"kernel_count", r.kernel_count},
        {"box_side_m", r.box_side_m},
        {"lateral", periodic ? "periodic" : "walls"},
        {"settle_time_s", r.settle_time_s},
        {"hit_cap", r.hit_cap},
        {"max_settle_s", settings.max_settle_s},
        {"kinetic_energy_per_kernel_j", r.kinetic_energy_per_kernel_j},
        {"energy_threshold_j", r.energy_threshold_j},
        {"dt_s", r.dt_s},
        {"steps", r.steps},
        {"wall_s", wall_s},
        {"inputs", kernel_test_inputs(config, settings.seed)}};
    std::cout << out.dump() << "\n";
    if (!quiet) {
      std::fprintf(stderr,
                   "winnow-run: bulk density %.0f kg/m^3 (solid fraction %.4f x kernel density %.0f kg/m^3; wheat "
                   "740-800), %zu kernels, bed %.1f mm high in a %.1f mm box, settled in %.2f s%s, %.1f s wall\n",
                   r.bulk_density_kg_per_m3, r.solid_fraction, r.kernel_density_kg_per_m3, r.kernel_count,
                   1e3 * r.bed_height_m, 1e3 * r.box_side_m, r.settle_time_s,
                   r.hit_cap ? " (CAP HIT: not settled)" : "", wall_s);
    }
    return r.hit_cap ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "winnow-run: the bulk density test is rejected: " << e.what() << "\n";
    return 2;
  }
}

// The virtual angle-of-repose test of the crop set's kernels (calibration, repose_test.hpp).
int repose_test(const experiment::ExperimentConfig& config, std::size_t kernels, bool quiet) {
  experiment::ReposeTestSettings settings;
  settings.kernel_count = kernels;
  settings.seed = config.settings.seed;
  settings.threads = config.settings.threads;
  const auto& c = config.crop;
  try {
    const auto start = std::chrono::steady_clock::now();
    const auto r = experiment::repose_test(c, config.settings.normal_model, settings);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    constexpr double degree = 180.0 / std::numbers::pi;
    json profile = json::array();
    for (const auto& [rho, h] : r.heap.profile_m) profile.push_back(json::array({rho, h}));
    json quadrants = json::array();
    for (double a : r.heap.quadrant_angle_rad) quadrants.push_back(std::isfinite(a) ? json(a * degree) : json(nullptr));
    const json out = {
        {"type", "repose_test"},
        {"angle_of_repose_deg", r.angle_deg},
        {"heap_formed", r.heap.heap},
        {"quadrant_angles_deg", quadrants},
        {"fit_r2", r.heap.r2},
        {"points_fitted", r.heap.points_fitted},
        {"apex_height_m", r.heap.apex_height_m},
        {"fit_intercept_m", r.heap.intercept_m},
        {"window_fractions", json::array({settings.measurement.lower_fraction, settings.measurement.upper_fraction})},
        {"flank_m", json::array({r.heap.window_inner_m, r.heap.window_outer_m})},
        {"profile_m", profile},
        {"kernel_count", r.kernel_count},
        {"box_side_m", r.box_side_m},
        {"glued_floor_kernels", r.glued_kernels},
        {"floor_coverage", settings.floor_coverage},
        {"pour_rate_per_s", settings.pour_rate_per_s},
        {"pour_s", r.pour_s},
        {"settle_time_s", r.settle_time_s},
        {"hit_cap", r.hit_cap},
        {"max_settle_s", settings.max_settle_s},
        {"kinetic_energy_per_kernel_j", r.kinetic_energy_per_kernel_j},
        {"energy_threshold_j", r.energy_threshold_j},
        {"dt_s", r.dt_s},
        {"steps", r.steps},
        {"wall_s", wall_s},
        {"inputs", kernel_test_inputs(config, settings.seed)}};
    std::cout << out.dump() << "\n";
    if (!quiet && !r.heap.heap) {
      std::fprintf(stderr,
                   "winnow-run: no heap formed: %zu kernels spread into a bed %.1f mm high (less than a kernel above "
                   "the glued floor layer), so the angle of repose is 0 (wheat 25-30), %.1f s wall\n",
                   r.kernel_count, 1e3 * r.heap.apex_height_m, wall_s);
    } else if (!quiet) {
      std::fprintf(stderr,
                   "winnow-run: angle of repose %.1f deg (quadrants %.1f-%.1f; wheat 25-30), %zu kernels poured at "
                   "%.0f/s onto a floor of glued kernels, apex %.1f mm, rolling friction %.3g, settled %.2f s after the "
                   "pour%s, %.1f s wall\n",
                   r.angle_deg,
                   degree * *std::min_element(r.heap.quadrant_angle_rad.begin(), r.heap.quadrant_angle_rad.end()),
                   degree * *std::max_element(r.heap.quadrant_angle_rad.begin(), r.heap.quadrant_angle_rad.end()),
                   r.kernel_count, settings.pour_rate_per_s, 1e3 * r.heap.apex_height_m, c.grain_rolling_friction,
                   r.settle_time_s, r.hit_cap ? " (CAP HIT: not settled)" : "", wall_s);
    }
    return r.hit_cap ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "winnow-run: the repose test is rejected: " << e.what() << "\n";
    return 2;
  }
}

/// Whether a path may be written as a temporary renamed over it: absent, or a regular file (a
/// symlink counts as what it names).
bool replaceable(const std::string& path) {
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  return !std::filesystem::exists(status) || std::filesystem::is_regular_file(status);
}

}  // namespace

int run(const std::vector<std::string>& args) {
  CLI::App app{"winnow-run: run one separation experiment with the engine alone"};
  app.set_version_flag("--version", "winnow-run " WINNOW_VERSION);
  std::string scenario_path, output_path, preset_name;
  int threads = 0;
  bool quiet = false;
  app.add_option("scenario", scenario_path, "experiment JSON file ({\"preset\"?, \"crop\", \"settings\"})");
  app.add_option("-o,--output", output_path, "JSON lines output (default: stdout)");
  app.add_option("-t,--threads", threads, "threads for this run (overrides settings.threads)")->check(CLI::Range(1, 256));
  app.add_option("--print-preset", preset_name, "print the full JSON of a shipped preset and exit");
  app.add_flag("-q,--quiet", quiet, "no progress on stderr");
  bool bend = false;
  int bend_segments = 16;
  double bend_span_m = 0.0, bend_load_n = 0.0;
  app.add_flag("--bending-test", bend, "run the virtual 3-point bending test of the scenario's straw instead");
  app.add_option("--segments", bend_segments, "bending test: segments of the test straw (even, >= 12 for 2 %)")->capture_default_str();
  app.add_option("--span-m", bend_span_m, "bending test: support span [m] (default 0.8 L)");
  app.add_option("--load-n", bend_load_n, "bending test: mid-span load [N] (default: 1 % deflection)");
  bool bulk = false, bulk_periodic = false;
  std::size_t bulk_kernels = 2000;
  app.add_flag("--bulk-density-test", bulk, "pour the scenario's kernels on a closed floor and measure the bulk density instead");
  app.add_option("--kernels", bulk_kernels, "bulk density and repose tests: kernels poured")->capture_default_str()
      ->check(CLI::Range(10, 1000000));
  app.add_flag("--periodic", bulk_periodic, "bulk density test: periodic sides instead of walls (no wall margin)");
  bool field_reference = false, json_schema = false;
  app.add_flag("--field-reference", field_reference, "print the reference of every crop and settings field (Markdown, docs/fields.md) and exit");
  app.add_flag("--json-schema", json_schema, "print the JSON Schema of an experiment file (docs/experiment.schema.json) and exit");
  bool repose = false;
  app.add_flag("--repose-test", repose, "pour the scenario's kernels from a funnel into a heap and measure its angle of repose instead");
  std::string checkpoint_path, resume_path;
  double checkpoint_interval_s = 300.0;
  app.add_option("--checkpoint", checkpoint_path,
                 "write the run's whole state to this file (HDF5, tmp + rename) every --checkpoint-interval of wall "
                 "time; removed when the run has ended and its output is written");
  app.add_option("--checkpoint-interval", checkpoint_interval_s, "seconds of wall time between checkpoints")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--resume", resume_path,
                 "go on from this checkpoint of the same scenario (refused, naming what differs, for another); "
                 "the result equals the uninterrupted run's bit for bit");
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  if (field_reference) {
    std::cout << config::field_reference_markdown();
    return 0;
  }
  if (json_schema) {
    std::cout << config::experiment_schema().dump(2) << "\n";
    return 0;
  }
  if (!preset_name.empty()) {
    const auto p = experiment::preset(preset_name);
    if (!p) {
      std::cerr << "winnow-run: --print-preset " << preset_name << ": no such preset (have: default, small)\n";
      return 2;
    }
    std::cout << config::to_json(*p).dump(2) << "\n";
    return 0;
  }
  if (scenario_path.empty()) {
    std::cerr << "winnow-run: give a scenario file (see examples/experiments/), or --help\n";
    return 2;
  }

  std::optional<experiment::ValidExperiment> checked;
  try {
    std::ifstream in(scenario_path);
    if (!in) {
      std::cerr << "winnow-run: cannot open " << scenario_path << "\n";
      return 2;
    }
    json document = json::parse(in);
    if (threads > 0) document["settings"]["threads"] = threads;
    checked = config::experiment_from_json(document);
  } catch (const json::parse_error& e) {
    std::cerr << "winnow-run: " << scenario_path << " is not valid JSON: " << e.what() << "\n";
    return 2;
  } catch (const config::ConfigErrors& e) {
    std::cerr << "winnow-run: " << scenario_path << " is rejected:\n";
    for (const auto& err : e.errors()) std::cerr << "  " << err.message() << "\n";
    return 2;
  }

  const experiment::ExperimentConfig& config = *checked;
  if (bend) return bending_test(config.crop, bend_segments, bend_span_m, bend_load_n);
  if (bulk) return bulk_density_test(config, bulk_kernels, bulk_periodic, quiet);
  if (repose) return repose_test(config, bulk_kernels, quiet);

  std::optional<engine::StateRecord> resume_from;
  std::uint64_t resumed_at_step = 0;
  if (!resume_path.empty()) {
    try {
      resume_from = archive::read_checkpoint(resume_path);
      const auto at = experiment::check_checkpoint(*checked, *resume_from);
      resumed_at_step = at.steps;
      if (!quiet) {
        std::fprintf(stderr, "winnow-run: resuming from %s: %s, step %llu, t = %.3f s\n", resume_path.c_str(),
                     experiment::to_string(at.phase), static_cast<unsigned long long>(at.steps), at.simulated_s);
      }
    } catch (const std::exception& e) {
      std::cerr << "winnow-run: --resume " << resume_path << " is refused: " << e.what() << "\n";
      return 2;
    }
  }
  // The checkpoint is written as a temporary renamed over it and removed at the end: on a device
  // or a FIFO (as root, /dev/null itself) that replaces or deletes it. Refused before the run.
  if (!checkpoint_path.empty() && !replaceable(checkpoint_path)) {
    std::cerr << "winnow-run: --checkpoint " << checkpoint_path
              << " is refused: it exists and is not a regular file (a checkpoint replaces its file, then removes it)\n";
    return 2;
  }
  ConsoleProgress progress(quiet, checkpoint_path, checkpoint_interval_s);
  if (!quiet) {
    const experiment::TimeStep ts = experiment::time_step(*checked);
    std::fprintf(stderr,
                 "winnow-run: dt = %.4g s: min(stable %.4g s [%s], shortest contact %.4g s [%s] / %g steps); "
                 "%.1f steps in the shortest contact\n",
                 ts.dt_s, ts.limits.stable_dt_s, ts.limits.stable_limited_by.c_str(), ts.limits.shortest_contact_s,
                 ts.limits.contact_limited_by.c_str(), engine::min_steps_per_contact, ts.shortest_contact_steps);
  }
  const auto start = std::chrono::steady_clock::now();
  experiment::ExperimentResult result;
  try {
    result = experiment::run_experiment(*checked, progress, {}, resume_from ? &*resume_from : nullptr);
  } catch (const std::exception& e) {
    std::cerr << "\nwinnow-run: the run failed: " << e.what() << "\n";
    return 1;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const std::string lines = result_lines(config, result, wall_s, resumed_at_step);
  if (output_path.empty()) {
    std::cout << lines;
  } else {
    // A file is written as a temporary renamed over it; a device or a FIFO (/dev/null,
    // /dev/stdout, a pipe) takes the lines as they are: a temporary renamed over it would replace
    // it with a regular file.
    const bool replace = replaceable(output_path);
    const std::string written = replace ? output_path + ".partial" : output_path;
    {
      std::ofstream out(written);
      out << lines;
      out.flush();
      if (!out) {
        std::cerr << "winnow-run: cannot write " << written << "\n";
        return 4;  // a file error: README "Exit codes"
      }
    }
    std::error_code error;
    if (replace) std::filesystem::rename(written, output_path, error);
    if (error) {
      std::cerr << "winnow-run: cannot write " << output_path << ": " << error.message() << "\n";
      std::filesystem::remove(written, error);
      return 4;
    }
  }
  if (!checkpoint_path.empty()) std::filesystem::remove(checkpoint_path);  // the run is complete
  if (!quiet) {
    const json fit = fit_json(result);
    std::cerr << "winnow-run: " << result.grain_count << " kernels, " << result.straw_count << " straws, "
              << result.steps << " steps";
    if (resumed_at_step > 0) std::cerr << " (" << result.steps - resumed_at_step << " of them since the resume)";
    std::cerr << " in " << wall_s << " s";
    if (fit["converged"] == true) {
      std::cerr << "; Weibull a = " << fit["a"] << ", b = " << fit["b"] << ", R² = " << fit["r2"]
                << ", t_0.8 = " << fit["t80_fit_s"] << " s (raw " << fit["t80_raw_s"] << ")";
    } else {
      std::cerr << "; Weibull fit not converged: " << fit["message"].get<std::string>();
    }
    const auto& passage = result.straw_passage;
    std::cerr << "; " << passage.passed << " straws through the grating (" << passage.end_on << " end-on, "
              << passage.tilted << " tilted)\n";
  }
  return 0;
}

std::string result_lines(const experiment::ExperimentConfig& config, const experiment::ExperimentResult& result,
                         double wall_s, std::uint64_t resumed_at_step) {
  const auto vec = [](const engine::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); };
  std::ostringstream lines;
  for (const auto& p : result.curve) lines << json{{"type", "sample"}, {"t_s", p.t_s}, {"S", p.fraction}}.dump() << "\n";
  for (const auto& p : result.straw_passed) {
    lines << json{{"type", "straw_passed"}, {"t_s", p.t_s}, {"mass_kg", p.mass_kg}, {"position_m", vec(p.position_m)},
                  {"axis", vec(p.axis)}, {"tilt_rad", p.tilt_rad}, {"max_bend_rad", p.max_bend_rad},
                  {"end_on", p.end_on}}.dump()
          << "\n";
  }
  const auto& passage = result.straw_passage;
  json summary = {{"type", "result"},
                  {"grain_count", result.grain_count},
                  {"straw_count", result.straw_count},
                  {"straw_mass_kg", result.straw_mass_kg},
                  {"released_grain_mass_kg", result.released_grain_mass_kg},
                  {"reached_stop_fraction", result.reached_stop_fraction},
                  {"steps", result.steps},
                  {"dt_s", result.dt_s},
                  {"dt_rule",
                   {{"stable_dt_s", result.time_step.limits.stable_dt_s},
                    {"stable_limited_by", result.time_step.limits.stable_limited_by},
                    {"shortest_contact_s", result.time_step.limits.shortest_contact_s},
                    {"shortest_contact_pair", result.time_step.limits.contact_limited_by},
                    {"min_steps_per_contact", engine::min_steps_per_contact},
                    {"contact_dt_s", result.time_step.limits.contact_dt_s},
                    {"shortest_contact_steps", result.time_step.shortest_contact_steps}}},
                  {"threads", config.settings.threads},
                  {"wall_s", wall_s},
                  {"resumed_at_step", resumed_at_step},
                  {"steps_per_s", static_cast<double>(result.steps - resumed_at_step) / wall_s},
                  {"bodies_at_release", experiment::body_count(config).bodies()},
                  {"settle_s", result.settle_s},
                  {"settle_capped", result.settle_capped},
                  {"settle_kinetic_energy_per_body_j", result.settle_kinetic_energy_per_body_j},
                  {"bed_height_m", result.bed.height_m},
                  {"bed_solid_fraction", result.bed.solid_fraction},
                  {"bed_kinetic_energy_j", result.bed.kinetic_energy_j},
                  {"bed_mean_abs_cos_vertical", result.bed.mean_abs_cos_vertical},
                  {"bed_box_z_m", result.bed.box_z_m},
                  {"straw_passed_count", passage.passed},
                  {"straw_passed_end_on", passage.end_on},
                  {"straw_passed_tilted", passage.tilted},
                  {"straw_end_on_max_tilt_rad", passage.end_on_max_tilt_rad},
                  {"fit", fit_json(result)}};
  lines << summary.dump() << "\n";
  return lines.str();
}

}  // namespace winnow::runner
