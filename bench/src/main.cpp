// SPDX-License-Identifier: MIT
// winnow-bench: fixed workloads, a table of particle-steps per second per core (and JSON).
// See bench/RESULTS.md for what each workload is and the figures measured.
#include "measure.hpp"
#include "workloads.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#ifndef WINNOW_BENCH_INPUTS_DIR
#define WINNOW_BENCH_INPUTS_DIR "../shared/bench/inputs"
#endif

namespace {

using winnow::bench::CaseResult;

struct Options {
  bool quick = false;
  std::string workloads = "abc";
  std::vector<std::uint64_t> sphere_sizes{5000, 20000, 80000};
  std::vector<double> straw_boxes{0.2, 0.3};
  std::vector<int> threads{1, 2};
  std::uint64_t sphere_steps = 20000;
  double straw_periods = 1.0;
  double settle_s = 0.25;
  std::string inputs_dir = WINNOW_BENCH_INPUTS_DIR;
  std::string anchors_dir = "/tmp/winnow-anchors";
  std::string trace_dir = "/tmp/winnow-bench";
  std::string json_path;
  // The engine integrates in the box frame and takes SphereSpec::velocity as relative to the box
  // (simulation.cpp add_sphere; kinetic_energy adds the box velocity back), while the anchor's
  // state is in the world frame: subtract the box velocity at t = 0.
  std::string velocity_frame = "box";
  bool no_fork = false;
};

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::vector<std::pair<double, double>> read_trace(const std::string& path) {
  std::vector<std::pair<double, double>> rows;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    double t = 0, z = 0;
    if (std::sscanf(line.c_str(), "%lf,%lf", &t, &z) == 2) rows.emplace_back(t, z);
  }
  return rows;
}

// The LIGGGHTS trace of the same N (same thread count if there is one, else 1 rank) against ours.
struct TraceComparison {
  std::string liggghts_csv;
  int common = 0;
  double max_abs_dz_m = 0.0;
  double mean_dz_m = 0.0;          ///< mean of (winnow − LIGGGHTS) over the common samples
  double liggghts_mean_z_m = 0.0;  ///< over the common samples
};

std::optional<TraceComparison> compare_with_liggghts(const Options& o, const CaseResult& r, const std::string& ours) {
  if (r.workload != 'a' || (r.spheres != 5000 && r.spheres != 20000)) return std::nullopt;
  std::string path = o.anchors_dir + "/liggghts_" + std::to_string(r.spheres) + "_" + std::to_string(r.threads) + "_mean_z.csv";
  if (!std::filesystem::exists(path)) path = o.anchors_dir + "/liggghts_" + std::to_string(r.spheres) + "_1_mean_z.csv";
  if (!std::filesystem::exists(path)) return std::nullopt;
  const auto theirs = read_trace(path);
  const auto mine = read_trace(ours);
  TraceComparison c;
  c.liggghts_csv = path;
  double sum_dz = 0.0, sum_z = 0.0;
  for (const auto& [t, z] : mine) {
    for (const auto& [tl, zl] : theirs) {
      if (std::abs(t - tl) < 0.5 * r.dt_s) {
        ++c.common;
        sum_dz += z - zl;
        sum_z += zl;
        c.max_abs_dz_m = std::max(c.max_abs_dz_m, std::abs(z - zl));
      }
    }
  }
  if (c.common == 0) return std::nullopt;
  c.mean_dz_m = sum_dz / c.common;
  c.liggghts_mean_z_m = sum_z / c.common;
  return c;
}

// The figures of the last run-anchor.sh runs found in the anchors folder, for the table's footer.
struct Anchor {
  std::string name;
  double per_core = 0.0;
  std::string detail;
};

