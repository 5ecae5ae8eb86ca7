// SPDX-License-Identifier: MIT
// The public API and the time step. The state and its rooms: simulation_state.hpp (what is held),
// sphere_store / straw_store (the bodies), pair_lists (neighbour search and contact history),
// contact_pass (forces and contact energy), integrator (velocity Verlet and removal).
#include "winnow/engine/simulation.hpp"

#include "contact_pass.hpp"
#include "integrator.hpp"
#include "simulation_state.hpp"
#include "validation.hpp"
#include "winnow/engine/straw.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace winnow::engine {

namespace {

void add_sphere(SimulationState& s, const SphereSpec& spec) {
  s.min_radius = std::min(s.min_radius, spec.radius_m);
  s.spheres.add(spec, s.period);
  s.need_rebuild = true;
}

void add_straw(SimulationState& s, const StrawSpec& spec) {
  s.min_radius = std::min(s.min_radius, spec.properties.outer_radius_m);
  s.straws.add(spec);
  s.need_rebuild = true;
}

double kinetic_energy(const SimulationState& s) {
  const Vec3 vbox(0.0, 0.0, s.box.velocity_m_per_s(s.time));
  const SphereStore& sp = s.spheres;
  const StrawStore& st = s.straws;
  double e = 0.0;
  for (std::size_t i = 0; i < sp.size(); ++i) {
    e += 0.5 * sp.mass_kg[i] * (sp.v[i] + vbox).squaredNorm() + 0.5 / sp.inv_inertia[i] * sp.w[i].squaredNorm();
  }
  for (std::size_t j = 0; j < st.node_count(); ++j) {
    e += 0.5 * st.node_mass_kg[j] * (st.v[j] + vbox).squaredNorm();
    if (st.spin_inv_inertia[j] > 0.0) e += 0.5 / st.spin_inv_inertia[j] * st.spin[j] * st.spin[j];
  }
  return e;
}

}  // namespace

