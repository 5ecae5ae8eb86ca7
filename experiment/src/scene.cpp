// SPDX-License-Identifier: MIT
// The experiment's scene: the box and materials, the straw fill, the grain layer, the time step,
// the box's motions and the bed's state at release. run_experiment (experiment.cpp) steps through
// its phases; validation.cpp checks that the scene fits and is stable (scene.hpp).
#include "winnow/experiment/experiment.hpp"

#include "scene.hpp"
#include "winnow/engine/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace winnow::experiment {

using namespace detail;

namespace {

using engine::Vec3;

// Straws are laid in horizontal layers this far apart (centre to centre, as a multiple of 2R):
// a small gap so that no two straws overlap when placed.
constexpr double layer_spacing_factor = 1.1;
// A layer is full after this many failed random placements in a row (random sequential adsorption
// of needles jams well below close packing: measured, the layers hold 9–25 % of their area, 14 %
// for the default crop and box, 20 % for the small preset, so fill_height_m lays the fill itself
// rather than estimating it).
constexpr int attempts_per_straw = 200;

// The neighbour lists' Verlet skin, per radius of the smallest body (kernel or straw). The lists
// hold every contact whatever the skin (engine/src/skin_trigger.hpp), so it sets only the cost: a
// wider skin means fewer rebuilds and more candidate pairs per step. Measured on the default
// experiment's agitation (3 000 steps from a checkpoint of seed 2, 1 thread, bench/RESULTS.md "The
// Verlet skin"): 0.4 mm (the engine's default, 0.2 R) 12.7 CPU s, 0.8 mm 10.5, 1.2 mm 9.9,
// 1.6 mm 10.0; 0.6 R is the flat of that minimum. Per radius, so that a crop of smaller or larger
// kernels keeps as many candidates per body.
constexpr double skin_per_radius = 0.6;

engine::PairProperties pair(double friction, double restitution, double rolling = 0.0) {
  return {friction, restitution, rolling};
}

// The engine configuration of the box and the materials, without bodies.
engine::SimulationConfig base_simulation(const ExperimentConfig& config) {
  const auto& c = config.crop;
  const auto& s = config.settings;
  engine::SimulationConfig sim;
  sim.integration.threads = s.threads;
  sim.integration.neighbour_skin_m = skin_per_radius * std::min(min_grain_radius_m(c), c.straw_radius_m);
  sim.contact.normal_model = s.normal_model;
  sim.damping = {s.damping_model, s.local_damping_coefficient};
  using engine::Material;
  auto& m = sim.contact.materials;
  m[static_cast<std::size_t>(Material::grain)].youngs_modulus_pa = c.grain_youngs_modulus_pa;
  m[static_cast<std::size_t>(Material::straw)].youngs_modulus_pa = c.straw_youngs_modulus_pa;
  m[static_cast<std::size_t>(Material::steel)].youngs_modulus_pa = c.steel_youngs_modulus_pa;
  auto set = [&sim](Material a, Material b, engine::PairProperties p) {
    sim.contact.pairs[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] = p;
    sim.contact.pairs[static_cast<std::size_t>(b)][static_cast<std::size_t>(a)] = p;
  };
  set(Material::grain, Material::grain, pair(c.grain_grain_friction, c.grain_grain_restitution, c.grain_rolling_friction));
  set(Material::grain, Material::straw, pair(c.grain_straw_friction, c.grain_straw_restitution, c.grain_rolling_friction));
  set(Material::grain, Material::steel, pair(c.grain_steel_friction, c.grain_steel_restitution, c.grain_rolling_friction));
  set(Material::straw, Material::straw, pair(c.straw_straw_friction, c.straw_straw_restitution));
  set(Material::straw, Material::steel, pair(c.straw_steel_friction, c.straw_steel_restitution));
  set(Material::steel, Material::steel, pair(0.5, 0.5));  // never used: steel bodies do not move
  sim.box.length_x_m = s.box_length_x_m;
  sim.box.length_y_m = s.box_length_y_m;
  sim.box.height_m = s.box_height_m;
  sim.box.lateral = s.lateral;
  sim.box.grating.enabled = true;
  sim.box.grating.aperture_m = s.aperture_m;
  sim.box.grating.bar_width_m = s.bar_width_m;
  sim.box.grating.bar_shape = s.bar_shape;
  sim.box.oscillation.amplitude_m = s.amplitude_m;
  sim.box.oscillation.frequency_hz = s.frequency_hz;
  sim.box.oscillation.enabled = false;  // still while filling and settling
  return sim;
}

// One straw of the crop set, lying along `direction` through `centre`.
engine::StrawSpec make_straw(const CropParameters& c, const Vec3& centre, const Vec3& direction) {
  engine::StrawSpec straw;
  straw.properties = straw_properties(c);
  const double l = c.straw_length_m / c.straw_segments;
  const Vec3 start = centre - 0.5 * c.straw_length_m * direction;
  for (int i = 0; i <= c.straw_segments; ++i) straw.nodes.push_back(start + (i * l) * direction);
  return straw;
}

// A representative scene (one straw, one kernel of the smallest radius) for the time-step limit.
engine::SimulationConfig probe_simulation(const ExperimentConfig& config) {
  engine::SimulationConfig sim = base_simulation(config);
  const Vec3 centre(0.5 * config.settings.box_length_x_m, 0.5 * config.settings.box_length_y_m,
                    0.5 * config.settings.box_height_m);
  sim.straws.push_back(make_straw(config.crop, centre, Vec3::UnitX()));
  engine::SphereSpec grain;
  grain.radius_m = min_grain_radius_m(config.crop);
  grain.mass_kg = config.crop.grain_mass_kg * std::pow(grain.radius_m / config.crop.grain_radius_m, 3);
  grain.position = centre + Vec3(0, 0, 0.1 * config.settings.box_height_m);
  sim.spheres.push_back(grain);
  return sim;
}

// Squared distance between segments [p0,p1] and [q0,q1] (clamped closest points).
double segment_distance_squared(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double c = d1.dot(r), b = d1.dot(d2);
  const double denom = a * e - b * b;
  double s = denom > 1e-30 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  return (p0 + s * d1 - (q0 + t * d2)).squaredNorm();
}

struct PlacedStraw {
  Vec3 a, b;
};

// Lays `count` straight straws without overlap in horizontal layers (random centre, random
// azimuth, a small random tilt), the first layer just above the grating (every fill_method).
std::vector<engine::StrawSpec> layered_fill(const ExperimentConfig& config, std::size_t count, std::mt19937_64& rng) {
  const auto& c = config.crop;
  const auto& s = config.settings;
  const double spacing = layer_spacing_factor * 2.0 * c.straw_radius_m;
  const double margin = c.straw_radius_m * 1.05;
  const double half = 0.5 * c.straw_length_m;
  // Tilt small enough that a straw stays within its layer's slab.
  const double max_tilt = std::asin(std::min(1.0, 0.5 * (spacing - 2.0 * c.straw_radius_m) / half));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<engine::StrawSpec> straws;
  std::vector<PlacedStraw> layer, previous;
  double z = c.straw_radius_m * 1.05;
  int failures = 0;
  while (straws.size() < count) {
    const double azimuth = 2.0 * std::numbers::pi * unit(rng);
    const double tilt = max_tilt * (2.0 * unit(rng) - 1.0);
    const Vec3 dir(std::cos(azimuth) * std::cos(tilt), std::sin(azimuth) * std::cos(tilt), std::sin(tilt));
    const double ex = std::abs(dir.x()) * half + margin, ey = std::abs(dir.y()) * half + margin;
    bool placed = false;
    if (2.0 * ex < s.box_length_x_m && 2.0 * ey < s.box_length_y_m) {
      const Vec3 centre(ex + (s.box_length_x_m - 2.0 * ex) * unit(rng), ey + (s.box_length_y_m - 2.0 * ey) * unit(rng), z);
      const PlacedStraw candidate{centre - half * dir, centre + half * dir};
      const double min_gap2 = std::pow(2.0 * c.straw_radius_m * 1.02, 2);
      auto clear = [&](const std::vector<PlacedStraw>& others) {
        return std::all_of(others.begin(), others.end(), [&](const PlacedStraw& o) {
          return segment_distance_squared(candidate.a, candidate.b, o.a, o.b) > min_gap2;
        });
      };
      if (clear(layer) && clear(previous)) {
        layer.push_back(candidate);
        straws.push_back(make_straw(c, centre, dir));
        placed = true;
        failures = 0;
      }
    }
    if (!placed && ++failures > attempts_per_straw) {  // layer is full: start the next one
      previous = std::move(layer);
      layer.clear();
      z += spacing;
      failures = 0;
    }
  }
  return straws;
}

// The grain layer: a square lattice with jitter, in as many layers as needed, the lowest just above
// `floor_z` (box frame). Kernel mass scales with r³ (constant kernel density).
std::vector<engine::SphereSpec> grain_layer(const ExperimentConfig& config, std::size_t count, double floor_z,
                                            std::mt19937_64& rng) {
  const auto& c = config.crop;
  const auto& s = config.settings;
  const double r_max = max_grain_radius_m(c);
  const auto [pitch, nx, ny] = grain_lattice(config);
  const double jitter = 0.5 * (pitch - 2.0 * r_max);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  // Cells of the lattice are taken in a seeded random order so that a partial layer is spread out.
  std::vector<std::size_t> cells(nx * ny);
  for (std::size_t i = 0; i < cells.size(); ++i) cells[i] = i;
  std::vector<engine::SphereSpec> grains;
  for (std::size_t level = 0; grains.size() < count; ++level) {
    std::shuffle(cells.begin(), cells.end(), rng);
    for (std::size_t cell = 0; cell < cells.size() && grains.size() < count; ++cell) {
      const double x0 = (s.box_length_x_m - static_cast<double>(nx - 1) * pitch) / 2.0;
      const double y0 = (s.box_length_y_m - static_cast<double>(ny - 1) * pitch) / 2.0;
      engine::SphereSpec g;
      g.radius_m = detail::grain_radius_sample(c, rng);
      g.mass_kg = c.grain_mass_kg * std::pow(g.radius_m / c.grain_radius_m, 3);
      g.position = Vec3(x0 + static_cast<double>(cells[cell] % nx) * pitch + jitter * unit(rng),
                        y0 + static_cast<double>(cells[cell] / nx) * pitch + jitter * unit(rng),
                        floor_z + r_max * 1.1 + static_cast<double>(level) * pitch);
      g.material = engine::Material::grain;
      grains.push_back(g);
    }
  }
  return grains;
}

}  // namespace