std::vector<Anchor> read_anchors(const Options& o) {
  std::vector<Anchor> anchors;
  for (const std::string n : {"5000", "20000"}) {
    for (const std::string t : {"1", "2"}) {
      std::ifstream f(o.anchors_dir + "/liggghts_" + n + "_" + t + ".log");
      std::string line, loop;
      while (std::getline(f, line)) {
        if (line.rfind("Loop time of", 0) == 0) loop = line;
      }
      double wall = 0.0;
      if (!loop.empty() && std::sscanf(loop.c_str(), "Loop time of %lf", &wall) == 1 && wall > 0) {
        anchors.push_back({"LIGGGHTS N=" + n + " ranks=" + t, std::stod(n) * 20000.0 / wall / std::stod(t),
                           "wall " + std::to_string(wall) + " s"});
      }
    }
  }
  for (const std::string t : {"1", "2"}) {
    std::ifstream f(o.anchors_dir + "/yade_fibres_" + t + ".log");
    std::string line;
    while (std::getline(f, line)) {
      if (line.rfind("RESULT", 0) != 0) continue;
      const auto at = line.find("element_steps_per_s=");
      if (at == std::string::npos) continue;
      const double v = std::stod(line.substr(at + 20));
      anchors.push_back({"Yade fibres 7000 elements -j" + t, v / std::stod(t), "per element (segment or sphere)"});
    }
  }
  return anchors;
}