Simulation::Simulation(SimulationConfig config) : m_state(std::make_unique<SimulationState>()) {
  std::vector<ConfigError> errors = validate(config);
  if (!errors.empty()) throw InvalidConfig(std::move(errors));
  SimulationState& s = *m_state;
  s.config = std::move(config);
  s.law = ContactLaw::from_settings(s.config.contact);
  for (const auto& row : s.config.contact.pairs) {
    for (const PairProperties& p : row) s.spheres.rolling = s.spheres.rolling || p.rolling_friction > 0.0;
  }
  s.box = Box(s.config.box);
  s.dt = s.config.integration.dt_s;
  s.threads = s.config.integration.threads;
  s.team_drift.resize(static_cast<std::size_t>(s.threads));
  s.team_bad.resize(static_cast<std::size_t>(s.threads));
  s.skin = s.config.integration.neighbour_skin_m;
  s.period = {s.config.box.lateral == LateralBoundary::periodic, s.config.box.length_x_m, s.config.box.length_y_m};
  for (const SphereSpec& sp : s.config.spheres) add_sphere(s, sp);
  for (const StrawSpec& st : s.config.straws) add_straw(s, st);
  s.rebuild();
  compute_forces(s, 0.0, 0.0);
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step(double dt_s, Observer* observer) {
  SimulationState& s = *m_state;
  const double t_new = s.time + dt_s;
  // (The box moves with time; in the box frame only its acceleration, used below, matters.)
  // One parallel region for the step (each fork, join and barrier costs a wake-up of the other
  // threads, tens of µs when they sleep, OMP_WAIT_POLICY=passive): the first half kick and the
  // drift (v += a dt/2, x += v dt), a barrier (every position moved, the displacements known),
  // then, when the lists hold, the forces and the second half kick in the same region. A step
  // that rebuilds leaves the region after the drift: the rebuild has parallel regions of its own.
  DriftSinceBuild drift;
  bool drift_ran_away = false;
  bool kick_ran_away = false;
  const bool lists_stale = s.need_rebuild;
  auto must_rebuild = [&](const DriftSinceBuild& d) { return lists_stale || !d.lists_hold(s.skin); };
  auto forces_and_kick = [&] {  // the team's part after the drift (and the rebuild, if any)
    bool bad = false;
    compute_forces_team(s, t_new, dt_s);
    kick(s, dt_s, bad);
    if (bad) {
#pragma omp atomic write
      kick_ran_away = true;
    }
  };
#pragma omp parallel num_threads(s.threads)
  {
    const int team = team_size();
    const auto rank = static_cast<std::size_t>(team_rank());
    DriftSinceBuild mine;
    bool my_bad = false;
    kick_drift(s, dt_s, mine, my_bad);
    s.team_drift[rank] = mine;
    s.team_bad[rank] = my_bad ? 1 : 0;
    s.barrier.arrive_and_wait(team);
    // Every thread reduces the same slots, so every thread takes the same branch.
    DriftSinceBuild all;
    bool bad = false;
    for (std::size_t t = 0; t < static_cast<std::size_t>(team); ++t) {
      all.merge(s.team_drift[t]);
      bad = bad || s.team_bad[t] != 0;
    }
    if (rank == 0) drift = all, drift_ran_away = bad;  // read after the region only
    if (!bad && !must_rebuild(all)) forces_and_kick();
  }
  if (drift_ran_away) fail_unstable(s, dt_s);
  if (must_rebuild(drift)) {
    s.rebuild();
#pragma omp parallel num_threads(s.threads)
    forces_and_kick();
  }
  if (kick_ran_away) fail_unstable(s, dt_s);
  s.time = t_new;
  ++s.steps;
  remove_passed(s, observer);
  if (observer) {
    const std::uint64_t every = observer->step_interval();
    if (every > 0 && s.steps % every == 0) {
      StepInfo info;
      info.step = s.steps;
      info.time_s = s.time;
      info.box_z_m = s.box.z_m(s.time);
      info.kinetic_energy_j = observer->wants_kinetic_energy() ? kinetic_energy(s) : 0.0;
      info.sphere_count = s.spheres.size();
      info.straw_count = s.straws.straw_count();
      observer->on_step(info);
    }
  }
}

std::uint64_t Simulation::run(std::uint64_t steps, Observer& observer, std::stop_token stop) {
  std::uint64_t done = 0;
  while (done < steps) {
    if (stop.stop_requested()) break;
    step(m_state->dt, &observer);
    ++done;
  }
  return done;
}

namespace {

// Validates new bodies like the initial ones (each against the current time step), then adds them.
template <class Spec, class Validate, class CriticalStepOf, class Add>
std::vector<std::uint32_t> add_bodies(const SimulationConfig& config, double dt, std::span<const Spec> bodies,
                                      const char* kind, Validate validate, CriticalStepOf critical_step_of, Add add) {
  std::vector<ConfigError> errors;
  detail::CriticalStep worst{std::numeric_limits<double>::infinity(), ""};
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    validate(config, bodies[i], std::string(kind) + "[" + std::to_string(i) + "]", errors);
    const auto cs = critical_step_of(config, bodies[i]);
    if (cs.dt_s < worst.dt_s) worst = cs;
  }
  SimulationConfig check = config;
  check.integration.dt_s = dt;
  detail::check_time_step(check, worst, errors);
  if (!errors.empty()) throw InvalidConfig(std::move(errors));
  std::vector<std::uint32_t> ids;
  for (const Spec& body : bodies) ids.push_back(add(body));
  return ids;
}

}  // namespace