namespace detail {

double grain_radius_sample(const CropParameters& c, std::mt19937_64& rng) {
  switch (c.grain_radius_spread) {
    case SpreadKind::none: return c.grain_radius_m;
    case SpreadKind::uniform:
      return std::uniform_real_distribution<double>(c.grain_radius_m - c.grain_radius_spread_m,
                                                    c.grain_radius_m + c.grain_radius_spread_m)(rng);
    case SpreadKind::normal: {
      std::normal_distribution<double> normal(c.grain_radius_m, c.grain_radius_spread_m);
      for (;;) {  // truncated at ±3σ so no kernel is absurdly small or large
        const double r = normal(rng);
        if (std::abs(r - c.grain_radius_m) <= 3.0 * c.grain_radius_spread_m) return r;
      }
    }
  }
  return c.grain_radius_m;
}

engine::ContactSettings kernel_contact(const CropParameters& crop, engine::NormalModel normal_model) {
  using engine::Material;
  engine::ContactSettings contact{};
  contact.normal_model = normal_model;
  contact.materials[static_cast<std::size_t>(Material::grain)].youngs_modulus_pa = crop.grain_youngs_modulus_pa;
  contact.materials[static_cast<std::size_t>(Material::steel)].youngs_modulus_pa = crop.steel_youngs_modulus_pa;
  auto set = [&contact](Material a, Material b, engine::PairProperties p) {
    contact.pairs[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] = p;
    contact.pairs[static_cast<std::size_t>(b)][static_cast<std::size_t>(a)] = p;
  };
  set(Material::grain, Material::grain, {crop.grain_grain_friction, crop.grain_grain_restitution, crop.grain_rolling_friction});
  set(Material::grain, Material::steel, {crop.grain_steel_friction, crop.grain_steel_restitution, crop.grain_rolling_friction});
  return contact;
}

double footprint_m2(const ExperimentSettings& s) { return s.box_length_x_m * s.box_length_y_m; }

double straw_mass_kg(const CropParameters& c) { return c.straw_length_m * c.straw_unit_mass_kg_per_m; }

double max_grain_radius_m(const CropParameters& c) {
  switch (c.grain_radius_spread) {
    case SpreadKind::none: return c.grain_radius_m;
    case SpreadKind::uniform: return c.grain_radius_m + c.grain_radius_spread_m;
    case SpreadKind::normal: return c.grain_radius_m + 3.0 * c.grain_radius_spread_m;  // truncated at 3σ
  }
  return c.grain_radius_m;
}

double min_grain_radius_m(const CropParameters& c) {
  return 2.0 * c.grain_radius_m - max_grain_radius_m(c);
}

double fill_height_m(const ExperimentConfig& config) {
  // The fill initial_scene lays (same seed, same stream): its highest point, exactly.
  std::mt19937_64 rng(config.settings.seed);
  double top = 0.0;
  for (const auto& straw : layered_fill(config, body_count(config).straws, rng)) {
    for (const Vec3& node : straw.nodes) top = std::max(top, node.z());
  }
  return top + config.crop.straw_radius_m;
}

GrainLattice grain_lattice(const ExperimentConfig& config) {
  const auto& s = config.settings;
  const double r_max = max_grain_radius_m(config.crop);
  GrainLattice lattice;
  lattice.pitch_m = 2.0 * r_max * 1.15;
  const auto across = [&](double length_m) {
    // 1e15 sites a side at most: a cast of a larger (or NaN) ratio to an integer is undefined.
    const double n = (length_m - 2.0 * r_max) / lattice.pitch_m;
    if (!(n >= 1.0)) return std::size_t{1};  // NaN too
    return n < 1e15 ? static_cast<std::size_t>(n) : static_cast<std::size_t>(1e15);
  };
  lattice.nx = across(s.box_length_x_m);
  lattice.ny = across(s.box_length_y_m);
  return lattice;
}

double grain_layer_height_m(const ExperimentConfig& config) {
  // As grain_layer lays it: the lowest centre 1.1 r_max above the straw, one pitch per level.
  const double r_max = max_grain_radius_m(config.crop);
  const auto [pitch, nx, ny] = grain_lattice(config);
  const std::size_t levels = (body_count(config).kernels + nx * ny - 1) / (nx * ny);
  return 1.1 * r_max + static_cast<double>(levels > 0 ? levels - 1 : 0) * pitch + r_max;
}

engine::TimeStepLimits time_step_limits(const ExperimentConfig& config) {
  return engine::time_step_limits(probe_simulation(config));
}

}  // namespace detail

