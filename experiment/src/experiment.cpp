// SPDX-License-Identifier: MIT
// run_experiment: the experiment's phases (fill, settle, agitate, separate) as a resumable phase
// machine over the scene of scene.cpp; the presets and the names of the settings' enums.
#include "winnow/experiment/experiment.hpp"

#include "run_state.hpp"
#include "scene.hpp"
#include "winnow/engine/simulation.hpp"
#include "winnow/experiment/fields.hpp"

#include <algorithm>
#include <cmath>

namespace winnow::experiment {

using namespace detail;

using engine::Vec3;

namespace {

// Counts what passes the grating, and forwards nothing else.
class PassCounter final : public engine::Observer {
 public:
  PassCounter(double release_time_s, double end_on_max_tilt_rad)
      : m_release_time_s(release_time_s), m_end_on_max_tilt_rad(end_on_max_tilt_rad) {}
  /// Resumed: the grain mass counted so far.
  void set_grain_mass_kg(double m) { m_grain_mass_kg = m; }
  [[nodiscard]] double release_time_s() const { return m_release_time_s; }
  void on_passed(const engine::PassedBody& body) override {
    if (body.kind == engine::BodyKind::sphere) {
      m_grain_mass_kg += body.mass_kg;
    } else {
      straw_passed.push_back(straw_pass(body, m_release_time_s, m_end_on_max_tilt_rad));
    }
  }
  void set_release_time(double t) { m_release_time_s = t; }
  [[nodiscard]] double grain_mass_kg() const { return m_grain_mass_kg; }
  std::vector<StrawPass> straw_passed;