std::vector<std::uint32_t> Simulation::add_spheres(std::span<const SphereSpec> spheres) {
  SimulationState& s = *m_state;
  auto ids = add_bodies(s.config, s.dt, spheres, "spheres", detail::validate_sphere, detail::critical_step_of_sphere,
                        [&s](const SphereSpec& sp) {
                          add_sphere(s, sp);
                          return s.spheres.id.back();
                        });
  s.rebuild();
  compute_forces(s, s.time, 0.0);
  return ids;
}

std::vector<std::uint32_t> Simulation::add_straws(std::span<const StrawSpec> straws) {
  SimulationState& s = *m_state;
  auto critical_step_of_straw = [&s](const SimulationConfig& c, const StrawSpec& st) {
    return detail::critical_step_of_straw(c, s.law, st);
  };
  auto ids = add_bodies(s.config, s.dt, straws, "straws", detail::validate_straw, critical_step_of_straw,
                        [&s](const StrawSpec& st) {
                          add_straw(s, st);
                          return s.straws.id.back();
                        });
  s.rebuild();
  compute_forces(s, s.time, 0.0);
  return ids;
}

void Simulation::set_oscillation(const OscillationSettings& oscillation) {
  SimulationState& s = *m_state;
  // The new motion changes the impact speeds the time step must survive (config.hpp).
  SimulationConfig check = s.config;
  check.box.oscillation = oscillation;
  check.integration.dt_s = s.dt;
  std::vector<ConfigError> errors;
  if (!(oscillation.amplitude_m >= 0.0) || !std::isfinite(oscillation.amplitude_m)) {
    errors.push_back({"box.oscillation.amplitude_m", detail::number_text(oscillation.amplitude_m), ">= 0"});
  }
  if (!(oscillation.frequency_hz >= 0.0) || !std::isfinite(oscillation.frequency_hz)) {
    errors.push_back({"box.oscillation.frequency_hz", detail::number_text(oscillation.frequency_hz), ">= 0"});
  }
  if (!std::isfinite(oscillation.phase_rad)) {
    errors.push_back({"box.oscillation.phase_rad", detail::number_text(oscillation.phase_rad), "finite"});
  }
  if (!(oscillation.ramp_periods >= 0.0) || !std::isfinite(oscillation.ramp_periods)) {
    errors.push_back({"box.oscillation.ramp_periods", detail::number_text(oscillation.ramp_periods), ">= 0"});
  }
  if (errors.empty()) {
    detail::CriticalStep worst{std::numeric_limits<double>::infinity(), ""};
    for (const StrawSpec& t : s.straws.templates) {
      const auto cs = detail::critical_step_of_straw(check, s.law, t);
      if (cs.dt_s < worst.dt_s) worst = cs;
    }
    detail::check_time_step(check, worst, errors);
  }
  if (!errors.empty()) throw InvalidConfig(std::move(errors));
  s.box.set_oscillation(oscillation, s.time);
  s.config.box.oscillation = oscillation;
}

double Simulation::time_s() const { return m_state->time; }
std::uint64_t Simulation::step_count() const { return m_state->steps; }
double Simulation::dt_s() const { return m_state->dt; }
double Simulation::box_z_m() const { return m_state->box.z_m(m_state->time); }
double Simulation::box_velocity_m_per_s() const { return m_state->box.velocity_m_per_s(m_state->time); }
double Simulation::kinetic_energy_j() const { return kinetic_energy(*m_state); }
double Simulation::potential_energy_j() const {
  const SimulationState& s = *m_state;
  const Vec3& g = s.config.gravity_m_per_s2;
  double e = contact_energy_j(s);
  for (std::size_t i = 0; i < s.spheres.size(); ++i) e -= s.spheres.mass_kg[i] * g.dot(s.spheres.x[i]);
  for (std::size_t j = 0; j < s.straws.node_count(); ++j) e -= s.straws.node_mass_kg[j] * g.dot(s.straws.x[j]);
  for (const StrawModel& m : s.straws.models) {
    e += straw_internal_energy_j(m, &s.straws.x[m.first_node], &s.straws.twist[m.first_node]);
  }
  return e;
}
std::size_t Simulation::sphere_count() const { return m_state->spheres.size(); }
std::size_t Simulation::straw_count() const { return m_state->straws.straw_count(); }

