// SPDX-License-Identifier: MIT
#include "run_state.hpp"

#include "winnow/experiment/fields.hpp"

#include <bit>
#include <cmath>
#include <string>
#include <type_traits>

namespace winnow::experiment::detail {

namespace {

using engine::InvalidState;
using engine::StateRecord;
using engine::Vec3;

constexpr const char* format_field = "checkpoint.format_version";

// A config value as a field: numbers as float64 (an int is exact in it), the seed as uint64, an
// enum as its uint8 value, a list as a column.
template <class T>
void put_value(StateRecord& out, const std::string& name, const T& v) {
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    out.put(name, v);
  } else if constexpr (std::is_same_v<T, std::uint64_t>) {
    out.put_scalar(name, v);
  } else if constexpr (std::is_enum_v<T>) {
    out.put_scalar(name, static_cast<std::uint8_t>(v));
  } else {
    out.put_scalar(name, static_cast<double>(v));
  }
}

template <class T>
std::string value_text(const T& v) {
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    std::string text = "[";
    for (std::size_t i = 0; i < v.size(); ++i) text += (i ? ", " : "") + engine::number_text(v[i]);
    return text + "]";
  } else if constexpr (std::is_same_v<T, std::uint64_t>) {
    return std::to_string(v);
  } else if constexpr (std::is_enum_v<T>) {
    return to_string(v);
  } else {
    return engine::number_text(static_cast<double>(v));
  }
}

// The config field `name` of the checkpoint, compared with this config's value `v` bit for bit.
template <class T>
void check_value(const StateRecord& in, const std::string& name, const T& v) {
  auto differs = [&](const std::string& theirs) {
    return InvalidState("the checkpoint is of another experiment: " + name.substr(std::string("config.").size()) +
                        " is " + theirs + " in the checkpoint, " + value_text(v) + " in this one");
  };
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    const auto& theirs = in.get<double>(name, 1);
    bool same = theirs.size() == v.size();
    for (std::size_t i = 0; same && i < v.size(); ++i) same = std::bit_cast<std::uint64_t>(theirs[i]) == std::bit_cast<std::uint64_t>(v[i]);
    if (!same) throw differs(value_text(theirs));
  } else if constexpr (std::is_same_v<T, std::uint64_t>) {
    const auto theirs = in.scalar<std::uint64_t>(name);
    if (theirs != v) throw differs(std::to_string(theirs));
  } else if constexpr (std::is_enum_v<T>) {
    const auto theirs = in.scalar<std::uint8_t>(name);
    if (theirs != static_cast<std::uint8_t>(v)) throw differs("value " + std::to_string(theirs));
  } else {
    const double theirs = in.scalar<double>(name);
    if (std::bit_cast<std::uint64_t>(theirs) != std::bit_cast<std::uint64_t>(static_cast<double>(v))) {
      throw differs(engine::number_text(theirs));
    }
  }
}

template <class Visit>
void walk_config(const ExperimentConfig& config, Visit&& visit) {
  visit_fields(config.crop, [&](const char* name, const auto& v) { visit(std::string("config.crop.") + name, v); });
  visit_fields(config.settings, [&](const char* name, const auto& v) {
    // The thread count changes no bit of the run (simulation.hpp): a checkpoint resumes on any.
    if (std::string_view(name) != "threads") visit(std::string("config.settings.") + name, v);
  });
}

const std::vector<double>& finite(const StateRecord& in, const std::string& name, std::size_t columns,
                                  std::size_t rows = StateRecord::any_rows) {
  const auto& v = in.get<double>(name, columns, rows);
  for (double x : v) {
    if (!std::isfinite(x)) throw InvalidState("state field " + name + " holds " + engine::number_text(x) + ", expected finite numbers");
  }
  return v;
}
double finite_scalar(const StateRecord& in, const std::string& name) { return finite(in, name, 1, 1)[0]; }
bool flag(const StateRecord& in, const std::string& name) {
  const auto v = in.scalar<std::uint8_t>(name);
  if (v > 1) throw InvalidState("state field " + name + " holds " + std::to_string(v) + ", expected 0 or 1");
  return v == 1;
}

std::vector<double> flatten(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& x : v) out.insert(out.end(), {x.x(), x.y(), x.z()});
  return out;
}
std::vector<Vec3> vec3_rows(const std::vector<double>& v) {
  std::vector<Vec3> out;
  out.reserve(v.size() / 3);
  for (std::size_t i = 0; i + 2 < v.size(); i += 3) out.emplace_back(v[i], v[i + 1], v[i + 2]);
  return out;
}