namespace {
/// round(x) as a count, saturated at max_body_count: a ratio of valid (positive, finite) values
/// can still be 10³⁰⁰ or +Inf (a straw 5e-324 m long), and std::llround of that is unspecified
/// (LLONG_MIN here) — 2⁶³ straws whose node count wrapped to a few, so validate() passed the body
/// limit and laid the fill for ever (issue 10, decode fuzzing).
std::size_t saturated_count(double x) {
  constexpr double max_body_count = 1e15;  // × 65 nodes a straw still fits in 64 bits
  if (!(x >= 0.0)) return 0;
  return static_cast<std::size_t>(std::llround(std::min(x, max_body_count)));
}
}  // namespace

BodyCount body_count(const ExperimentConfig& config) {
  const auto& c = config.crop;
  const auto& s = config.settings;
  BodyCount count;
  count.straws = saturated_count(s.straw_area_density_kg_per_m2 * footprint_m2(s) / straw_mass_kg(c));
  count.kernels = saturated_count(s.grain_area_density_kg_per_m2 * footprint_m2(s) / c.grain_mass_kg);
  count.nodes_per_straw = static_cast<std::size_t>(c.straw_segments + 1);
  return count;
}

engine::StrawProperties straw_properties(const CropParameters& c) {
  engine::StrawProperties p;
  p.outer_radius_m = c.straw_radius_m;
  p.wall_m = c.straw_wall_m;
  p.unit_mass_kg_per_m = c.straw_unit_mass_kg_per_m;
  p.tensile_modulus_pa = c.straw_tensile_modulus_pa;
  p.bending_modulus_pa = c.straw_bending_modulus_pa;
  p.shear_modulus_pa = c.straw_shear_modulus_pa;
  p.damping_ratio = c.straw_damping_ratio;
  return p;
}