std::string si(double v) {
  char buf[32];
  if (v >= 1e6) std::snprintf(buf, sizeof buf, "%.2f M", v / 1e6);
  else if (v >= 1e3) std::snprintf(buf, sizeof buf, "%.1f k", v / 1e3);
  else std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

std::string trace_path(const Options& o, std::uint64_t n, int threads) {
  return o.trace_dir + "/winnow_a_" + std::to_string(n) + "_" + std::to_string(threads) + "_mean_z.csv";
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"winnow-bench: fixed DEM workloads, particle-steps per second per core"};
  app.add_flag("--quick", o.quick, "a few seconds: N=5000 spheres 2000 steps, straw box 0.2 m 1000 steps, no settling");
  app.add_option("--workloads", o.workloads, "any of a (spheres), b (straw), c (mixture)")->capture_default_str();
  app.add_option("--spheres", o.sphere_sizes, "sphere counts for (a): 5000 or multiples of 20000 (tiled)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--straw-boxes", o.straw_boxes, "box footprints [m] for (b) and (c)")->delimiter(',')->capture_default_str();
  app.add_option("--threads", o.threads, "thread counts")->delimiter(',')->capture_default_str();
  app.add_option("--sphere-steps", o.sphere_steps, "timed steps for (a) (20000 = one period)")->capture_default_str();
  app.add_option("--straw-periods", o.straw_periods, "timed shaking periods for (b) and (c)")->capture_default_str();
  app.add_option("--settle-s", o.settle_s, "settling time of the straw bed, box still (not timed)")->capture_default_str();
  app.add_option("--inputs", o.inputs_dir, "folder with the anchor's state_*.txt")->capture_default_str();
  app.add_option("--anchors", o.anchors_dir, "run-anchor.sh's work folder (LIGGGHTS traces, logs)")->capture_default_str();
  app.add_option("--trace-dir", o.trace_dir, "where the mean-height traces of (a) are written")->capture_default_str();
  app.add_option("--json", o.json_path, "also write the results as JSON here");
  app.add_option("--velocity-frame", o.velocity_frame, "frame of SphereSpec::velocity: world or box")
      ->check(CLI::IsMember({"world", "box"}))
      ->capture_default_str();
  app.add_flag("--no-fork", o.no_fork, "run every case in this process (for profilers); peak RSS is then cumulative");
  CLI11_PARSE(app, argc, argv);

  std::uint64_t sphere_warm = 100, straw_steps_override = 0;
  if (o.quick) {
    if (app.count("--spheres") == 0) o.sphere_sizes = {5000};
    if (app.count("--straw-boxes") == 0) o.straw_boxes = {0.2};
    if (app.count("--sphere-steps") == 0) o.sphere_steps = 2000;
    if (app.count("--settle-s") == 0) o.settle_s = 0.0;
    straw_steps_override = 1000;
  }
  std::filesystem::create_directories(o.trace_dir);
  const bool want_a = o.workloads.find('a') != std::string::npos;
  const bool want_b = o.workloads.find('b') != std::string::npos;
  const bool want_c = o.workloads.find('c') != std::string::npos;
  if (want_a && !std::filesystem::exists(o.inputs_dir + "/state_5000.txt")) {
    std::cerr << "winnow-bench: no " << o.inputs_dir << "/state_5000.txt (set --inputs)\n";
    return 77;  // ctest: skipped
  }

  const std::string load_before = load_average();
  const double start = winnow::bench::wall_clock_s();
  std::vector<CaseResult> results;
  std::vector<std::string> loads;
  auto add = [&](std::vector<CaseResult> rs) {
    const std::string load = load_average();
    for (auto& r : rs) {
      results.push_back(r);
      loads.push_back(load);
      std::cerr << "  done: (" << r.workload << ") " << r.label << " threads=" << r.threads
                << (r.ok ? "" : std::string(" FAILED: ") + r.error);
      if (r.ok) {
        std::cerr << ": " << si(r.body_steps_per_s_per_core()) << " body-steps/s/core, " << si(r.body_steps_per_cpu_s())
                  << " per CPU-s, wall " << r.wall_s << " s, mean z " << r.mean_z_m << " m";
      }
      std::cerr << "  [load " << load << "]\n";
    }
  };

  if (want_a) {
    for (const auto n : o.sphere_sizes) {
      for (const int t : o.threads) {
        winnow::bench::SphereBoxCase c;
        c.inputs_dir = o.inputs_dir;
        c.spheres = n;
        c.threads = t;
        c.warm_steps = sphere_warm;
        c.timed_steps = o.sphere_steps;
        c.trace_csv = trace_path(o, n, t);
        c.velocity_frame = o.velocity_frame == "box" ? winnow::bench::VelocityFrame::box : winnow::bench::VelocityFrame::world;
        add(winnow::bench::run_case([&] { return winnow::bench::run_sphere_box(c); }, !o.no_fork, 'a',
                                    "N=" + std::to_string(n), t));
      }
    }
  }
  if (want_b || want_c) {
    for (const double box : o.straw_boxes) {
      for (const int t : o.threads) {
        winnow::bench::StrawBedCase c;
        c.box_m = box;
        c.threads = t;
        c.settle_s = o.settle_s;
        c.periods = o.straw_periods;
        c.timed_steps_override = straw_steps_override;
        c.mixture = want_c;
        auto rs = winnow::bench::run_case([&] { return winnow::bench::run_straw_bed(c); }, !o.no_fork, 'b',
                                          "straw box " + std::to_string(box), t);
        if (!want_b) std::erase_if(rs, [](const CaseResult& r) { return r.workload == 'b' && r.ok; });
        add(std::move(rs));
      }
    }
  }
  const double total_s = winnow::bench::wall_clock_s() - start;

  // ---- the table ----
  utsname u{};
  uname(&u);
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  std::printf("\nwinnow-bench%s on %s (%s %s), %ld CPUs online; load before %s, after %s; %.0f s in all\n",
              o.quick ? " --quick" : "", host, u.sysname, u.release, sysconf(_SC_NPROCESSORS_ONLN), load_before.c_str(),
              load_average().c_str(), total_s);
  std::printf("per core = Σ(bodies in box × steps) / wall / threads; bodies = spheres + straw nodes, "
              "elements = spheres + straw segments\n\n");
  std::printf("%-3s %-34s %3s %7s %7s %6s %8s %8s %11s %11s %10s %9s %9s %8s %8s %8s %7s  %s\n", "wl", "case", "thr", "bodies",
              "elems", "steps", "wall_s", "cpu_s", "body/s/core", "elem/s/core", "body/cpu_s", "mean_z_m", "dz_ligg",
              "mem_B/b", "rss_B/b", "drss_B/b", "pairs/b", "load");
  nlohmann::json json_cases = nlohmann::json::array();
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    if (!r.ok) {
      std::printf("(%c) %-34s %3d FAILED: %s\n", r.workload, r.label, r.threads, r.error);
      json_cases.push_back({{"workload", std::string(1, r.workload)}, {"case", r.label}, {"threads", r.threads}, {"error", r.error}});
      continue;
    }
    std::optional<TraceComparison> cmp;
    if (r.workload == 'a') cmp = compare_with_liggghts(o, r, trace_path(o, r.spheres, r.threads));
    const double bodies = static_cast<double>(r.bodies());
    char dz[32] = "-";
    if (cmp) std::snprintf(dz, sizeof dz, "%+.5f", cmp->mean_dz_m);
    std::printf("(%c) %-34s %3d %7llu %7llu %6llu %8.2f %8.2f %11s %11s %10s %9.5f %9s %8.0f %8.0f %8.0f %7.2f  %s\n", r.workload,
                r.label, r.threads, static_cast<unsigned long long>(r.bodies()), static_cast<unsigned long long>(r.elements()),
                static_cast<unsigned long long>(r.steps), r.wall_s, r.cpu_s, si(r.body_steps_per_s_per_core()).c_str(),
                si(r.element_steps_per_s_per_core()).c_str(), si(r.body_steps_per_cpu_s()).c_str(), r.mean_z_m, dz,
                r.memory_bytes / bodies, r.peak_rss_bytes / bodies, (r.peak_rss_bytes - r.base_rss_bytes) / bodies,
                static_cast<double>(r.list_pairs) / bodies, loads[i].c_str());
    nlohmann::json j = {{"workload", std::string(1, r.workload)},
                        {"case", r.label},
                        {"threads", r.threads},
                        {"spheres", r.spheres},
                        {"straws", r.straws},
                        {"straw_nodes", r.nodes},
                        {"straw_segments", r.segments},
                        {"bodies", r.bodies()},
                        {"elements", r.elements()},
                        {"dt_s", r.dt_s},
                        {"timed_steps", r.steps},
                        {"wall_s", r.wall_s},
                        {"cpu_s", r.cpu_s},
                        {"setup_s", r.setup_s},
                        {"body_steps_per_s_per_core", r.body_steps_per_s_per_core()},
                        {"element_steps_per_s_per_core", r.element_steps_per_s_per_core()},
                        {"body_steps_per_cpu_s", r.body_steps_per_cpu_s()},
                        {"mean_z_m", r.mean_z_m},
                        {"samples", r.samples},
                        {"passed", r.passed},
                        {"list_pairs_per_body", static_cast<double>(r.list_pairs) / bodies},
                        {"memory_bytes_per_body", r.memory_bytes / bodies},
                        {"peak_rss_bytes_per_body", r.peak_rss_bytes / bodies},
                        {"rss_growth_bytes_per_body", (r.peak_rss_bytes - r.base_rss_bytes) / bodies},
                        {"load_average", loads[i]}};
    if (cmp) {
      j["liggghts_trace"] = cmp->liggghts_csv;
      j["liggghts_common_samples"] = cmp->common;
      j["liggghts_mean_z_m"] = cmp->liggghts_mean_z_m;
      j["mean_dz_vs_liggghts_m"] = cmp->mean_dz_m;
      j["max_abs_dz_vs_liggghts_m"] = cmp->max_abs_dz_m;
    }
    json_cases.push_back(j);
  }

  // ---- comparisons: anchors, scaling, threads ----
  std::printf("\nmean height (a) vs LIGGGHTS trace (%s):\n", o.anchors_dir.c_str());
  for (const auto& r : results) {
    if (!r.ok || r.workload != 'a') continue;
    if (auto cmp = compare_with_liggghts(o, r, trace_path(o, r.spheres, r.threads))) {
      std::printf("  N=%-6llu thr=%d: winnow %.5f m, LIGGGHTS %.5f m over %d common samples: mean dz %+.3f mm, max |dz| %.3f mm %s\n",
                  static_cast<unsigned long long>(r.spheres), r.threads, r.mean_z_m, cmp->liggghts_mean_z_m, cmp->common,
                  1e3 * cmp->mean_dz_m, 1e3 * cmp->max_abs_dz_m,
                  std::abs(cmp->mean_dz_m) <= 1e-3 ? "(within 1 mm)" : "(MISSES 1 mm)");
    }
  }
  const auto anchors = read_anchors(o);
  if (!anchors.empty()) {
    std::printf("\nanchors found in %s (last run-anchor.sh runs; measure them in the same session):\n", o.anchors_dir.c_str());
    for (const auto& a : anchors) std::printf("  %-36s %10s per core  (%s)\n", a.name.c_str(), si(a.per_core).c_str(), a.detail.c_str());
  }
  // Cost per body-step per core (ns), smallest vs largest size, and 2-thread speed-up.
  std::printf("\nscaling (cost per body-step per core, smallest -> largest size) and speed-up:\n");
  for (const char w : {'a', 'b', 'c'}) {
    std::map<int, std::vector<const CaseResult*>> by_threads;
    for (const auto& r : results) {
      if (r.ok && r.workload == w) by_threads[r.threads].push_back(&r);
    }
    for (auto& [t, rs] : by_threads) {
      std::sort(rs.begin(), rs.end(), [](auto* x, auto* y) { return x->bodies() < y->bodies(); });
      if (rs.size() < 2) continue;
      const double small = 1e9 / rs.front()->body_steps_per_s_per_core();
      const double large = 1e9 / rs.back()->body_steps_per_s_per_core();
      std::printf("  (%c) thr=%d, wall: %llu bodies %.1f ns -> %llu bodies %.1f ns: x%.2f %s\n", w, t,
                  static_cast<unsigned long long>(rs.front()->bodies()), small,
                  static_cast<unsigned long long>(rs.back()->bodies()), large, large / small,
                  large / small <= 1.5 ? "(within 1.5x)" : "(MISSES 1.5x)");
      // CPU time per body-step: the figure a loaded machine disturbs least (one thread).
      const double small_cpu = 1e9 / rs.front()->body_steps_per_cpu_s();
      const double large_cpu = 1e9 / rs.back()->body_steps_per_cpu_s();
      std::printf("  (%c) thr=%d, CPU:  %llu bodies %.1f ns -> %llu bodies %.1f ns: x%.2f %s\n", w, t,
                  static_cast<unsigned long long>(rs.front()->bodies()), small_cpu,
                  static_cast<unsigned long long>(rs.back()->bodies()), large_cpu, large_cpu / small_cpu,
                  large_cpu / small_cpu <= 1.5 ? "(within 1.5x)" : "(MISSES 1.5x)");
    }
    for (const auto& r2 : results) {
      if (!r2.ok || r2.workload != w || r2.threads != 2) continue;
      for (const auto& r1 : results) {
        if (r1.ok && r1.workload == w && r1.threads == 1 && r1.bodies() == r2.bodies() &&
            std::string(r1.label) == std::string(r2.label)) {
          std::printf("  (%c) %s: 2 threads = %.2f x 1 thread (wall)\n", w, r2.label, r1.wall_s / r2.wall_s);
        }
      }
    }
  }
  if (!o.json_path.empty()) {
    nlohmann::json out = {{"quick", o.quick},
                          {"host", host},
                          {"cpus", sysconf(_SC_NPROCESSORS_ONLN)},
                          {"load_before", load_before},
                          {"load_after", load_average()},
                          {"cases", json_cases}};
    nlohmann::json janchors = nlohmann::json::array();
    for (const auto& a : anchors) janchors.push_back({{"name", a.name}, {"per_core", a.per_core}, {"detail", a.detail}});
    out["anchors"] = janchors;
    std::ofstream(o.json_path) << out.dump(2) << "\n";
  }
  const bool all_ok = std::all_of(results.begin(), results.end(), [](const CaseResult& r) { return r.ok != 0; });
  return all_ok ? 0 : 1;
}
