// SPDX-License-Identifier: MIT
// The state of a Simulation in and out of a StateRecord (Simulation::state / restore): what a
// checkpoint holds. What is saved is everything a step reads that earlier steps wrote:
//   time, step count, rebuild count, whether a list rebuild is pending, the background drag,
//   the box motion and the time it started (the box's acceleration is a function of t − t0);
//   per sphere (storage order, which the lists index): id, x, v, ω, the force and torque of the
//     last force pass (the first half kick of the next step reads them), the external force,
//     the position at the last list build (the skin trigger measures from it), the wall and bar
//     slots (key, shear; rolling);
//   per straw: its id; per node: x, v, force, external force, position at the last build, fixed,
//     the segment spin, its torque of the last pass, the joint twist, the spin the last drift
//     turned the segment with (a force pass between steps, add_straws, reads it); per segment:
//     the wall and bar slots;
//   the pair lists as built, with their histories (pair_lists.hpp, PairLists::save), and the skin
//     they were built with (restored into a simulation of another skin, they are rebuilt at the
//     next step).
// What is not saved is constant for a body (mass, radius, material, the straw models) or
// rewritten before it is read in every step (per-pair force slots, contact findings, segment
// contact forces, grids and scratch). restore() takes the constants from the Simulation it is
// called on, which was built like the saved one, and keeps the bodies the record names in its
// order: so a resumed run sums the same forces in the same order and rebuilds its lists at the
// same steps, the same way, bit for bit.
#include "winnow/engine/simulation.hpp"

#include "simulation_state.hpp"
#include "state_fields.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <utility>

