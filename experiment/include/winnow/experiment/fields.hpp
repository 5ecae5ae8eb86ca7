// SPDX-License-Identifier: MIT
#pragma once
// The fields of CropParameters and ExperimentSettings, by name, in one place. The C++ edges walk
// this list (the JSON of config/, and through it the archive's crop and settings attributes), so
// a new field is listed here once for them. The wire types must list the fields again
// (idl/winnow.idl, whose own walk the JSON <-> IDL mapping uses): tests/idl/field_list_test.cpp
// fails while the two lists differ, and tests/experiment/fields_test.cpp while a member of the
// structs is missing here. `visit(name, member)` is called for each field in declaration order.

#include "winnow/experiment/experiment.hpp"

namespace winnow::experiment {

template <class Crop, class Visitor>
  requires std::is_same_v<std::remove_const_t<Crop>, CropParameters>
void visit_fields(Crop& c, Visitor&& visit) {
  visit("straw_length_m", c.straw_length_m);
  visit("straw_radius_m", c.straw_radius_m);
  visit("straw_wall_m", c.straw_wall_m);
  visit("straw_bending_modulus_pa", c.straw_bending_modulus_pa);
  visit("straw_tensile_modulus_pa", c.straw_tensile_modulus_pa);
  visit("straw_shear_modulus_pa", c.straw_shear_modulus_pa);
  visit("straw_unit_mass_kg_per_m", c.straw_unit_mass_kg_per_m);
  visit("straw_damping_ratio", c.straw_damping_ratio);
  visit("straw_segments", c.straw_segments);
  visit("grain_radius_m", c.grain_radius_m);
  visit("grain_mass_kg", c.grain_mass_kg);
  visit("grain_radius_spread", c.grain_radius_spread);
  visit("grain_radius_spread_m", c.grain_radius_spread_m);
  visit("grain_youngs_modulus_pa", c.grain_youngs_modulus_pa);
  visit("straw_youngs_modulus_pa", c.straw_youngs_modulus_pa);
  visit("steel_youngs_modulus_pa", c.steel_youngs_modulus_pa);
  visit("grain_grain_friction", c.grain_grain_friction);
  visit("grain_straw_friction", c.grain_straw_friction);
  visit("grain_steel_friction", c.grain_steel_friction);
  visit("straw_straw_friction", c.straw_straw_friction);
  visit("straw_steel_friction", c.straw_steel_friction);
  visit("grain_grain_restitution", c.grain_grain_restitution);
  visit("grain_straw_restitution", c.grain_straw_restitution);
  visit("grain_steel_restitution", c.grain_steel_restitution);
  visit("straw_straw_restitution", c.straw_straw_restitution);
  visit("straw_steel_restitution", c.straw_steel_restitution);
  visit("grain_rolling_friction", c.grain_rolling_friction);
}

template <class Settings, class Visitor>
  requires std::is_same_v<std::remove_const_t<Settings>, ExperimentSettings>
void visit_fields(Settings& s, Visitor&& visit) {
  visit("box_length_x_m", s.box_length_x_m);
  visit("box_length_y_m", s.box_length_y_m);
  visit("box_height_m", s.box_height_m);
  visit("lateral", s.lateral);
  visit("aperture_m", s.aperture_m);
  visit("bar_width_m", s.bar_width_m);
  visit("bar_shape", s.bar_shape);
  visit("amplitude_m", s.amplitude_m);
  visit("frequency_hz", s.frequency_hz);
  visit("straw_area_density_kg_per_m2", s.straw_area_density_kg_per_m2);
  visit("grain_area_density_kg_per_m2", s.grain_area_density_kg_per_m2);
  visit("settle_s", s.settle_s);
  visit("settle_kinetic_energy_per_body_j", s.settle_kinetic_energy_per_body_j);
  visit("agitation_s", s.agitation_s);
  visit("agitation_ramp_periods", s.agitation_ramp_periods);
  visit("duration_s", s.duration_s);
  visit("stop_fraction", s.stop_fraction);
  visit("sample_interval_s", s.sample_interval_s);
  visit("snapshot_times_s", s.snapshot_times_s);
  visit("normal_model", s.normal_model);
  visit("dt_s", s.dt_s);
  visit("seed", s.seed);
  visit("threads", s.threads);
  visit("damping_model", s.damping_model);
  visit("local_damping_coefficient", s.local_damping_coefficient);
  visit("fill_method", s.fill_method);
}

/// Names of the enum values as they appear at the edges (JSON, CLI, archive).
inline constexpr const char* to_string(SpreadKind k) {
  switch (k) {
    case SpreadKind::none: return "none";
    case SpreadKind::uniform: return "uniform";
    case SpreadKind::normal: return "normal";
  }
  return "?";
}
inline constexpr const char* to_string(engine::LateralBoundary k) {
  return k == engine::LateralBoundary::walls ? "walls" : "periodic";
}
inline constexpr const char* to_string(engine::BarShape k) {
  return k == engine::BarShape::square ? "square" : "round";
}
inline constexpr const char* to_string(engine::NormalModel k) {
  return k == engine::NormalModel::hertz ? "hertz" : "linear";
}
inline constexpr const char* to_string(engine::DampingModel k) {
  return k == engine::DampingModel::restitution ? "restitution" : "local";
}
inline constexpr const char* to_string(FillMethod k) {
  switch (k) {
    case FillMethod::layers: return "layers";
    case FillMethod::tapped: return "tapped";
  }
  return "?";
}

/// Parses an enum name; false when the name is not one of the values.
bool from_string(std::string_view name, SpreadKind& out);
bool from_string(std::string_view name, engine::LateralBoundary& out);
bool from_string(std::string_view name, engine::BarShape& out);
bool from_string(std::string_view name, engine::NormalModel& out);
bool from_string(std::string_view name, engine::DampingModel& out);
bool from_string(std::string_view name, FillMethod& out);

}  // namespace winnow::experiment
