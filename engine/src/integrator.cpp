// SPDX-License-Identifier: MIT
#include "integrator.hpp"

#include "validation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace winnow::engine {

void kick_drift(SimulationState& s, double dt_step, DriftSinceBuild& drift, bool& bad) {
  const double h = 0.5 * dt_step;
  SphereStore& sp = s.spheres;
  StrawStore& st = s.straws;
  const LateralPeriod& period = s.period;
  const auto ni = static_cast<std::ptrdiff_t>(sp.size());
  const auto nki = static_cast<std::ptrdiff_t>(st.straw_count());
  const double limit = s.min_radius / dt_step;
  const double limit2 = limit * limit;
  std::vector<double> scratch;  // per thread, for the torsion solve
  // (nowait: the straws below touch no sphere.)
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    sp.v[i] += (h * sp.inv_mass[i]) * sp.force[i];
    sp.w[i] += (h * sp.inv_inertia[i]) * sp.torque[i];
    bad |= !(sp.v[i].squaredNorm() <= limit2);
    sp.x[i] += dt_step * sp.v[i];
    if (period.periodic) period.wrap(sp.x[i]);
    drift.add(period.minimum_image(sp.x[i] - sp.x_at_build[i]));
  }
  // One straw at a time: its nodes' kick and drift, then (straw.hpp) the twist the drift gave
  // the joints and the spins through the torsion springs (implicit), which read only the
  // straw's own nodes: no barrier between the two.
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t kk = 0; kk < nki; ++kk) {
    const StrawModel& m = st.models[static_cast<std::size_t>(kk)];
    const std::uint32_t first = m.first_node;
    for (std::uint32_t j = first; j < first + m.node_count; ++j) {
      st.spin[j] += (h * st.spin_inv_inertia[j]) * st.spin_torque[j];  // the segment starting here (0 at a last node)
      if (!st.fixed[j]) {
        st.v[j] += (h * st.node_inv_mass[j]) * st.force[j];
        bad |= !(st.v[j].squaredNorm() <= limit2);
        st.x[j] += dt_step * st.v[j];
      }
      drift.add(st.x[j] - st.x_at_build[j]);  // a fixed node's too: the others' spread is against it
    }
    advance_straw_spins(m, {&st.x[first], &st.v[first], &st.spin[first], &st.twist[first], &st.spin_rate[first]}, dt_step,
                        scratch);
    for (std::uint32_t j = 0; j + 1 < m.node_count; ++j) {
      const double w = st.spin[first + j];
      bad |= !(m.radius_m * m.radius_m * w * w <= limit2);
    }
  }
}

void kick(SimulationState& s, double dt_step, bool& bad) {
  const double h = 0.5 * dt_step;
  SphereStore& sp = s.spheres;
  StrawStore& st = s.straws;
  const auto ni = static_cast<std::ptrdiff_t>(sp.size());
  const auto nki = static_cast<std::ptrdiff_t>(st.straw_count());
  const double limit = s.min_radius / dt_step;
  const double limit2 = limit * limit;
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t ii = 0; ii < ni; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    sp.v[i] += (h * sp.inv_mass[i]) * sp.force[i];
    sp.w[i] += (h * sp.inv_inertia[i]) * sp.torque[i];
    const double r = sp.radius_m[i];
    bad |= !(sp.v[i].squaredNorm() <= limit2 && (r * r) * sp.w[i].squaredNorm() <= limit2);
  }
  // Straws in the blocks of the other straw loops (simulation_state.hpp). (nowait: the end of
  // the step's parallel region waits for every thread.)
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t kk = 0; kk < nki; ++kk) {
    const StrawModel& m = st.models[static_cast<std::size_t>(kk)];
    for (std::uint32_t j = m.first_node; j < m.first_node + m.node_count; ++j) {
      if (!st.fixed[j]) st.v[j] += (h * st.node_inv_mass[j]) * st.force[j];
      st.spin[j] += (h * st.spin_inv_inertia[j]) * st.spin_torque[j];
      bad |= !(st.v[j].squaredNorm() <= limit2);
    }
  }
}

