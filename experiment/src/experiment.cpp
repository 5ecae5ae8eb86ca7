// SPDX-License-Identifier: MIT
#include "winnow/experiment/experiment.hpp"

#include "run_state.hpp"
#include "scene.hpp"
#include "winnow/engine/simulation.hpp"
#include "winnow/experiment/fields.hpp"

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

engine::PairProperties pair(double friction, double restitution, double rolling = 0.0) {
  return {friction, restitution, rolling};
}

// The engine configuration of the box and the materials, without bodies.
engine::SimulationConfig base_simulation(const ExperimentConfig& config) {
  const auto& c = config.crop;
  const auto& s = config.settings;
  engine::SimulationConfig sim;
  sim.integration.threads = s.threads;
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
  const double pitch = 2.0 * r_max * 1.15;
  const auto nx = std::max<std::size_t>(1, static_cast<std::size_t>((s.box_length_x_m - 2.0 * r_max) / pitch));
  const auto ny = std::max<std::size_t>(1, static_cast<std::size_t>((s.box_length_y_m - 2.0 * r_max) / pitch));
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

double grain_layer_height_m(const ExperimentConfig& config) {
  // As grain_layer lays it: the lowest centre 1.1 r_max above the straw, one pitch per level.
  const auto& s = config.settings;
  const double r_max = max_grain_radius_m(config.crop);
  const double pitch = 2.0 * r_max * 1.15;
  const auto nx = std::max<std::size_t>(1, static_cast<std::size_t>((s.box_length_x_m - 2.0 * r_max) / pitch));
  const auto ny = std::max<std::size_t>(1, static_cast<std::size_t>((s.box_length_y_m - 2.0 * r_max) / pitch));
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

}  // namespace

CheckpointSummary check_checkpoint(const ValidExperiment& checked, const engine::StateRecord& checkpoint) {
  const RunState run = get_run_state(checkpoint, checked);
  check_cursor(run, phase_units(checked.settings(), time_step(checked).dt_s));
  return {run.cursor.phase, checkpoint.scalar<std::uint64_t>("engine.steps"), checkpoint.scalar<double>("engine.time_s")};
}

ExperimentResult run_experiment(const ValidExperiment& checked, ExperimentObserver& observer, std::stop_token stop,
                                const engine::StateRecord* resume_from) {
  const ExperimentConfig& config = checked;
  engine::SimulationConfig sim_config = initial_scene(checked);
  const auto& s = config.settings;
  const double dt = sim_config.integration.dt_s;
  const PhaseUnits units = phase_units(s, dt);
  const double end_on_tilt = end_on_max_tilt_rad(s.aperture_m, s.bar_width_m, config.crop.straw_radius_m);
  std::vector<double> snapshot_times = s.snapshot_times_s;
  std::sort(snapshot_times.begin(), snapshot_times.end());

  // Everything the run carries from unit to unit is in `run` and the simulation (a checkpoint
  // holds both, run_state.hpp).
  RunState run;
  if (resume_from) {
    run = get_run_state(*resume_from, config);
    check_cursor(run, units);
  }
  ExperimentResult& result = run.result;
  RunCursor& cur = run.cursor;
  result.straw_count = sim_config.straws.size();
  result.straw_mass_kg = static_cast<double>(result.straw_count) * straw_mass_kg(config.crop);
  result.dt_s = dt;
  result.time_step = time_step(checked);

  engine::Simulation sim(std::move(sim_config));
  PassCounter counter(run.release_time_s, end_on_tilt);
  counter.straw_passed = std::move(result.straw_passed);
  counter.set_grain_mass_kg(run.grain_mass_kg);
  std::vector<engine::SphereSpec> grains;
  if (resume_from) {
    // The bodies the original had (the kernels once released), then their state.
    if (cur.phase == Phase::separating) {
      grains = grain_release(config, run.release_top_m, run.release_box_velocity_m_per_s);
      sim.add_spheres(grains);
    }
    sim.restore(*resume_from);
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
    grains = grain_release(config, run.release_top_m, run.release_box_velocity_m_per_s);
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
