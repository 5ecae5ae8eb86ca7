// SPDX-License-Identifier: MIT
// Workload (a): the anchor's shaken box of spheres, set up exactly as ../shared/bench sets up
// LIGGGHTS (liggghts_shake.in, box_*.stl, state_*.txt).
#include "workloads.hpp"

#include "pass_counter.hpp"

#include "winnow/engine/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>

namespace winnow::bench {
namespace {

using engine::Vec3;

constexpr double kernel_density_kg_per_m3 = 1300.0;
constexpr double box_height_m = 0.15;
constexpr double amplitude_m = 0.015;
constexpr double frequency_hz = 5.0;

struct SphereState {
  Vec3 position, velocity, angular_velocity;
  double radius_m = 0.0;
};

// state_N.txt: '#' comment lines, then "x y z r vx vy vz wx wy wz" per sphere (world frame, t = 0,
// the box at phase 0).
std::vector<SphereState> read_state(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) throw std::runtime_error("cannot open " + path + " (set --inputs)");
  std::vector<SphereState> states;
  char line[512];
  while (std::fgets(line, sizeof line, f) != nullptr) {
    if (line[0] == '#' || line[0] == '\n') continue;
    double v[10];
    if (std::sscanf(line, "%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                    &v[6], &v[7], &v[8], &v[9]) != 10) {
      std::fclose(f);
      throw std::runtime_error("bad line in " + path + ": " + line);
    }
    states.push_back({Vec3(v[0], v[1], v[2]), Vec3(v[4], v[5], v[6]), Vec3(v[7], v[8], v[9]), v[3]});
  }
  std::fclose(f);
  return states;
}

// k tiles of the 0.2 m state as tx × ty with tx ≥ ty, as square as k allows.
std::pair<int, int> tiling(std::uint64_t k) {
  int ty = static_cast<int>(std::floor(std::sqrt(static_cast<double>(k))));
  while (ty > 1 && k % static_cast<std::uint64_t>(ty) != 0) --ty;
  return {static_cast<int>(k / static_cast<std::uint64_t>(ty)), ty};
}

engine::SimulationConfig anchor_config(const SphereBoxCase& c, std::string& label) {
  std::vector<SphereState> base;
  double tile_m = 0.0;
  int tx = 1, ty = 1;
  if (c.spheres == 5000) {
    base = read_state(c.inputs_dir + "/state_5000.txt");
    tile_m = 0.1;
  } else if (c.spheres % 20000 == 0 && c.spheres > 0) {
    base = read_state(c.inputs_dir + "/state_20000.txt");
    tile_m = 0.2;
    std::tie(tx, ty) = tiling(c.spheres / 20000);
  } else {
    throw std::runtime_error("sphere count " + std::to_string(c.spheres) + ": expected 5000 or a multiple of 20000");
  }

  engine::SimulationConfig config;
  config.integration.dt_s = 1.0e-5;
  config.integration.neighbour_skin_m = 0.0004;
  config.integration.threads = c.threads;
  config.gravity_m_per_s2 = Vec3(0.0, 0.0, -9.81);
  config.contact.normal_model = engine::NormalModel::hertz;
  for (auto& m : config.contact.materials) m = {1.0e8, 0.3};  // spheres and the box mesh alike
  for (auto& row : config.contact.pairs) {
    for (auto& p : row) p = {0.5, 0.5, 0.0};  // μ, e, no rolling resistance (LIGGGHTS default)
  }
  // The LIGGGHTS box mesh (box_L.stl): [0, L]² × [0, 0.15], floor, four walls and a lid.
  config.box.length_x_m = tile_m * tx;
  config.box.length_y_m = tile_m * ty;
  config.box.height_m = box_height_m;
  config.box.closed_top = true;
  config.box.lateral = engine::LateralBoundary::walls;
  config.box.grating.enabled = false;
  config.box.oscillation = {amplitude_m, frequency_hz, 0.0, true};  // move/mesh wiggle, t = 0 at phase 0

  const double box_speed_0 = amplitude_m * 2.0 * std::numbers::pi * frequency_hz;  // ż_box(0)
  config.spheres.reserve(base.size() * static_cast<std::size_t>(tx * ty));
  for (int i = 0; i < tx; ++i) {
    for (int j = 0; j < ty; ++j) {
      const Vec3 shift(tile_m * i, tile_m * j, 0.0);
      for (const auto& s : base) {
        engine::SphereSpec spec;
        spec.position = s.position + shift;
        spec.velocity = s.velocity;
        if (c.velocity_frame == VelocityFrame::box) spec.velocity.z() -= box_speed_0;
        spec.angular_velocity = s.angular_velocity;
        spec.radius_m = s.radius_m;
        spec.mass_kg = kernel_density_kg_per_m3 * 4.0 / 3.0 * std::numbers::pi * std::pow(s.radius_m, 3);
        spec.material = engine::Material::grain;
        config.spheres.push_back(spec);
      }
    }
  }
  std::ostringstream text;
  text << "N=" << config.spheres.size() << " box " << config.box.length_x_m << "x" << config.box.length_y_m << " m";
  if (tx * ty > 1) text << " (" << tx << "x" << ty << " tiles)";
  label = text.str();
  return config;
}

}  // namespace

std::vector<CaseResult> run_sphere_box(const SphereBoxCase& c) {
  CaseResult r;
  r.workload = 'a';
  r.threads = c.threads;
  r.base_rss_bytes = current_rss_bytes();
  const double setup_start = wall_clock_s();
  std::string label;
  engine::SimulationConfig config = anchor_config(c, label);
  r.set_label(label);
  r.dt_s = config.integration.dt_s;
  engine::Simulation sim(std::move(config));
  PassCounter counter;
  sim.run(c.warm_steps, counter);
  r.setup_s = wall_clock_s() - setup_start;

  std::FILE* trace = c.trace_csv.empty() ? nullptr : std::fopen(c.trace_csv.c_str(), "w");
  double z_sum = 0.0;
  auto sample = [&] {
    const double z = mean_world_z(sim.sphere_positions(), sim);
    z_sum += z;
    ++r.samples;
    if (trace != nullptr) std::fprintf(trace, "%.5f,%.8f\n", static_cast<double>(sim.step_count()) * r.dt_s, z);
  };
  r.spheres = sim.sphere_count();
  counter.passed = 0;
  sample();
  // Samples like LIGGGHTS' thermo output: at the first step of the run, at every multiple of
  // sample_every of the step count (which includes the warm-up), and at the last step.
  for (std::uint64_t done = 0; done < c.timed_steps;) {
    const std::uint64_t to_multiple = c.sample_every - sim.step_count() % c.sample_every;
    const std::uint64_t n = std::min(to_multiple, c.timed_steps - done);
    const double bodies = static_cast<double>(sim.sphere_count());
    const double w0 = wall_clock_s(), c0 = process_cpu_s();
    sim.run(n, counter);
    r.wall_s += wall_clock_s() - w0;
    r.cpu_s += process_cpu_s() - c0;
    r.body_steps += bodies * static_cast<double>(n);
    done += n;
    sample();
  }
  if (trace != nullptr) std::fclose(trace);
  r.steps = c.timed_steps;
  r.element_steps = r.body_steps;
  r.mean_z_m = z_sum / r.samples;
  r.passed = counter.passed;
  r.memory_bytes = static_cast<double>(sim.memory_bytes());
  r.list_pairs = list_pairs(sim);
  r.peak_rss_bytes = peak_rss_bytes();
  r.ok = 1;
  return {r};
}

}  // namespace winnow::bench