constexpr std::size_t straw_pass_columns = 10;  // t, mass, position (3), axis (3), tilt, bend

void put_snapshot(StateRecord& out, const std::string& prefix, const engine::Snapshot& s) {
  out.put(prefix + "time_box_z", std::vector<double>{s.time_s, s.box_z_m}, 2);
  out.put(prefix + "sphere_ids", s.sphere_ids);
  out.put(prefix + "sphere_positions", flatten(s.sphere_positions), 3);
  out.put(prefix + "sphere_radii", s.sphere_radii_m);
  out.put(prefix + "straw_ids", s.straw_ids);
  std::vector<std::uint32_t> counts;
  std::vector<Vec3> nodes;
  for (const auto& straw : s.straw_nodes) {
    counts.push_back(static_cast<std::uint32_t>(straw.size()));
    nodes.insert(nodes.end(), straw.begin(), straw.end());
  }
  out.put(prefix + "straw_node_counts", std::move(counts));
  out.put(prefix + "straw_nodes", flatten(nodes), 3);
}

engine::Snapshot get_snapshot(const StateRecord& in, const std::string& prefix) {
  engine::Snapshot s;
  const auto& t = finite(in, prefix + "time_box_z", 2, 1);
  s.time_s = t[0];
  s.box_z_m = t[1];
  s.sphere_ids = in.get<std::uint32_t>(prefix + "sphere_ids", 1);
  const std::size_t n = s.sphere_ids.size();
  s.sphere_positions = vec3_rows(finite(in, prefix + "sphere_positions", 3, n));
  s.sphere_radii_m = finite(in, prefix + "sphere_radii", 1, n);
  s.straw_ids = in.get<std::uint32_t>(prefix + "straw_ids", 1);
  const auto& counts = in.get<std::uint32_t>(prefix + "straw_node_counts", 1, s.straw_ids.size());
  const auto nodes = vec3_rows(finite(in, prefix + "straw_nodes", 3));
  std::size_t at = 0;
  for (std::uint32_t c : counts) {
    if (c > nodes.size() - at) break;
    s.straw_nodes.emplace_back(nodes.begin() + static_cast<std::ptrdiff_t>(at), nodes.begin() + static_cast<std::ptrdiff_t>(at + c));
    at += c;
  }
  if (s.straw_nodes.size() != counts.size() || at != nodes.size()) {
    throw InvalidState("state field " + prefix + "straw_node_counts does not add up to the " + std::to_string(nodes.size()) +
                       " rows of " + prefix + "straw_nodes");
  }
  return s;
}

}  // namespace

void put_run_state(StateRecord& out, const ExperimentConfig& config, const RunState& run) {
  out.put_scalar(format_field, checkpoint_format_version);
  walk_config(config, [&](const std::string& name, const auto& v) { put_value(out, name, v); });
  const RunCursor& c = run.cursor;
  out.put_scalar("run.phase", static_cast<std::uint8_t>(c.phase));
  out.put_scalar("run.done", c.done);
  out.put_scalar("run.partial_steps", c.partial_steps);
  out.put_scalar("run.total_s", c.total_s);
  out.put_scalar("run.settle_start_s", c.settle_start_s);
  out.put_scalar<std::uint8_t>("run.at_rest", c.at_rest ? 1 : 0);
  out.put_scalar("run.next_snapshot", c.next_snapshot);
  out.put_scalar("run.grain_mass_kg", run.grain_mass_kg);
  out.put_scalar("run.release_time_s", run.release_time_s);
  out.put("run.release", std::vector<double>{run.release_top_m, run.release_box_velocity_m_per_s}, 2);
  const ExperimentResult& r = run.result;
  std::vector<double> curve;
  for (const CurvePoint& p : r.curve) curve.insert(curve.end(), {p.t_s, p.fraction});
  out.put("run.curve", std::move(curve), 2);
  std::vector<double> passes;
  std::vector<std::uint8_t> end_on;
  for (const StrawPass& p : r.straw_passed) {
    passes.insert(passes.end(), {p.t_s, p.mass_kg, p.position_m.x(), p.position_m.y(), p.position_m.z(), p.axis.x(),
                                 p.axis.y(), p.axis.z(), p.tilt_rad, p.max_bend_rad});
    end_on.push_back(p.end_on ? 1 : 0);
  }
  out.put("run.straw_passed", std::move(passes), straw_pass_columns);
  out.put("run.straw_passed_end_on", std::move(end_on));
  out.put_scalar("run.settle_s", r.settle_s);
  out.put_scalar<std::uint8_t>("run.settle_capped", r.settle_capped ? 1 : 0);
  out.put_scalar("run.settle_kinetic_energy_per_body_j", r.settle_kinetic_energy_per_body_j);
  out.put("run.bed", std::vector<double>{r.bed.height_m, r.bed.solid_fraction, r.bed.kinetic_energy_j,
                                         r.bed.mean_abs_cos_vertical, r.bed.box_z_m},
          5);
  out.put_scalar("run.released_grain_mass_kg", r.released_grain_mass_kg);
  out.put_scalar<std::uint64_t>("run.grain_count", r.grain_count);
  for (std::size_t k = 0; k < run.snapshots.size(); ++k) {
    put_snapshot(out, "run.snapshot." + std::to_string(k) + ".", run.snapshots[k]);
  }
}