namespace winnow::engine {

namespace {

constexpr std::size_t vec3_slots(std::size_t slots) { return 3 * slots; }

template <std::size_t N>
void put_slots(StateRecord& out, const std::string& prefix, const std::vector<std::array<ObstacleSlot, N>>& slots) {
  std::vector<std::uint32_t> keys;
  std::vector<double> shear;
  keys.reserve(N * slots.size());
  shear.reserve(3 * N * slots.size());
  for (const auto& body : slots) {
    for (const ObstacleSlot& slot : body) {
      keys.push_back(slot.key);
      for (int k = 0; k < 3; ++k) shear.push_back(slot.shear[k]);
    }
  }
  out.put(prefix + "_key", std::move(keys), N);
  out.put(prefix + "_shear", std::move(shear), vec3_slots(N));
}

template <std::size_t N>
void read_slots(const StateRecord& in, const std::string& prefix, std::vector<std::array<ObstacleSlot, N>>& slots) {
  const auto& keys = in.get<std::uint32_t>(prefix + "_key", N, slots.size());
  const auto& shear = state_fields::finite(in, prefix + "_shear", vec3_slots(N), slots.size());
  for (std::size_t b = 0; b < slots.size(); ++b) {
    for (std::size_t i = 0; i < N; ++i) {
      slots[b][i].key = keys[N * b + i];
      const double* s = &shear[3 * (N * b + i)];
      slots[b][i].shear = Vec3(s[0], s[1], s[2]);
    }
  }
}

// The per-body motion arrays by field name, one list for state() and restore(): a new one is
// named here once.
template <class Spheres, class Visit>
void sphere_motion(Spheres& sp, Visit&& visit) {
  visit("engine.spheres.x", sp.x), visit("engine.spheres.v", sp.v), visit("engine.spheres.w", sp.w);
  visit("engine.spheres.force", sp.force), visit("engine.spheres.torque", sp.torque);
  visit("engine.spheres.external", sp.external), visit("engine.spheres.x_at_build", sp.x_at_build);
}
template <class Straws, class Visit>
void node_motion(Straws& st, Visit&& visit) {
  visit("engine.nodes.x", st.x), visit("engine.nodes.v", st.v), visit("engine.nodes.force", st.force);
  visit("engine.nodes.external", st.external), visit("engine.nodes.x_at_build", st.x_at_build);
  visit("engine.nodes.spin", st.spin), visit("engine.nodes.spin_torque", st.spin_torque);
  visit("engine.nodes.twist", st.twist), visit("engine.nodes.spin_rate", st.spin_rate);
}

// One motion array into the record (a Vec3 array as 3 columns) and back, finite, `rows` rows.
template <class T>
void put_motion(StateRecord& out, const char* name, const std::vector<T>& values) {
  if constexpr (std::is_same_v<T, Vec3>) {
    out.put(name, state_fields::flatten(values), 3);
  } else {
    out.put(name, values);
  }
}
template <class T>
void read_motion(const StateRecord& in, const char* name, std::size_t rows, std::vector<T>& values) {
  if constexpr (std::is_same_v<T, Vec3>) {
    state_fields::read_vec3(in, name, rows, values.data());
  } else {
    values = state_fields::finite(in, name, 1, rows);
  }
}

}  // namespace

StateRecord Simulation::state() const {
  const SimulationState& s = *m_state;
  for (const StrawModel& m : s.straws.models) {
    if (m.clamped_start || m.clamped_end) {
      throw std::logic_error("Simulation::state: a clamped straw end (clamp_straw_end, for tests) is not part of a state");
    }
  }
  StateRecord out;
  out.put_scalar("engine.time_s", s.time);
  out.put_scalar("engine.steps", s.steps);
  out.put_scalar("engine.rebuilds", s.rebuilds);
  out.put_scalar<std::uint8_t>("engine.need_rebuild", s.need_rebuild ? 1 : 0);
  out.put_scalar("engine.pairs.skin_m", s.skin);
  out.put_scalar("engine.background_damping_per_s", s.background_damping);
  const OscillationSettings& o = s.box.settings().oscillation;
  out.put("engine.box.oscillation", std::vector<double>{o.amplitude_m, o.frequency_hz, o.phase_rad, o.ramp_periods}, 4);
  out.put_scalar<std::uint8_t>("engine.box.oscillation_enabled", o.enabled ? 1 : 0);
  out.put_scalar("engine.box.oscillation_start_s", s.box.oscillation_start_s());

  const SphereStore& sp = s.spheres;
  out.put("engine.spheres.id", sp.id);
  sphere_motion(sp, [&](const char* name, const auto& field) { put_motion(out, name, field); });
  put_slots(out, "engine.spheres.slot", sp.slots);
  if (sp.rolling) {
    std::vector<double> rolling;
    for (const SphereSlotRolling& r : sp.slot_rolling) {
      for (const Vec3& v : r) rolling.insert(rolling.end(), {v.x(), v.y(), v.z()});
    }
    out.put("engine.spheres.slot_rolling", std::move(rolling), vec3_slots(sphere_slot_count));
  }

  const StrawStore& st = s.straws;
  out.put("engine.straws.id", st.id);
  node_motion(st, [&](const char* name, const auto& field) { put_motion(out, name, field); });
  out.put("engine.nodes.fixed", st.fixed);
  put_slots(out, "engine.segments.slot", st.seg_slots);

  s.pairs.save(out, sp.rolling);
  return out;
}

void Simulation::restore(const StateRecord& in) {
  namespace f = state_fields;
  auto next = std::make_unique<SimulationState>(*m_state);
  SimulationState& s = *next;

  // The spheres the record names, in its order: each one this simulation has, once.
  SphereStore& sp = s.spheres;
  const auto& sphere_ids = in.get<std::uint32_t>("engine.spheres.id", 1);
  std::unordered_map<std::uint32_t, std::uint32_t> index_of_id;
  for (std::size_t i = 0; i < sp.size(); ++i) index_of_id.emplace(sp.id[i], static_cast<std::uint32_t>(i));
  std::vector<std::uint8_t> keep(sp.size(), 0);
  for (std::uint32_t id : sphere_ids) {
    const auto it = index_of_id.find(id);
    if (it == index_of_id.end() || keep[it->second]) {
      throw InvalidState("state field engine.spheres.id holds sphere " + std::to_string(id) + " " +
                         (it == index_of_id.end() ? "that this simulation does not have" : "twice") +
                         ", expected the ids of this simulation's spheres, each once");
    }
    keep[it->second] = 1;
  }
  sp.keep_only(keep);
  index_of_id.clear();
  for (std::size_t i = 0; i < sp.size(); ++i) index_of_id.emplace(sp.id[i], static_cast<std::uint32_t>(i));
  std::vector<std::uint32_t> order(sp.size());
  for (std::size_t i = 0; i < sphere_ids.size(); ++i) order[i] = index_of_id.at(sphere_ids[i]);
  sp.permute(order, s.threads);
  const std::size_t n = sp.size();
  sphere_motion(sp, [&](const char* name, auto& field) { read_motion(in, name, n, field); });
  read_slots(in, "engine.spheres.slot", sp.slots);
  if (sp.rolling) {
    const auto& rolling = f::finite(in, "engine.spheres.slot_rolling", vec3_slots(sphere_slot_count), n);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < sphere_slot_count; ++k) {
        const double* r = &rolling[3 * (sphere_slot_count * i + k)];
        sp.slot_rolling[i][k] = Vec3(r[0], r[1], r[2]);
      }
    }
  }

  // The straws the record names: a subsequence of this simulation's (straws only ever leave).
  StrawStore& st = s.straws;
  const auto& straw_ids = in.get<std::uint32_t>("engine.straws.id", 1);
  std::vector<std::uint8_t> drop(st.straw_count(), 1);
  std::size_t k = 0;
  for (std::uint32_t id : straw_ids) {
    while (k < st.straw_count() && st.id[k] != id) ++k;
    if (k == st.straw_count()) {
      throw InvalidState("state field engine.straws.id holds straw " + std::to_string(id) +
                         " out of order or that this simulation does not have, expected a rising subsequence of " +
                         std::to_string(st.straw_count()) + " straw ids");
    }
    drop[k++] = 0;
  }
  st.erase(drop);
  const std::size_t nodes = st.node_count();
  node_motion(st, [&](const char* name, auto& field) { read_motion(in, name, nodes, field); });
  st.fixed = f::flags(in, "engine.nodes.fixed", nodes);
  read_slots(in, "engine.segments.slot", st.seg_slots);

  s.time = f::finite(in, "engine.time_s", 1, 1)[0];
  s.steps = in.scalar<std::uint64_t>("engine.steps");
  s.rebuilds = in.scalar<std::uint64_t>("engine.rebuilds");
  s.need_rebuild = f::flags(in, "engine.need_rebuild", 1)[0] != 0;
  // Lists built with another skin (or by a version that did not record it: 0.4 mm then) do not
  // hold what this simulation's trigger assumes of them: the next step rebuilds them (the
  // histories go over by id and key, so no contact loses its history).
  const StateField* built_skin = in.find("engine.pairs.skin_m");
  if (built_skin == nullptr || f::finite(in, "engine.pairs.skin_m", 1, 1)[0] != s.skin) s.need_rebuild = true;
  s.background_damping = f::finite(in, "engine.background_damping_per_s", 1, 1)[0];
  s.pairs.restore(in, sp, st, !s.need_rebuild, s.threads);

  const auto& motion = f::finite(in, "engine.box.oscillation", 4, 1);
  OscillationSettings oscillation;
  oscillation.amplitude_m = motion[0];
  oscillation.frequency_hz = motion[1];
  oscillation.phase_rad = motion[2];
  oscillation.ramp_periods = motion[3];
  oscillation.enabled = f::flags(in, "engine.box.oscillation_enabled", 1)[0] != 0;
  const double start_s = f::finite(in, "engine.box.oscillation_start_s", 1, 1)[0];

  // The motion goes through set_oscillation's checks (the time step against its impacts), set at
  // the time it started.
  std::swap(m_state, next);
  try {
    const double now = m_state->time;
    m_state->time = start_s;
    set_oscillation(oscillation);
    m_state->time = now;
  } catch (const InvalidConfig& e) {
    std::swap(m_state, next);
    throw InvalidState(std::string("state fields engine.box.oscillation*: ") + e.what());
  }
}

}  // namespace winnow::engine
