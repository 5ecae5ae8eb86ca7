// SPDX-License-Identifier: MIT
// Workloads (b) and (c): the default experiment's straw bed (8 segments, 1.5 kg/m²) in a grating
// box of a given footprint, built by experiment::initial_scene, settled, shaken; then the grain
// layer of experiment::grain_release on top, as run_experiment releases it.
#include "workloads.hpp"

#include "pass_counter.hpp"

#include "winnow/engine/simulation.hpp"
#include "winnow/experiment/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace winnow::bench {
namespace {

// Times `steps` steps in chunks, counting bodies and elements present in each chunk.
void time_steps(engine::Simulation& sim, std::uint64_t steps, std::uint64_t chunk, PassCounter& counter, CaseResult& r) {
  counter.passed = 0;
  double z_sum = 0.0;
  auto sample = [&] {
    z_sum += mean_world_z(sim.straw_node_positions(), sim);
    ++r.samples;
  };
  sample();
  for (std::uint64_t done = 0; done < steps;) {
    const std::uint64_t n = std::min(chunk, steps - done);
    const double nodes = static_cast<double>(sim.straw_node_positions().size());
    const double segments = nodes - static_cast<double>(sim.straw_count());
    const double spheres = static_cast<double>(sim.sphere_count());
    const double w0 = wall_clock_s(), c0 = process_cpu_s();
    sim.run(n, counter);
    r.wall_s += wall_clock_s() - w0;
    r.cpu_s += process_cpu_s() - c0;
    r.body_steps += (nodes + spheres) * static_cast<double>(n);
    r.element_steps += (segments + spheres) * static_cast<double>(n);
    done += n;
    sample();
  }
  r.steps = steps;
  r.mean_z_m = z_sum / r.samples;
  r.passed = counter.passed;
}

void count_bodies(const engine::Simulation& sim, CaseResult& r) {
  r.spheres = sim.sphere_count();
  r.straws = sim.straw_count();
  r.nodes = sim.straw_node_positions().size();
  r.segments = r.nodes - r.straws;
}

}  // namespace

std::vector<CaseResult> run_straw_bed(const StrawBedCase& c) {
  CaseResult b;
  b.workload = 'b';
  b.threads = c.threads;
  b.base_rss_bytes = current_rss_bytes();
  const double setup_start = wall_clock_s();

  experiment::ExperimentConfig config = *experiment::preset("default");
  config.crop.straw_segments = 8;
  config.settings.box_length_x_m = c.box_m;
  config.settings.box_length_y_m = c.box_m;
  config.settings.threads = c.threads;
  engine::SimulationConfig scene = experiment::initial_scene(experiment::validate(config).value());
  b.dt_s = scene.integration.dt_s;
  engine::Simulation sim(std::move(scene));
  PassCounter counter;

  // Settle with the box still (as run_experiment does), then shake: phase 0 from now.
  const auto settle_steps = static_cast<std::uint64_t>(std::llround(c.settle_s / b.dt_s));
  sim.run(settle_steps, counter);
  engine::OscillationSettings shaking;
  shaking.amplitude_m = config.settings.amplitude_m;
  shaking.frequency_hz = config.settings.frequency_hz;
  shaking.phase_rad = 0.0;
  shaking.enabled = true;
  sim.set_oscillation(shaking);
  sim.run(c.warm_steps, counter);
  b.setup_s = wall_clock_s() - setup_start;

  const std::uint64_t period_steps =
      c.timed_steps_override > 0
          ? c.timed_steps_override
          : static_cast<std::uint64_t>(std::llround(c.periods / (shaking.frequency_hz * b.dt_s)));
  // Times one case on the bed as it is now and records what it held.
  auto measure = [&](CaseResult& r) {
    count_bodies(sim, r);
    time_steps(sim, period_steps, c.sample_every, counter, r);
    r.memory_bytes = static_cast<double>(sim.memory_bytes());
    r.list_pairs = list_pairs(sim);
    r.peak_rss_bytes = peak_rss_bytes();
    r.ok = 1;
  };
  std::ostringstream label;
  label << "straw box " << c.box_m << " m";
  b.set_label(label.str());
  measure(b);
  if (!c.mixture) return {b};

  // (c): release the grain layer just above the highest straw (world frame), as run_experiment does,
  // and time the next whole period(s) while it falls into the shaken bed.
  CaseResult m;
  m.workload = 'c';
  m.threads = c.threads;
  m.dt_s = b.dt_s;
  m.base_rss_bytes = b.base_rss_bytes;
  const double release_start = wall_clock_s();
  const double top = sim.highest_straw_point_m();
  const auto grains = experiment::grain_release(config, (std::isfinite(top) ? top : 0.0) + sim.box_z_m());
  sim.add_spheres(grains);
  m.setup_s = wall_clock_s() - release_start;
  std::ostringstream mixture_label;
  mixture_label << "straw box " << c.box_m << " m + " << grains.size() << " grain";
  m.set_label(mixture_label.str());
  measure(m);
  return {b, m};
}

}  // namespace winnow::bench