RunState get_run_state(const StateRecord& in, const ExperimentConfig& config) {
  if (in.find(format_field) == nullptr) throw InvalidState("not a checkpoint of an experiment: no field " + std::string(format_field));
  const auto version = in.scalar<std::uint64_t>(format_field);
  if (version != checkpoint_format_version) {
    throw InvalidState("the checkpoint has format version " + std::to_string(version) + ", this build reads version " +
                       std::to_string(checkpoint_format_version));
  }
  walk_config(config, [&](const std::string& name, const auto& v) { check_value(in, name, v); });
  RunState run;
  RunCursor& c = run.cursor;
  const auto phase = in.scalar<std::uint8_t>("run.phase");
  if (phase > static_cast<std::uint8_t>(Phase::separating)) {
    throw InvalidState("state field run.phase holds " + std::to_string(phase) + ", expected 0 (filling) to 3 (separating)");
  }
  c.phase = static_cast<Phase>(phase);
  c.done = in.scalar<std::uint64_t>("run.done");
  c.partial_steps = in.scalar<std::uint64_t>("run.partial_steps");
  c.total_s = finite_scalar(in, "run.total_s");
  c.settle_start_s = finite_scalar(in, "run.settle_start_s");
  c.at_rest = flag(in, "run.at_rest");
  c.next_snapshot = in.scalar<std::uint64_t>("run.next_snapshot");
  run.grain_mass_kg = finite_scalar(in, "run.grain_mass_kg");
  run.release_time_s = finite_scalar(in, "run.release_time_s");
  const auto& release = finite(in, "run.release", 2, 1);
  run.release_top_m = release[0];
  run.release_box_velocity_m_per_s = release[1];
  ExperimentResult& r = run.result;
  const auto& curve = finite(in, "run.curve", 2);
  for (std::size_t i = 0; i < curve.size(); i += 2) r.curve.push_back({curve[i], curve[i + 1]});
  const auto& passes = finite(in, "run.straw_passed", straw_pass_columns);
  const std::size_t passed = passes.size() / straw_pass_columns;
  const auto& end_on = in.get<std::uint8_t>("run.straw_passed_end_on", 1, passed);
  for (std::size_t i = 0; i < passed; ++i) {
    const double* p = &passes[straw_pass_columns * i];
    StrawPass s;
    s.t_s = p[0];
    s.mass_kg = p[1];
    s.position_m = Vec3(p[2], p[3], p[4]);
    s.axis = Vec3(p[5], p[6], p[7]);
    s.tilt_rad = p[8];
    s.max_bend_rad = p[9];
    s.end_on = end_on[i] != 0;
    r.straw_passed.push_back(s);
  }
  r.settle_s = finite_scalar(in, "run.settle_s");
  r.settle_capped = flag(in, "run.settle_capped");
  r.settle_kinetic_energy_per_body_j = finite_scalar(in, "run.settle_kinetic_energy_per_body_j");
  const auto& bed = finite(in, "run.bed", 5, 1);
  r.bed = {bed[0], bed[1], bed[2], bed[3], bed[4]};
  r.released_grain_mass_kg = finite_scalar(in, "run.released_grain_mass_kg");
  r.grain_count = in.scalar<std::uint64_t>("run.grain_count");
  if (c.next_snapshot > config.settings.snapshot_times_s.size()) {
    throw InvalidState("state field run.next_snapshot holds " + std::to_string(c.next_snapshot) + ", expected at most " +
                       std::to_string(config.settings.snapshot_times_s.size()) + " (the snapshot times)");
  }
  for (std::uint64_t k = 0; k < c.next_snapshot; ++k) {
    run.snapshots.push_back(get_snapshot(in, "run.snapshot." + std::to_string(k) + "."));
  }
  return run;
}

}  // namespace winnow::experiment::detail