double Simulation::highest_straw_point_m() const {
  const SimulationState& s = *m_state;
  double top = -std::numeric_limits<double>::infinity();
  for (const StrawModel& m : s.straws.models) {
    for (std::uint32_t j = 0; j < m.node_count; ++j) top = std::max(top, s.straws.x[m.first_node + j].z() + m.radius_m);
  }
  return top;
}

Snapshot Simulation::snapshot() const {
  const SimulationState& s = *m_state;
  Snapshot snap;
  snap.time_s = s.time;
  snap.box_z_m = s.box.z_m(s.time);
  const Vec3 lift(0.0, 0.0, snap.box_z_m);
  snap.sphere_ids = s.spheres.id;
  snap.sphere_positions.reserve(s.spheres.size());
  for (const Vec3& x : s.spheres.x) snap.sphere_positions.push_back(x + lift);
  snap.sphere_radii_m = s.spheres.radius_m;
  snap.straw_ids = s.straws.id;
  for (const StrawModel& m : s.straws.models) {
    std::vector<Vec3> nodes;
    nodes.reserve(m.node_count);
    for (std::uint32_t j = 0; j < m.node_count; ++j) nodes.push_back(s.straws.x[m.first_node + j] + lift);
    snap.straw_nodes.push_back(std::move(nodes));
  }
  return snap;
}

const SimulationConfig& Simulation::config() const { return m_state->config; }
std::span<const Vec3> Simulation::sphere_positions() const { return m_state->spheres.x; }
std::span<const Vec3> Simulation::sphere_velocities() const { return m_state->spheres.v; }
std::span<const Vec3> Simulation::sphere_angular_velocities() const { return m_state->spheres.w; }
std::span<const Vec3> Simulation::straw_node_positions() const { return m_state->straws.x; }
std::span<const Vec3> Simulation::straw_node_velocities() const { return m_state->straws.v; }
std::span<const double> Simulation::straw_spins() const { return m_state->straws.spin; }
std::span<const std::uint32_t> Simulation::sphere_ids() const { return m_state->spheres.id; }
std::size_t Simulation::straw_first_node(std::size_t straw) const { return m_state->straws.models.at(straw).first_node; }

void Simulation::set_node_external_force(std::size_t node, const Vec3& force_n) { m_state->straws.external.at(node) = force_n; }

void Simulation::set_node_fixed(std::size_t node, bool fixed) {
  SimulationState& s = *m_state;
  s.straws.fixed.at(node) = fixed ? 1 : 0;
  if (fixed) s.straws.v[node].setZero();
}

void Simulation::set_sphere_external_force(std::size_t sphere, const Vec3& force_n) { m_state->spheres.external.at(sphere) = force_n; }

void Simulation::set_sphere_velocity(std::size_t sphere, const Vec3& velocity_m_per_s,
                                     const Vec3& angular_velocity_rad_per_s) {
  m_state->spheres.v.at(sphere) = velocity_m_per_s;
  m_state->spheres.w.at(sphere) = angular_velocity_rad_per_s;
}

void Simulation::set_node_velocity(std::size_t node, const Vec3& velocity_m_per_s) {
  if (!m_state->straws.fixed.at(node)) m_state->straws.v[node] = velocity_m_per_s;
}

void Simulation::set_segment_spin(std::size_t node, double spin_rad_per_s) {
  StrawStore& st = m_state->straws;
  if (st.spin_inv_inertia.at(node) > 0.0) st.spin[node] = st.spin_rate[node] = spin_rad_per_s;
}