BedState bed_state(const ExperimentConfig& config, std::span<const Vec3> node_positions,
                   std::span<const Vec3> node_velocities, double box_z_m) {
  const auto& c = config.crop;
  const auto per_straw = static_cast<std::size_t>(c.straw_segments + 1);
  const std::size_t straws = node_positions.size() / per_straw;
  const double interior_mass = c.straw_unit_mass_kg_per_m * c.straw_length_m / c.straw_segments;
  auto node_mass = [&](std::size_t j) {
    const std::size_t k = j % per_straw;
    return k == 0 || k + 1 == per_straw ? 0.5 * interior_mass : interior_mass;
  };
  BedState bed;
  bed.box_z_m = box_z_m;
  if (straws == 0) return bed;
  // Mass-weighted 95 % quantile of the node heights.
  std::vector<std::pair<double, double>> heights;  // (z, m)
  heights.reserve(node_positions.size());
  double total = 0.0;
  for (std::size_t j = 0; j < straws * per_straw; ++j) {
    heights.emplace_back(node_positions[j].z(), node_mass(j));
    total += node_mass(j);
  }
  std::sort(heights.begin(), heights.end());
  double below = 0.0, z95 = heights.back().first;
  for (const auto& [z, m] : heights) {
    below += m;
    if (below >= 0.95 * total * (1.0 - 1e-12)) {
      z95 = z;
      break;
    }
  }
  bed.height_m = z95 + c.straw_radius_m;
  const double envelope = static_cast<double>(straws) * std::numbers::pi * c.straw_radius_m * c.straw_radius_m * c.straw_length_m;
  bed.solid_fraction = bed.height_m > 0.0 ? 0.95 * envelope / (footprint_m2(config.settings) * bed.height_m) : 0.0;
  for (std::size_t j = 0; j < straws * per_straw && j < node_velocities.size(); ++j) {
    bed.kinetic_energy_j += 0.5 * node_mass(j) * node_velocities[j].squaredNorm();
  }
  double cos_sum = 0.0;
  std::size_t segments = 0;
  for (std::size_t i = 0; i < straws; ++i) {
    for (std::size_t k = 0; k + 1 < per_straw; ++k) {
      const Vec3 d = node_positions[i * per_straw + k + 1] - node_positions[i * per_straw + k];
      const double length = d.norm();
      if (length > 0.0) cos_sum += std::abs(d.z()) / length, ++segments;
    }
  }
  bed.mean_abs_cos_vertical = segments > 0 ? cos_sum / static_cast<double>(segments) : 0.0;
  return bed;
}