void fail_unstable(const SimulationState& s, double dt_step) {
  const SphereStore& sp = s.spheres;
  const StrawStore& st = s.straws;
  const double limit = s.min_radius / dt_step;
  // Appends only (GCC 12 warns falsely about chains of std::string operator+).
  std::string what;
  auto add_vec = [&what](const Vec3& v) {
    what += '(';
    what += detail::number_text(v.x());
    what += ", ";
    what += detail::number_text(v.y());
    what += ", ";
    what += detail::number_text(v.z());
    what += ')';
  };
  bool found = false;
  for (std::size_t i = 0; i < sp.size() && !found; ++i) {
    const bool finite = sp.x[i].allFinite() && sp.v[i].allFinite() && sp.w[i].allFinite();
    if (!finite || !(sp.v[i].norm() <= limit && sp.radius_m[i] * sp.w[i].norm() <= limit)) {
      found = true;
      what += "sphere id ";
      what += std::to_string(sp.id[i]);
      what += " at ";
      add_vec(sp.x[i]);
      what += " with velocity ";
      add_vec(sp.v[i]);
      what += " m/s, angular velocity ";
      add_vec(sp.w[i]);
      what += " rad/s";
    }
  }
  for (std::size_t k = 0; k < st.straw_count() && !found; ++k) {
    const StrawModel& m = st.models[k];
    for (std::uint32_t j = 0; j < m.node_count && !found; ++j) {
      const std::uint32_t node = m.first_node + j;
      const bool spin_ok = std::isfinite(st.spin[node]) && m.radius_m * std::abs(st.spin[node]) <= limit;
      if (!(st.x[node].allFinite() && st.v[node].allFinite() && st.v[node].norm() <= limit && spin_ok)) {
        found = true;
        what += "straw id ";
        what += std::to_string(st.id[k]);
        what += " node ";
        what += std::to_string(j);
        what += " at ";
        add_vec(st.x[node]);
        what += " with velocity ";
        add_vec(st.v[node]);
        what += " m/s";
        if (j + 1 < m.node_count) {
          what += ", spin of segment ";
          what += std::to_string(j);
          what += ' ';
          what += detail::number_text(st.spin[node]);
          what += " rad/s";
        }
      }
    }
  }
  std::string message = "winnow engine: numerical blow-up at step ";
  message += std::to_string(s.steps + 1);
  message += " (t = ";
  message += detail::number_text(s.time + dt_step);
  message += " s, dt = ";
  message += detail::number_text(dt_step);
  message += " s): ";
  message += what;
  message += " is not finite or moves more than ";
  message += detail::number_text(s.min_radius);
  message += " m (the smallest body radius) in one step; the time step is too large for some contact or spring";
  throw std::runtime_error(message);
}

namespace {

// What the observer hears of straw k as it leaves: its centre of mass, its end-to-end vector and
// its largest joint angle, from the node positions of this step.
PassedBody passed_straw(const StrawStore& st, std::size_t k, double time_s) {
  const StrawModel& m = st.models[k];
  PassedBody body{time_s, BodyKind::straw, st.id[k], st.mass_kg[k]};
  double mass = 0.0;
  for (std::uint32_t j = 0; j < m.node_count; ++j) {
    const std::uint32_t n = m.first_node + j;
    body.position_m += st.node_mass_kg[n] * st.x[n];
    mass += st.node_mass_kg[n];
  }
  body.position_m /= mass;
  body.end_to_end_m = st.x[m.first_node + m.node_count - 1] - st.x[m.first_node];
  for (std::uint32_t j = 1; j + 1 < m.node_count; ++j) {
    const std::uint32_t n = m.first_node + j;
    const Vec3 u1 = st.x[n] - st.x[n - 1], u2 = st.x[n + 1] - st.x[n];
    // atan2(|u1 × u2|, u1·u2): accurate at small angles, where acos of the cosine is not.
    body.max_bend_rad = std::max(body.max_bend_rad, std::atan2(u1.cross(u2).norm(), u1.dot(u2)));
  }
  return body;
}

}  // namespace

void remove_passed(SimulationState& s, Observer* observer) {
  const double depth = s.config.pass_depth_m;
  SphereStore& sp = s.spheres;
  std::vector<std::uint8_t> keep;  // allocated only in a step where some sphere leaves
  for (std::size_t i = 0; i < sp.size(); ++i) {
    if (sp.x[i].z() < -(sp.radius_m[i] + depth)) {
      if (observer) observer->on_passed(PassedBody{s.time, BodyKind::sphere, sp.id[i], sp.mass_kg[i], sp.x[i]});
      if (keep.empty()) keep.assign(sp.size(), 1);
      keep[i] = 0;
    }
  }
  if (!keep.empty() && sp.keep_only(keep)) s.need_rebuild = true;
  // Straws: every node below −pass_depth.
  StrawStore& st = s.straws;
  std::vector<std::uint8_t> drop;  // likewise
  for (std::size_t k = 0; k < st.straw_count(); ++k) {
    const StrawModel& m = st.models[k];
    bool below = true;
    for (std::uint32_t j = 0; j < m.node_count && below; ++j) below = st.x[m.first_node + j].z() < -depth;
    if (below) {
      if (observer) observer->on_passed(passed_straw(st, k, s.time));
      if (drop.empty()) drop.assign(st.straw_count(), 0);
      drop[k] = 1;
    }
  }
  if (!drop.empty()) {
    st.erase(drop);
    s.need_rebuild = true;
  }
  // Keep the lists consistent with the storage (potential_energy, neighbour_pairs read them).
  if (s.need_rebuild) s.rebuild();
}

}  // namespace winnow::engine