void Simulation::clamp_straw_end(std::size_t straw, bool last_end) {
  SimulationState& s = *m_state;
  StrawModel& m = s.straws.models.at(straw);
  if (m.node_count < 2) return;
  const std::uint32_t a = last_end ? m.first_node + m.node_count - 1 : m.first_node;
  const std::uint32_t b = last_end ? a - 1 : a + 1;
  set_node_fixed(a, true);
  // The clamp holds the end segment's axis and turn as they are now (no bend, no twist).
  s.straws.twist[a] = 0.0;
  if (last_end) {
    m.clamped_end = true;
    m.clamp_end_direction = (s.straws.x[a] - s.straws.x[b]).normalized();
  } else {
    m.clamped_start = true;
    m.clamp_start_direction = (s.straws.x[b] - s.straws.x[a]).normalized();
  }
  compute_forces(s, s.time, 0.0);
}

void Simulation::set_background_damping(double rate_per_s) { m_state->background_damping = rate_per_s; }

Simulation::NeighbourPairs Simulation::neighbour_pairs(bool brute_force) const {
  const SimulationState& st = *m_state;
  const SearchScene scene{st.spheres, st.straws, st.period, st.skin, st.threads};
  const std::vector<std::uint32_t>& id = st.spheres.id;
  NeighbourPairs out;
  const std::size_t n = st.spheres.size();
  const auto ns = static_cast<std::uint32_t>(st.straws.segment_count());
  auto ordered = [](std::uint32_t a, std::uint32_t b) { return a < b ? std::pair{a, b} : std::pair{b, a}; };
  if (brute_force) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        if (scene.sphere_pair_near(i, j)) out.sphere_sphere.push_back(ordered(id[i], id[j]));
      }
      for (std::uint32_t g = 0; g < ns; ++g) {
        if (scene.sphere_segment_near(i, g)) out.sphere_segment.emplace_back(id[i], g);
      }
    }
    for (std::uint32_t g = 0; g < ns; ++g) {
      for (std::uint32_t h = g + 1; h < ns; ++h) {
        if (scene.segment_pair_near(g, h)) out.segment_segment.emplace_back(g, h);
      }
    }
  } else {
    // The search the lists are built with (on the simulation's threads), on grids of its own
    // at the current positions.
    NeighbourGrid sphere_grid, segment_grid;
    std::vector<Vec3> mids;
    scene.setup_grids(sphere_grid, segment_grid, mids);
    std::vector<std::uint32_t> cells(n);
    for (std::size_t i = 0; i < n; ++i) cells[i] = sphere_grid.cell_of(st.spheres.x[i]);
    sphere_grid.bin_cells(cells.data(), n, st.threads);
    segment_grid.bin(mids.data(), mids.size(), st.threads);
    SearchScene::Found found;
    scene.search(sphere_grid, segment_grid, mids, found);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::uint32_t p = found.ss_start[i]; p < found.ss_start[i + 1]; ++p) {
        out.sphere_sphere.push_back(ordered(id[i], id[found.ss_j[p]]));
      }
      for (std::uint32_t p = found.sg_start[i]; p < found.sg_start[i + 1]; ++p) {
        out.sphere_segment.emplace_back(id[i], found.sg_seg[p]);
      }
    }
    for (std::size_t p = 0; p < found.gg_a.size(); ++p) out.segment_segment.emplace_back(found.gg_a[p], found.gg_b[p]);
  }
  std::sort(out.sphere_sphere.begin(), out.sphere_sphere.end());
  std::sort(out.sphere_segment.begin(), out.sphere_segment.end());
  std::sort(out.segment_segment.begin(), out.segment_segment.end());
  return out;
}

std::uint64_t Simulation::neighbour_rebuild_count() const { return m_state->rebuilds; }

std::size_t Simulation::memory_bytes() const {
  const SimulationState& s = *m_state;
  return s.spheres.memory_bytes() + s.straws.memory_bytes() + s.pairs.memory_bytes() + bytes_of(s.straws.templates);
}

}  // namespace winnow::engine
