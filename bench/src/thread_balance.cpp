// SPDX-License-Identifier: MIT
// winnow-thread-balance: the CPU time each thread of the engine spends in the timed steps of
// workload (b) or (c) (bench/RESULTS.md), read from /proc/self/task/*/stat. On a machine whose
// cores are shared with other work a two-thread wall time says little (the process may get one
// core), but the split of the work between the threads does: with a passive wait policy a
// waiting thread uses no CPU, so (Σ thread CPU) / max(thread CPU) bounds the speed-up that free
// cores would give (serial parts and imbalance lower it; barrier wake-ups lower it further).
//
// usage: winnow-thread-balance [--threads 2] [--box 0.2] [--settle-steps 12150]
//                              [--steps 5000] [--grain]
//        winnow-thread-balance --experiment FILE --checkpoint CKPT [--threads 2] [--steps 5000]
// The second form times the steps of a real run from where its checkpoint was taken (winnow-run
// --checkpoint; any phase: a settled bed, the agitation, the separation with the kernels in).
#include "winnow/archive/checkpoint.hpp"
#include "winnow/config/experiment_json.hpp"
#include "winnow/engine/simulation.hpp"
#include "winnow/experiment/experiment.hpp"

#include <CLI/CLI.hpp>
#include <dirent.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

namespace {

// user + system CPU seconds of each thread of this process, by thread id.
std::map<int, double> thread_cpu_s() {
  std::map<int, double> out;
  DIR* dir = opendir("/proc/self/task");
  if (!dir) return out;
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  while (const dirent* e = readdir(dir)) {
    if (e->d_name[0] == '.') continue;
    const std::string path = std::string("/proc/self/task/") + e->d_name + "/stat";
    std::FILE* f = std::fopen(path.c_str(), "r");
    if (!f) continue;
    char buf[4096];
    const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
    std::fclose(f);
    buf[n] = '\0';
    // Fields after the command name (in parentheses): state is field 3, utime 14, stime 15.
    const char* p = std::strrchr(buf, ')');
    if (!p) continue;
    unsigned long utime = 0, stime = 0;
    if (std::sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &utime, &stime) != 2) continue;
    out[std::stoi(e->d_name)] = static_cast<double>(utime + stime) / tick;
  }
  closedir(dir);
  return out;
}

struct Null : winnow::engine::Observer {};

}  // namespace

int main(int argc, char** argv) {
  using namespace winnow;
  CLI::App app{"winnow-thread-balance: CPU time per engine thread over the timed steps of workload (b) or (c)"};
  int threads = 2;
  double box_m = 0.2;
  std::uint64_t settle_steps = 12150, steps = 5000;
  bool grain = false;
  app.add_option("--threads", threads, "engine threads")->check(CLI::Range(1, 1024));
  app.add_option("--box", box_m, "box footprint [m] (as winnow-bench --straw-boxes)");
  app.add_option("--settle-steps", settle_steps, "steps with the box still (not timed; 12150 = 0.1 s)");
  app.add_option("--steps", steps, "timed steps of shaking");
  app.add_flag("--grain", grain, "release the grain layer first: workload (c)");
  std::string experiment_file, checkpoint_file;
  auto* from = app.add_option("--experiment", experiment_file, "experiment JSON of a run (winnow-run's scenario)");
  app.add_option("--checkpoint", checkpoint_file, "that run's checkpoint: time the steps from there instead")->needs(from);
  from->needs("--checkpoint");
  CLI11_PARSE(app, argc, argv);

  Null observer;
  char built_workload[64];
  std::snprintf(built_workload, sizeof built_workload, "(%c), box %g m", grain ? 'c' : 'b', box_m);
  std::string workload = built_workload;
  auto scene = [&]() -> engine::Simulation {
    if (!checkpoint_file.empty()) {
      std::ifstream in(experiment_file);
      if (!in) throw std::runtime_error("cannot open " + experiment_file);
      nlohmann::json document = nlohmann::json::parse(in);
      document["settings"]["threads"] = threads;
      workload = "checkpoint " + checkpoint_file;
      return experiment::simulation_at_checkpoint(config::experiment_from_json(document),
                                                  archive::read_checkpoint(checkpoint_file));
    }
    experiment::ExperimentConfig config = *experiment::preset("default");
    config.crop.straw_segments = 8;
    config.settings.box_length_x_m = box_m;
    config.settings.box_length_y_m = box_m;
    config.settings.threads = threads;
    engine::Simulation sim(experiment::initial_scene(experiment::validate(config).value()));
    sim.run(settle_steps, observer);
    engine::OscillationSettings shaking;
    shaking.amplitude_m = config.settings.amplitude_m;
    shaking.frequency_hz = config.settings.frequency_hz;
    sim.set_oscillation(shaking);
    sim.run(100, observer);  // warm-up, as winnow-bench
    if (grain) {
      sim.add_spheres(experiment::grain_release(config, sim.highest_straw_point_m(), sim.box_velocity_m_per_s()));
    }
    return sim;
  };
  std::optional<engine::Simulation> built;
  try {
    built.emplace(scene());
  } catch (const std::exception& e) {
    std::cerr << "winnow-thread-balance: " << e.what() << "\n";
    return 2;
  }
  engine::Simulation& sim = *built;
  const std::uint64_t rebuilds0 = sim.neighbour_rebuild_count();
  const std::map<int, double> cpu0 = thread_cpu_s();
  const auto wall0 = std::chrono::steady_clock::now();
  sim.run(steps, observer);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const std::map<int, double> cpu1 = thread_cpu_s();
  std::printf("workload %s, %zu nodes, %zu spheres, threads %d: %llu timed steps, %llu rebuilds, wall %.2f s\n",
              workload.c_str(), sim.straw_node_positions().size(), sim.sphere_count(), threads,
              static_cast<unsigned long long>(steps), static_cast<unsigned long long>(sim.neighbour_rebuild_count() - rebuilds0),
              wall_s);
  double sum = 0.0, most = 0.0;
  for (const auto& [tid, c] : cpu1) {
    const auto before = cpu0.find(tid);
    const double used = c - (before == cpu0.end() ? 0.0 : before->second);
    std::printf("  thread %d: %.2f CPU s\n", tid, used);
    sum += used;
    most = std::max(most, used);
  }
  std::printf("  all threads %.2f CPU s, busiest %.2f CPU s: speed-up bound (sum / busiest) %.3f\n", sum, most,
              most > 0.0 ? sum / most : 0.0);
  return 0;
}
