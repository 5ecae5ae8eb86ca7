// SPDX-License-Identifier: MIT
// validate(): every check of an experiment config, each error naming its field, value and allowed
// range; the only maker of a ValidExperiment.
#include "scene.hpp"
#include "winnow/engine/box.hpp"
#include "winnow/experiment/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace winnow::experiment {

using namespace detail;

namespace {

// Collects range errors with the field's full name.
class Checker {
 public:
  explicit Checker(std::vector<ConfigError>& errors) : m_errors(errors) {}

  void positive(const std::string& field, double value) {
    if (!(value > 0.0) || !std::isfinite(value)) fail(field, value, "> 0");
  }
  void non_negative(const std::string& field, double value) {
    if (!(value >= 0.0) || !std::isfinite(value)) fail(field, value, "≥ 0");
  }
  void in_range(const std::string& field, double value, double low, double high, bool low_open = false) {
    const bool above_low = low_open ? value > low : value >= low;
    if (!std::isfinite(value) || !above_low || value > high) {
      fail(field, value, std::string(low_open ? "in (" : "in [") + number_text(low) + ", " + number_text(high) + "]");
    }
  }
  void fail(const std::string& field, double value, const std::string& expected) {
    m_errors.push_back({field, number_text(value), expected});
  }
  void fail(const std::string& field, const std::string& value, const std::string& expected) {
    m_errors.push_back({field, value, expected});
  }