engine::OscillationSettings tap_motion() {
  const double peak_acceleration = tap_acceleration_g * engine::SimulationConfig{}.gravity_m_per_s2.norm();
  engine::OscillationSettings oscillation;
  // v = A ω and a = A ω²: ω = a / v, A = v² / a.
  oscillation.amplitude_m = tap_speed_m_per_s * tap_speed_m_per_s / peak_acceleration;
  oscillation.frequency_hz = peak_acceleration / (2.0 * std::numbers::pi * tap_speed_m_per_s);
  oscillation.phase_rad = 0.0;
  oscillation.ramp_periods = 1.0;
  oscillation.enabled = true;
  return oscillation;
}

double tap_duration_s() { return (tap_periods - 0.25) / tap_motion().frequency_hz; }

engine::OscillationSettings agitation_motion(const ExperimentSettings& s) {
  engine::OscillationSettings oscillation;
  oscillation.amplitude_m = s.amplitude_m;
  oscillation.frequency_hz = s.frequency_hz;
  oscillation.phase_rad = 0.0;
  oscillation.ramp_periods = s.agitation_ramp_periods;
  oscillation.enabled = true;
  return oscillation;
}

engine::SimulationConfig initial_scene(const ValidExperiment& checked) {
  const ExperimentConfig& config = checked;
  const auto& s = config.settings;
  std::mt19937_64 rng(s.seed);
  engine::SimulationConfig sim_config = base_simulation(config);
  sim_config.straws = layered_fill(config, body_count(config).straws, rng);  // tapped or not
  sim_config.integration.dt_s = time_step(checked).dt_s;
  return sim_config;
}

TimeStep time_step(const ValidExperiment& checked) {
  const ExperimentConfig& config = checked;
  const auto& s = config.settings;
  // An integer number of steps per sample interval, no larger than the limits allow (stable, and
  // min_steps_per_contact in the shortest contact); a requested dt_s is rounded down to that,
  // never up.
  TimeStep out;
  out.limits = detail::time_step_limits(config);
  const double wanted = s.dt_s > 0.0 ? s.dt_s : out.limits.dt_s();
  const double steps = std::ceil(s.sample_interval_s / wanted - 1e-9);
  out.dt_s = s.sample_interval_s / steps;
  // The 1e-9 keeps a requested interval / n at n steps despite its rounding, but lets a quotient
  // just above an integer round to a step a few ulps above `wanted`, which the engine refuses
  // (decode_fuzz): then one step more; past 2⁵³ steps an interval (+1 is lost) it is the limit.
  if (out.dt_s > wanted) out.dt_s = std::min(wanted, s.sample_interval_s / (steps + 1.0));
  out.shortest_contact_steps = out.limits.shortest_contact_s / out.dt_s;
  return out;
}

std::vector<engine::SphereSpec> grain_release(const ExperimentConfig& config, double top_z_m,
                                              double box_velocity_m_per_s) {
  // Its own stream, so that the grain layer does not depend on how many draws the fill took.
  std::mt19937_64 rng(config.settings.seed ^ 0x9e3779b97f4a7c15ULL);
  auto grains = grain_layer(config, body_count(config).kernels, top_z_m, rng);
  for (auto& g : grains) g.velocity = Vec3(0.0, 0.0, -box_velocity_m_per_s);
  return grains;
}

}  // namespace winnow::experiment