 private:
  double m_release_time_s;
  double m_end_on_max_tilt_rad;
  double m_grain_mass_kg = 0.0;
};

}  // namespace

bool from_string(std::string_view name, SpreadKind& out) {
  for (auto k : {SpreadKind::none, SpreadKind::uniform, SpreadKind::normal}) {
    if (name == to_string(k)) return out = k, true;
  }
  return false;
}
bool from_string(std::string_view name, engine::LateralBoundary& out) {
  for (auto k : {engine::LateralBoundary::walls, engine::LateralBoundary::periodic}) {
    if (name == to_string(k)) return out = k, true;
  }
  return false;
}
bool from_string(std::string_view name, engine::BarShape& out) {
  for (auto k : {engine::BarShape::square, engine::BarShape::round}) {
    if (name == to_string(k)) return out = k, true;
  }
  return false;
}
bool from_string(std::string_view name, engine::NormalModel& out) {
  for (auto k : {engine::NormalModel::hertz, engine::NormalModel::linear}) {
    if (name == to_string(k)) return out = k, true;
  }
  return false;
}
bool from_string(std::string_view name, engine::DampingModel& out) {
  for (auto k : {engine::DampingModel::restitution, engine::DampingModel::local}) {
    if (name == to_string(k)) return out = k, true;
  }
  return false;
}
bool from_string(std::string_view name, FillMethod& out) {
  for (auto k : {FillMethod::layers, FillMethod::tapped}) {
    if (name == to_string(k)) return out = k, true;
  }
  return false;
}


std::vector<std::string> preset_names() { return {"default", "small"}; }

std::optional<ExperimentConfig> preset(std::string_view name) {
  if (name == "default") return ExperimentConfig{};  // box_height_m 0.50: the fill stands 0.46–0.48 m
  if (name == "small") {
    // A 0.1 m box with shorter, coarser straw (3 segments of 27 mm), a thinner bed, softer contacts
    // (E = 1e7 Pa, the soft end of DEM practice) and a shorter run: the same experiment at a size
    // that runs in under a minute on one core (demonstrations and tests).
    ExperimentConfig c;
    c.crop.straw_length_m = 0.08;
    c.crop.straw_segments = 3;
    c.crop.straw_tensile_modulus_pa = 1.0e7;
    c.crop.grain_youngs_modulus_pa = 1.0e7;
    c.crop.straw_youngs_modulus_pa = 1.0e7;
    c.crop.steel_youngs_modulus_pa = 1.0e7;
    c.settings.box_length_x_m = 0.10;
    c.settings.box_length_y_m = 0.10;
    c.settings.box_height_m = 0.20;
    c.settings.straw_area_density_kg_per_m2 = 0.5;
    c.settings.grain_area_density_kg_per_m2 = 0.6;
    c.settings.settle_s = 1.0;  // the cap: this bed comes to rest after about 0.4 s
    c.settings.agitation_s = 0.4;
    c.settings.duration_s = 4.0;
    return c;
  }
  return std::nullopt;
}
namespace {

// The units of each phase (README "The experiment's phases"): tap steps while filling (taken in
// chunks of a sample interval), sample intervals in the others.
struct PhaseUnits {
  std::uint64_t steps_per_sample = 0;
  std::uint64_t tap_steps = 0;
  std::uint64_t settle_samples = 0;
  std::uint64_t agitation_samples = 0;
  std::uint64_t separation_samples = 0;
};

PhaseUnits phase_units(const ExperimentSettings& s, double dt) {
  PhaseUnits u;
  u.steps_per_sample = static_cast<std::uint64_t>(std::llround(s.sample_interval_s / dt));
  u.tap_steps = s.fill_method == FillMethod::tapped ? static_cast<std::uint64_t>(std::llround(tap_duration_s() / dt)) : 0;
  u.settle_samples = static_cast<std::uint64_t>(std::llround(s.settle_s / s.sample_interval_s));
  u.agitation_samples = static_cast<std::uint64_t>(std::llround(s.agitation_s / s.sample_interval_s));
  u.separation_samples = static_cast<std::uint64_t>(std::llround(s.duration_s / s.sample_interval_s));
  return u;
}

// The checkpoint's run fields against the config's phases: units done within the phase, steps
// into the next unit within it, one curve point per sample done after the release.
void check_cursor(const RunState& run, const PhaseUnits& u) {
  const RunCursor& c = run.cursor;
  const std::uint64_t units = c.phase == Phase::filling     ? u.tap_steps
                              : c.phase == Phase::settling  ? u.settle_samples
                              : c.phase == Phase::agitating ? u.agitation_samples
                                                            : u.separation_samples;
  // The steps of the next unit (a tap chunk is a sample interval or what is left of the taps).
  const std::uint64_t unit_steps =
      c.phase == Phase::filling ? std::min(u.steps_per_sample, u.tap_steps - std::min(c.done, u.tap_steps)) : u.steps_per_sample;
  auto bad = [](const std::string& what) { return engine::InvalidState("the checkpoint's run fields do not fit this experiment: " + what); };
  if (c.done > units) {
    throw bad("run.done = " + std::to_string(c.done) + " units of phase " + to_string(c.phase) + ", which has " +
              std::to_string(units));
  }
  if (c.partial_steps > 0 && c.partial_steps >= unit_steps) {
    throw bad("run.partial_steps = " + std::to_string(c.partial_steps) + ", expected fewer than " +
              std::to_string(unit_steps) + " (the steps of a unit)");
  }
  const std::size_t points = c.phase == Phase::separating ? c.done + 1 : 0;
  if (run.result.curve.size() != points) {
    throw bad("run.curve has " + std::to_string(run.result.curve.size()) + " points, expected " + std::to_string(points) +
              " in phase " + to_string(c.phase) + " after " + std::to_string(c.done) + " samples");
  }
}

// A checkpoint's run state, read and checked against this experiment's phases.
RunState checked_run_state(const ValidExperiment& checked, const engine::StateRecord& checkpoint) {
  RunState run = get_run_state(checkpoint, checked);
  check_cursor(run, phase_units(checked.settings(), time_step(checked).dt_s));
  return run;
}

}  // namespace

CheckpointSummary check_checkpoint(const ValidExperiment& checked, const engine::StateRecord& checkpoint) {
  const RunState run = checked_run_state(checked, checkpoint);
  return {run.cursor.phase, checkpoint.scalar<std::uint64_t>("engine.steps"), checkpoint.scalar<double>("engine.time_s")};
}

namespace {

// The bodies the original had (the kernels once released), then their state.
engine::Simulation restored_simulation(engine::SimulationConfig scene, const ExperimentConfig& config, const RunState& run,
                                       const engine::StateRecord& checkpoint) {
  engine::Simulation sim(std::move(scene));
  if (run.cursor.phase == Phase::separating) {
    sim.add_spheres(grain_release(config, run.release_top_m, run.release_box_velocity_m_per_s));
  }
  sim.restore(checkpoint);
  return sim;
}

}  // namespace

engine::Simulation simulation_at_checkpoint(const ValidExperiment& checked, const engine::StateRecord& checkpoint) {
  const RunState run = checked_run_state(checked, checkpoint);
  return restored_simulation(initial_scene(checked), checked, run, checkpoint);
}

ExperimentResult run_experiment(const ValidExperiment& checked, ExperimentObserver& observer, std::stop_token stop,
                                const engine::StateRecord* resume_from) {
  const ExperimentConfig& config = checked;
  engine::SimulationConfig sim_config = initial_scene(checked);
  const auto& s = config.settings;
  const double dt = sim_config.integration.dt_s;
  const PhaseUnits units = phase_units(s, dt);
  const double end_on_tilt = end_on_max_tilt_rad(s.aperture_m, s.bar_width_m, config.crop.straw_radius_m, s.bar_shape);
  std::vector<double> snapshot_times = s.snapshot_times_s;
  std::sort(snapshot_times.begin(), snapshot_times.end());

  // Everything the run carries from unit to unit is in `run` and the simulation (a checkpoint
  // holds both, run_state.hpp).
  RunState run;
  if (resume_from) {
    run = checked_run_state(checked, *resume_from);
  }
  ExperimentResult& result = run.result;
  RunCursor& cur = run.cursor;
  result.straw_count = sim_config.straws.size();
  result.straw_mass_kg = static_cast<double>(result.straw_count) * straw_mass_kg(config.crop);
  result.dt_s = dt;
  result.time_step = time_step(checked);

  engine::Simulation sim = resume_from ? restored_simulation(std::move(sim_config), config, run, *resume_from)
                                       : engine::Simulation(std::move(sim_config));
  PassCounter counter(run.release_time_s, end_on_tilt);
  counter.straw_passed = std::move(result.straw_passed);
  counter.set_grain_mass_kg(run.grain_mass_kg);
  if (resume_from) {
    if (!result.curve.empty()) observer.on_samples(result.curve);
    for (const engine::Snapshot& snap : run.snapshots) observer.on_snapshot(snap);
  } else {
    const double tap_s = s.fill_method == FillMethod::tapped ? tap_duration_s() : 0.0;
    cur.total_s = tap_s + s.settle_s + s.agitation_s + s.duration_s;  // settle_s (the cap) until settled
  }

  auto progress = [&](Phase phase, double separated) {
    observer.on_progress({phase, std::min(1.0, sim.time_s() / cur.total_s), sim.time_s(), separated, sim.step_count()});
  };
  auto checkpoint = [&] {
    engine::StateRecord record = sim.state();
    run.grain_mass_kg = counter.grain_mass_kg();
    run.release_time_s = counter.release_time_s();
    result.straw_passed = counter.straw_passed;
    put_run_state(record, config, run);
    result.straw_passed.clear();
    observer.on_checkpoint(record);
  };
  // One unit of `steps` steps (the rest of it after a resume inside it); false when stopped.
  auto run_unit = [&](std::uint64_t steps) {
    cur.partial_steps += sim.run(steps - cur.partial_steps, counter, stop);
    if (cur.partial_steps < steps) return false;
    cur.partial_steps = 0;
    return true;
  };
  auto unit_done = [&] {
    if (observer.checkpoint_due()) checkpoint();
  };
  auto cancelled = [&] {
    if (observer.checkpoint_on_stop()) checkpoint();
    result.cancelled = true;
    result.straw_passed = std::move(counter.straw_passed);
    result.steps = sim.step_count();
    return result;
  };
  auto kinetic_energy_per_body = [&] {
    const std::size_t bodies = sim.straw_node_positions().size() + sim.sphere_count();
    return bodies > 0 ? sim.kinetic_energy_j() / static_cast<double>(bodies) : 0.0;
  };
  auto emit_snapshots = [&](double t) {
    for (; cur.next_snapshot < snapshot_times.size() && snapshot_times[cur.next_snapshot] <= t + 0.5 * dt; ++cur.next_snapshot) {
      run.snapshots.push_back(sim.snapshot());
      observer.on_snapshot(run.snapshots.back());
    }
  };
  auto record = [&](double t) {
    const CurvePoint point{t, counter.grain_mass_kg() / result.released_grain_mass_kg};
    result.curve.push_back(point);
    observer.on_samples(std::span(&result.curve.back(), 1));
    return point.fraction;
  };

  // 1. Fill: laid above; tapped down if so chosen.
  if (!resume_from) {
    progress(Phase::filling, 0.0);
    if (s.fill_method == FillMethod::tapped) sim.set_oscillation(tap_motion());
  }
  if (cur.phase == Phase::filling) {
    // Whole steps to the bottom of the last period (ż there is at most a ω² dt / 2, 1e-4 m/s),
    // then the box stands still again, as it did while the fill was laid.
    while (cur.done < units.tap_steps) {
      const std::uint64_t chunk = std::min(units.steps_per_sample, units.tap_steps - cur.done);
      if (!run_unit(chunk)) return cancelled();
      cur.done += chunk;
      progress(Phase::filling, 0.0);
      unit_done();
    }
    if (s.fill_method == FillMethod::tapped) {
      engine::OscillationSettings still = agitation_motion(s);
      still.enabled = false;
      sim.set_oscillation(still);
    }
    cur = RunCursor{Phase::settling, 0, 0, cur.total_s, sim.time_s(), false, cur.next_snapshot};
  }

  // 2. Settle with the box still until the bed is at rest (or the cap, counted from the end of
  // the fill), agitate. The energy is checked at the end of each sample interval, never at t = 0
  // (the fill is laid at rest).
  if (cur.phase == Phase::settling) {
    while (cur.done < units.settle_samples && !cur.at_rest) {
      if (!run_unit(units.steps_per_sample)) return cancelled();
      ++cur.done;
      progress(Phase::settling, 0.0);
      cur.at_rest = kinetic_energy_per_body() < s.settle_kinetic_energy_per_body_j;
      unit_done();
    }
    result.settle_s = sim.time_s() - cur.settle_start_s;
    result.settle_capped = !cur.at_rest;
    result.settle_kinetic_energy_per_body_j = kinetic_energy_per_body();
    cur.total_s = sim.time_s() + s.agitation_s + s.duration_s;
    sim.set_oscillation(agitation_motion(s));
    cur.phase = Phase::agitating;
    cur.done = 0;
  }
  if (cur.phase == Phase::agitating) {
    while (cur.done < units.agitation_samples) {
      if (!run_unit(units.steps_per_sample)) return cancelled();
      ++cur.done;
      progress(Phase::agitating, 0.0);
      unit_done();
    }

    // 3. Release the grain layer at rest just above the highest straw: t = 0 of the curve.
    const double release_time = sim.time_s();
    counter.set_release_time(release_time);
    for (auto& p : counter.straw_passed) p.t_s -= release_time;
    result.bed = bed_state(config, sim.straw_node_positions(), sim.straw_node_velocities(), sim.box_z_m());
    const double top = sim.highest_straw_point_m();
    run.release_top_m = std::isfinite(top) ? top : 0.0;
    run.release_box_velocity_m_per_s = sim.box_velocity_m_per_s();
    const std::vector<engine::SphereSpec> grains =
        grain_release(config, run.release_top_m, run.release_box_velocity_m_per_s);
    for (const auto& g : grains) result.released_grain_mass_kg += g.mass_kg;
    result.grain_count = grains.size();
    sim.add_spheres(grains);
    cur.phase = Phase::separating;
    cur.done = 0;
    record(0.0);
    emit_snapshots(0.0);
  }

  // 4. Record S(t) every sample interval until the duration or the stop fraction.
  while (cur.done < units.separation_samples) {
    if (!run_unit(units.steps_per_sample)) return cancelled();
    ++cur.done;
    const double t = static_cast<double>(cur.done) * s.sample_interval_s;
    const double fraction = record(t);
    emit_snapshots(t);
    progress(Phase::separating, fraction);
    if (fraction >= s.stop_fraction) {
      result.reached_stop_fraction = true;
      break;
    }
    unit_done();
  }
  result.straw_passed = std::move(counter.straw_passed);
  result.straw_passage = straw_passage(result.straw_passed, end_on_tilt);
  result.steps = sim.step_count();
  progress(Phase::done, result.curve.back().fraction);
  return result;
}

}  // namespace winnow::experiment