 private:
  std::vector<ConfigError>& m_errors;
};

// Every problem of validate(), in the order the checks run.
std::vector<ConfigError> problems(const ExperimentConfig& config, const BodyLimit& limit) {
  std::vector<ConfigError> errors;
  Checker check(errors);
  const auto& c = config.crop;
  const auto& s = config.settings;

  check.positive("crop.straw_length_m", c.straw_length_m);
  check.positive("crop.straw_radius_m", c.straw_radius_m);
  if (!(c.straw_wall_m > 0.0 && c.straw_wall_m <= c.straw_radius_m)) {
    check.fail("crop.straw_wall_m", c.straw_wall_m, "> 0 and ≤ crop.straw_radius_m (" + number_text(c.straw_radius_m) + ")");
  }
  check.positive("crop.straw_bending_modulus_pa", c.straw_bending_modulus_pa);
  check.positive("crop.straw_tensile_modulus_pa", c.straw_tensile_modulus_pa);
  check.in_range("crop.straw_shear_modulus_pa", c.straw_shear_modulus_pa, 0.0, max_shear_modulus_pa);
  check.positive("crop.straw_unit_mass_kg_per_m", c.straw_unit_mass_kg_per_m);
  check.in_range("crop.straw_damping_ratio", c.straw_damping_ratio, 0.0, 1.0);
  if (c.straw_segments < 1 || c.straw_segments > 64) {
    check.fail("crop.straw_segments", std::to_string(c.straw_segments), "an integer in [1, 64]");
  }
  check.positive("crop.grain_radius_m", c.grain_radius_m);
  check.positive("crop.grain_mass_kg", c.grain_mass_kg);
  check.non_negative("crop.grain_radius_spread_m", c.grain_radius_spread_m);
  if (c.grain_radius_spread != SpreadKind::none && c.grain_radius_m > 0.0 && min_grain_radius_m(c) <= 0.0) {
    check.fail("crop.grain_radius_spread_m", c.grain_radius_spread_m,
               std::string("< ") + number_text(c.grain_radius_spread == SpreadKind::normal ? c.grain_radius_m / 3.0 : c.grain_radius_m) +
                   " so that every kernel keeps a positive radius");
  }
  check.positive("crop.grain_youngs_modulus_pa", c.grain_youngs_modulus_pa);
  check.positive("crop.straw_youngs_modulus_pa", c.straw_youngs_modulus_pa);
  check.positive("crop.steel_youngs_modulus_pa", c.steel_youngs_modulus_pa);
  const std::pair<const char*, double> frictions[] = {
      {"crop.grain_grain_friction", c.grain_grain_friction}, {"crop.grain_straw_friction", c.grain_straw_friction},
      {"crop.grain_steel_friction", c.grain_steel_friction}, {"crop.straw_straw_friction", c.straw_straw_friction},
      {"crop.straw_steel_friction", c.straw_steel_friction}, {"crop.grain_rolling_friction", c.grain_rolling_friction}};
  for (const auto& [field, value] : frictions) check.in_range(field, value, 0.0, 10.0);
  const std::pair<const char*, double> restitutions[] = {
      {"crop.grain_grain_restitution", c.grain_grain_restitution}, {"crop.grain_straw_restitution", c.grain_straw_restitution},
      {"crop.grain_steel_restitution", c.grain_steel_restitution}, {"crop.straw_straw_restitution", c.straw_straw_restitution},
      {"crop.straw_steel_restitution", c.straw_steel_restitution}};
  for (const auto& [field, value] : restitutions) check.in_range(field, value, min_restitution, 1.0);

  check.positive("settings.box_length_x_m", s.box_length_x_m);
  check.positive("settings.box_length_y_m", s.box_length_y_m);
  check.positive("settings.box_height_m", s.box_height_m);
  check.positive("settings.aperture_m", s.aperture_m);
  check.positive("settings.bar_width_m", s.bar_width_m);
  check.non_negative("settings.amplitude_m", s.amplitude_m);
  check.positive("settings.frequency_hz", s.frequency_hz);
  check.positive("settings.straw_area_density_kg_per_m2", s.straw_area_density_kg_per_m2);
  check.positive("settings.grain_area_density_kg_per_m2", s.grain_area_density_kg_per_m2);
  check.non_negative("settings.settle_s", s.settle_s);
  check.positive("settings.settle_kinetic_energy_per_body_j", s.settle_kinetic_energy_per_body_j);
  check.non_negative("settings.agitation_s", s.agitation_s);
  if (!std::isfinite(s.agitation_ramp_periods) || !(s.agitation_ramp_periods == 0.0 || s.agitation_ramp_periods >= 0.5)) {
    // A shorter ramp moves the box faster than the peak speed A·2πf that the time step allows for.
    check.fail("settings.agitation_ramp_periods", s.agitation_ramp_periods, "0 (no ramp) or ≥ 0.5");
  } else if (s.frequency_hz > 0.0 && s.agitation_ramp_periods / s.frequency_hz > s.agitation_s * (1.0 + 1e-9)) {
    check.fail("settings.agitation_ramp_periods", s.agitation_ramp_periods,
               "≤ settings.agitation_s · settings.frequency_hz (" + number_text(s.agitation_s * s.frequency_hz) +
                   "): the ramp must end before the grain is released");
  }
  check.positive("settings.duration_s", s.duration_s);
  check.in_range("settings.stop_fraction", s.stop_fraction, 0.0, 1.0, true);
  check.positive("settings.sample_interval_s", s.sample_interval_s);
  if (s.sample_interval_s > 0.0 && s.duration_s > 0.0 && s.duration_s / s.sample_interval_s > 1.0e6) {
    check.fail("settings.sample_interval_s", s.sample_interval_s,
               "≥ settings.duration_s / 1e6 (" + number_text(s.duration_s / 1.0e6) + "): at most a million samples");
  }
  // Each bad time is named, the first ten of them: 10⁶ bad times made 10⁶ errors (457 MB and
  // 14 s in winnow-run; issue 10, decode fuzzing). The rest are counted in one more.
  constexpr std::size_t named_snapshot_errors = 10;
  std::size_t bad_snapshots = 0;
  for (std::size_t i = 0; i < s.snapshot_times_s.size(); ++i) {
    const double t = s.snapshot_times_s[i];
    if (std::isfinite(t) && t >= 0.0 && t <= s.duration_s) continue;
    if (++bad_snapshots <= named_snapshot_errors) {
      check.in_range("settings.snapshot_times_s[" + std::to_string(i) + "]", t, 0.0, s.duration_s);
    }
  }
  if (bad_snapshots > named_snapshot_errors) {
    check.fail("settings.snapshot_times_s", std::to_string(bad_snapshots - named_snapshot_errors) + " more times",
               "each in [0, " + number_text(s.duration_s) + "] (settings.duration_s)");
  }
  check.non_negative("settings.dt_s", s.dt_s);
  if (s.threads < 1 || s.threads > 256) check.fail("settings.threads", std::to_string(s.threads), "an integer in [1, 256]");
  if (s.damping_model == engine::DampingModel::local) {
    if (!(s.local_damping_coefficient >= 0.0) || !(s.local_damping_coefficient < 1.0)) {
      check.fail("settings.local_damping_coefficient", s.local_damping_coefficient, "in [0, 1)");
    }
  } else if (s.local_damping_coefficient != 0.0) {
    check.fail("settings.local_damping_coefficient", s.local_damping_coefficient,
               "0 with settings.damping_model \"restitution\" (it acts only with \"local\")");
  }
  if (!errors.empty()) return errors;  // the checks below assume the values above are sane

  // Geometry: a straw must fit in the box lying down, and the fill must fit below the top.
  const double fit = std::min(s.box_length_x_m, s.box_length_y_m);
  if (c.straw_length_m + 2.0 * c.straw_radius_m * 1.05 >= fit) {
    check.fail("crop.straw_length_m", c.straw_length_m,
               "< the box's smaller side minus a straw diameter (" + number_text(fit - 2.1 * c.straw_radius_m) +
                   " m): the straw does not fit in the box");
  }
  // Periodic sides: a straw longer than half the period would meet its own image (the engine's
  // minimum-image contacts need every body shorter than half the box). Equality is refused too: the
  // engine sums the segments' rest lengths, which can exceed straw_length_m by a rounding.
  if (s.lateral == engine::LateralBoundary::periodic && c.straw_length_m >= 0.5 * fit) {
    check.fail("settings.lateral", "periodic",
               "\"walls\", or a box whose smaller side is more than twice the straw length (" +
                   number_text(2.0 * c.straw_length_m) + " m; this box: " + number_text(s.box_length_x_m) + " × " +
                   number_text(s.box_length_y_m) + " m), so that a straw never meets its own periodic image");
  }
  // Periodic sides repeat the grating with the box (the engine's rule, named here under the
  // settings field).
  if (s.lateral == engine::LateralBoundary::periodic) {
    for (const auto& [field, length] :
         {std::pair{"settings.box_length_x_m", s.box_length_x_m}, std::pair{"settings.box_length_y_m", s.box_length_y_m}}) {
      if (std::string expected = engine::periodic_side_mismatch(length, s.aperture_m + s.bar_width_m); !expected.empty()) {
        check.fail(field, length, expected);
      }
    }
  }
  if (2.0 * max_grain_radius_m(c) * 1.15 + 2.0 * max_grain_radius_m(c) > fit) {
    check.fail("crop.grain_radius_m", c.grain_radius_m, "small enough that a kernel fits in the box");
  }
  if (const GrainLattice lattice = grain_lattice(config); lattice.sites() > max_grain_lattice_sites) {
    // sites ≈ Lx·Ly / pitch², pitch = 2.3 r_max: the smallest r_max with at most the maximum
    const double smallest = std::sqrt(s.box_length_x_m * s.box_length_y_m / max_grain_lattice_sites) / 2.3;
    check.fail("crop.grain_radius_m", c.grain_radius_m,
               "a largest kernel radius of about " + number_text(smallest) + " m or more in this " +
                   number_text(s.box_length_x_m) + " × " + number_text(s.box_length_y_m) +
                   " m box: the grain layer is laid on a lattice of at most " + number_text(max_grain_lattice_sites) +
                   " sites a level, and this one has " + std::to_string(lattice.nx) + " × " +
                   std::to_string(lattice.ny));
  }
  if (body_count(config).straws < 1) {
    check.fail("settings.straw_area_density_kg_per_m2", s.straw_area_density_kg_per_m2,
               "enough for at least one straw (" + number_text(straw_mass_kg(c) / footprint_m2(s)) + " kg/m²)");
  }
  if (body_count(config).kernels < 1) {
    check.fail("settings.grain_area_density_kg_per_m2", s.grain_area_density_kg_per_m2,
               "enough for at least one kernel (" + number_text(c.grain_mass_kg / footprint_m2(s)) + " kg/m²)");
  }
  const BodyCount count = body_count(config);
  if (count.bodies() > limit.max_bodies) {
    check.fail("settings.box_length_x_m", s.box_length_x_m,
               "a box and area densities that give at most " + std::to_string(limit.max_bodies) + " bodies: " +
                   std::to_string(count.kernels) + " grains and " + std::to_string(count.straws) + " straws exceed " +
                   limit.name + " = " + std::to_string(limit.max_bodies) + " (smaller box or lower area densities)");
  }
  if (!errors.empty()) return errors;
  // The straw fill as laid (measured by laying it) and the grain layer above it start inside the
  // box (the taps only lower the fill). The box is open at the top (no lid), so the throw of the
  // agitation needs no room.
  const double fill = fill_height_m(config), grain = grain_layer_height_m(config);
  if (s.box_height_m < fill + grain) {
    check.fail("settings.box_height_m", s.box_height_m,
               "≥ " + number_text(fill + grain) + " m: the straw fill as laid stands " + number_text(fill) +
                   " m and the grain layer above it " + number_text(grain) + " m");
  }

  // The engine's time-step limits on a representative scene, under our field's name.
  const engine::TimeStepLimits limits = time_step_limits(config);
  // Below 1e-12 s (three orders under the stiffest, lightest real grain contact) a run would never
  // end, and a step of 0 s (an infinite stiffness, a vanishing mass) or 1e-155 s is refused by the
  // engine as the run starts (decode_fuzz): a requested step, or the crop set's limit, under it
  // is refused here.
  constexpr double min_time_step_s = 1e-12;
  if (s.dt_s > 0.0 && s.dt_s < min_time_step_s) {
    check.fail("settings.dt_s", s.dt_s, "0 (choose) or at least " + number_text(min_time_step_s) + " s");
  } else if (!(limits.dt_s() >= min_time_step_s)) {
    check.fail("settings.dt_s", s.dt_s,
               "a crop set whose time step is at least " + number_text(min_time_step_s) + " s; this one's is " +
                   number_text(limits.dt_s()) + " s (the stable step " + number_text(limits.stable_dt_s) + " s: " +
                   limits.stable_limited_by + "; the shortest contact " + number_text(limits.shortest_contact_s) +
                   " s: " + limits.contact_limited_by + "): its stiffnesses and masses are not of a crop");
  } else if (s.dt_s > limits.dt_s()) {
    check.fail("settings.dt_s", s.dt_s,
               "≤ " + number_text(limits.dt_s()) + " s for this crop set (0 = choose): the smaller of the stable step " +
                   number_text(limits.stable_dt_s) + " s (" + limits.stable_limited_by + ") and the shortest contact " +
                   number_text(limits.shortest_contact_s) + " s (" + limits.contact_limited_by + ") / " +
                   number_text(engine::min_steps_per_contact) + " steps");
  }
  return errors;
}

}  // namespace

Validation validate(ExperimentConfig config, const BodyLimit& limit) {
  auto errors = problems(config, limit);
  if (!errors.empty()) return Validation(std::move(errors));
  return Validation(ValidExperiment(std::move(config)));
}

const ValidExperiment& Validation::value() const& {
  if (!m_valid) throw engine::InvalidConfig(m_errors);
  return *m_valid;
}

ValidExperiment Validation::value() && {
  if (!m_valid) throw engine::InvalidConfig(std::move(m_errors));
  return std::move(*m_valid);
}

}  // namespace winnow::experiment
