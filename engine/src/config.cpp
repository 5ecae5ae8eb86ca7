// SPDX-License-Identifier: MIT
#include "winnow/engine/config.hpp"

#include "validation.hpp"
#include "winnow/engine/box.hpp"
#include "winnow/engine/contact_law.hpp"
#include "winnow/engine/straw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <utility>

namespace winnow::engine {

std::string number_text(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

namespace detail {

namespace {

void add_error(std::vector<ConfigError>& errors, std::string field, double value, std::string expected) {
  errors.push_back({std::move(field), number_text(value), std::move(expected)});
}

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

std::string vec_text(const Vec3& v) {
  return "(" + number_text(v.x()) + ", " + number_text(v.y()) + ", " + number_text(v.z()) + ")";
}

// Fastest impact a contact must survive: the box's peak speed plus free fall over its height.
// The box speed counts even while the oscillation is switched off: a box that stands still for
// filling and settling is switched to this motion later (Simulation::set_oscillation), and the
// step chosen at construction must survive it.
double reference_impact_speed(const SimulationConfig& c) {
  const OscillationSettings& o = c.box.oscillation;
  const double box_speed = 2.0 * std::numbers::pi * o.frequency_hz * o.amplitude_m;
  return box_speed + std::sqrt(2.0 * c.gravity_m_per_s2.norm() * c.box.height_m) + 0.5;
}

// With local damping a force is up to (1 + λ) times the spring's: every critical step shrinks
// by √(1 + λ) (config.hpp, DampingSettings). Exactly 1 with the restitution model.
CriticalStep with_local_damping(const SimulationConfig& c, CriticalStep step) {
  if (c.damping.model != DampingModel::local || !(c.damping.local_coefficient > 0.0)) return step;
  step.dt_s /= std::sqrt(1.0 + c.damping.local_coefficient);
  step.limited_by += " with local damping (/ sqrt(1 + lambda))";
  return step;
}

}  // namespace

double straw_rest_length_m(const StrawSpec& straw) {
  if (straw.nodes.size() < 2) return 0.0;
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < straw.nodes.size(); ++i) total += (straw.nodes[i + 1] - straw.nodes[i]).norm();
  return total / static_cast<double>(straw.nodes.size() - 1);
}

CriticalStep critical_step_of_sphere(const SimulationConfig& c, const SphereSpec& s) {
  if (!(s.radius_m > 0.0) || !(s.mass_kg > 0.0) || static_cast<std::size_t>(s.material) >= material_count) {
    return {std::numeric_limits<double>::infinity(), ""};
  }
  if (c.contact.normal_model == NormalModel::linear) {
    return with_local_damping(
        c, {std::sqrt(s.mass_kg / c.contact.linear_normal_stiffness_n_per_m), "the linear contact sqrt(m/k_n) of a sphere"});
  }
  // Rayleigh time π r √(ρ/G) / (0.1631 ν + 0.8766) (Li et al. 2005, as in LIGGGHTS and EDEM).
  const MaterialProperties& mp = c.contact.materials[static_cast<std::size_t>(s.material)];
  const double rho = s.mass_kg / (4.0 / 3.0 * std::numbers::pi * s.radius_m * s.radius_m * s.radius_m);
  const double g = mp.youngs_modulus_pa / (2.0 * (1.0 + mp.poisson_ratio));
  const double t_r = std::numbers::pi * s.radius_m * std::sqrt(rho / g) / (0.1631 * mp.poisson_ratio + 0.8766);
  return with_local_damping(c, {t_r, "the Rayleigh time of a sphere"});
}

CriticalStep critical_step_of_straw(const SimulationConfig& c, const ContactLaw& law, const StrawSpec& s) {
  const StrawProperties& p = s.properties;
  const double l = straw_rest_length_m(s);
  if (!(l > 0.0) || !(p.outer_radius_m > 0.0) || !(p.wall_m > 0.0) || p.wall_m > p.outer_radius_m ||
      !(p.unit_mass_kg_per_m > 0.0) || !(p.tensile_modulus_pa > 0.0) || !(p.bending_modulus_pa > 0.0) ||
      !(p.damping_ratio >= 0.0) || !(p.shear_modulus_pa >= 0.0)) {
    return {std::numeric_limits<double>::infinity(), ""};
  }
  CriticalStep out{straw_critical_time_step_s(p, l), "the straw's axial and bending springs"};
  // The light end nodes (half a segment's mass) in contact: against steel (m* = m_end, R* = R)
  // and against another straw's end node (m* = m_end/2, R* = R/2: the lightest and sharpest pair
  // a straw takes part in; a grain is heavier than an end node, so grain–straw is softer).
  const double m_end = 0.5 * p.unit_mass_kg_per_m * l;
  const double r = p.outer_radius_m;
  if (c.contact.normal_model == NormalModel::linear) {
    const double k = c.contact.linear_normal_stiffness_n_per_m;
    const double steel = std::sqrt(m_end / k);
    const double straw = std::sqrt(0.5 * m_end / k);
    if (steel < out.dt_s) out = {steel, "the contact of a straw's end node with steel"};
    if (straw < out.dt_s) out = {straw, "the contact of two straws' end nodes"};
  } else {
    const double v = reference_impact_speed(c);
    const double steel = hertz_impact_step_s(law.pair(Material::straw, Material::steel), m_end, r, v);
    const double straw = hertz_impact_step_s(law.pair(Material::straw, Material::straw), 0.5 * m_end, 0.5 * r, v);
    if (steel < out.dt_s) out = {steel, "the contact of a straw's end node with steel"};
    if (straw < out.dt_s) out = {straw, "the contact of two straws' end nodes"};
  }
  return with_local_damping(c, out);
}

void check_time_step(const SimulationConfig& c, const CriticalStep& critical, std::vector<ConfigError>& errors) {
  const double limit = c.integration.dt_safety_factor * critical.dt_s;
  if (std::isfinite(critical.dt_s) && c.integration.dt_s > limit) {
    add_error(errors, "integration.dt_s", c.integration.dt_s,
              "<= " + number_text(limit) + " s, the largest stable step (dt_safety_factor " +
                  number_text(c.integration.dt_safety_factor) + " x critical step " + number_text(critical.dt_s) +
                  " s of " + critical.limited_by + ")");
  }
}

void validate_sphere(const SimulationConfig& c, const SphereSpec& s, const std::string& prefix,
                     std::vector<ConfigError>& errors) {
  if (!(s.radius_m > 0.0) || !std::isfinite(s.radius_m)) add_error(errors, prefix + ".radius_m", s.radius_m, "> 0");
  if (!(s.mass_kg > 0.0) || !std::isfinite(s.mass_kg)) add_error(errors, prefix + ".mass_kg", s.mass_kg, "> 0");
  if (static_cast<std::size_t>(s.material) >= material_count) {
    errors.push_back({prefix + ".material", std::to_string(static_cast<int>(s.material)), "grain, straw or steel"});
  }
  if (!finite(s.velocity)) errors.push_back({prefix + ".velocity", vec_text(s.velocity), "finite"});
  if (!finite(s.angular_velocity)) {
    errors.push_back({prefix + ".angular_velocity", vec_text(s.angular_velocity), "finite"});
  }
  if (!finite(s.position)) {
    errors.push_back({prefix + ".position", vec_text(s.position), "finite"});
    return;
  }
  if (c.box.lateral == LateralBoundary::walls) {
    if (s.position.x() < 0.0 || s.position.x() > c.box.length_x_m) {
      add_error(errors, prefix + ".position.x", s.position.x(),
                "inside the box footprint [0, " + number_text(c.box.length_x_m) + "] m");
    }
    if (s.position.y() < 0.0 || s.position.y() > c.box.length_y_m) {
      add_error(errors, prefix + ".position.y", s.position.y(),
                "inside the box footprint [0, " + number_text(c.box.length_y_m) + "] m");
    }
  }
  if (c.box.closed_top && s.position.z() > c.box.height_m) {
    add_error(errors, prefix + ".position.z", s.position.z(), "<= box.height_m (" + number_text(c.box.height_m) + " m, closed top)");
  }
}

void validate_straw(const SimulationConfig& c, const StrawSpec& s, const std::string& prefix,
                    std::vector<ConfigError>& errors) {
  const StrawProperties& p = s.properties;
  const std::string pp = prefix + ".properties.";
  if (!(p.outer_radius_m > 0.0) || !std::isfinite(p.outer_radius_m)) {
    add_error(errors, pp + "outer_radius_m", p.outer_radius_m, "> 0");
  }
  if (!(p.wall_m > 0.0) || !(p.wall_m <= p.outer_radius_m)) {
    add_error(errors, pp + "wall_m", p.wall_m, "> 0 and <= outer_radius_m (" + number_text(p.outer_radius_m) + ")");
  }
  if (!(p.unit_mass_kg_per_m > 0.0) || !std::isfinite(p.unit_mass_kg_per_m)) {
    add_error(errors, pp + "unit_mass_kg_per_m", p.unit_mass_kg_per_m, "> 0");
  }
  if (!(p.tensile_modulus_pa > 0.0) || !std::isfinite(p.tensile_modulus_pa)) {
    add_error(errors, pp + "tensile_modulus_pa", p.tensile_modulus_pa, "> 0");
  }
  if (!(p.bending_modulus_pa > 0.0) || !std::isfinite(p.bending_modulus_pa)) {
    add_error(errors, pp + "bending_modulus_pa", p.bending_modulus_pa, "> 0");
  }
  if (!(p.shear_modulus_pa >= 0.0) || !std::isfinite(p.shear_modulus_pa)) {
    add_error(errors, pp + "shear_modulus_pa", p.shear_modulus_pa, ">= 0 (0: no torsion)");
  }
  if (!(p.damping_ratio >= 0.0) || !(p.damping_ratio <= 10.0)) {
    add_error(errors, pp + "damping_ratio", p.damping_ratio, "in [0, 10]");
  }
  if (s.nodes.size() < 2) {
    errors.push_back({prefix + ".nodes", std::to_string(s.nodes.size()) + " nodes", "at least 2 nodes (1 segment)"});
    return;
  }
  if (!s.velocities.empty() && s.velocities.size() != s.nodes.size()) {
    errors.push_back({prefix + ".velocities", std::to_string(s.velocities.size()) + " entries",
                      "none or one per node (" + std::to_string(s.nodes.size()) + ")"});
  }
  for (std::size_t j = 0; j < s.velocities.size(); ++j) {
    if (!finite(s.velocities[j])) {
      errors.push_back({prefix + ".velocities[" + std::to_string(j) + "]", vec_text(s.velocities[j]), "finite"});
    }
  }
  if (!s.spins_rad_per_s.empty() && s.spins_rad_per_s.size() + 1 != s.nodes.size()) {
    errors.push_back({prefix + ".spins_rad_per_s", std::to_string(s.spins_rad_per_s.size()) + " entries",
                      "none or one per segment (" + std::to_string(s.nodes.size() - 1) + ")"});
  }
  for (std::size_t j = 0; j < s.spins_rad_per_s.size(); ++j) {
    if (!std::isfinite(s.spins_rad_per_s[j])) {
      add_error(errors, prefix + ".spins_rad_per_s[" + std::to_string(j) + "]", s.spins_rad_per_s[j], "finite");
    }
  }
  for (std::size_t j = 0; j < s.nodes.size(); ++j) {
    const Vec3& x = s.nodes[j];
    const std::string f = prefix + ".nodes[" + std::to_string(j) + "]";
    if (!finite(x)) {
      errors.push_back({f, vec_text(x), "finite"});
      return;
    }
    if (c.box.lateral == LateralBoundary::walls) {
      if (x.x() < 0.0 || x.x() > c.box.length_x_m) {
        add_error(errors, f + ".x", x.x(), "inside the box footprint [0, " + number_text(c.box.length_x_m) + "] m");
      }
      if (x.y() < 0.0 || x.y() > c.box.length_y_m) {
        add_error(errors, f + ".y", x.y(), "inside the box footprint [0, " + number_text(c.box.length_y_m) + "] m");
      }
    }
    if (c.box.closed_top && x.z() > c.box.height_m) {
      add_error(errors, f + ".z", x.z(), "<= box.height_m (" + number_text(c.box.height_m) + " m, closed top)");
    }
  }
  const double l = straw_rest_length_m(s);
  for (std::size_t j = 0; j + 1 < s.nodes.size(); ++j) {
    const double lj = (s.nodes[j + 1] - s.nodes[j]).norm();
    if (!(lj > 0.0) || std::abs(lj - l) > 0.01 * l) {
      add_error(errors, prefix + ".nodes[" + std::to_string(j + 1) + "]", lj,
                "a segment length within 1 % of the straw's mean segment length " + number_text(l) + " m");
      break;
    }
  }
  // A straw that cannot fit in the box in any orientation.
  const double length = l * static_cast<double>(s.nodes.size() - 1);
  const BoxSettings& b = c.box;
  if (b.lateral == LateralBoundary::walls) {
    const double diagonal = std::sqrt(b.length_x_m * b.length_x_m + b.length_y_m * b.length_y_m + b.height_m * b.height_m);
    if (length > diagonal) {
      add_error(errors, "box.length_x_m", b.length_x_m,
                "a box whose space diagonal (" + number_text(diagonal) + " m) holds " + prefix + " (length " +
                    number_text(length) + " m)");
    }
  } else {
    const double span = 0.5 * std::min(b.length_x_m, b.length_y_m);
    if (length > span) {
      add_error(errors, "box.length_x_m", b.length_x_m,
                "a periodic box at least twice as wide as " + prefix + " (length " + number_text(length) + " m)");
    }
  }
}

}  // namespace detail

namespace {
std::string join_errors(const std::vector<ConfigError>& errors) {
  std::string out = "invalid simulation config:";
  for (const ConfigError& e : errors) out += "\n  " + e.message();
  return out;
}
}  // namespace

InvalidConfig::InvalidConfig(std::vector<ConfigError> errors)
    : m_errors(std::move(errors)), m_what(join_errors(m_errors)) {}

using detail::add_error;

std::vector<ConfigError> validate(const SimulationConfig& c) {
  std::vector<ConfigError> errors;
  const IntegrationSettings& in = c.integration;
  if (!(in.dt_s > 0.0) || !std::isfinite(in.dt_s)) add_error(errors, "integration.dt_s", in.dt_s, "> 0");
  if (!(in.neighbour_skin_m > 0.0) || !std::isfinite(in.neighbour_skin_m)) {
    add_error(errors, "integration.neighbour_skin_m", in.neighbour_skin_m, "> 0");
  }
  if (!(in.dt_safety_factor > 0.0) || !(in.dt_safety_factor <= 1.0)) {
    add_error(errors, "integration.dt_safety_factor", in.dt_safety_factor, "in (0, 1]");
  }
  if (in.threads < 1 || in.threads > 1024) {
    errors.push_back({"integration.threads", std::to_string(in.threads), "in [1, 1024]"});
  }
  if (!detail::finite(c.gravity_m_per_s2)) {
    errors.push_back({"gravity_m_per_s2", detail::vec_text(c.gravity_m_per_s2), "finite"});
  }
  if (!(c.pass_depth_m >= 0.0) || !std::isfinite(c.pass_depth_m)) add_error(errors, "pass_depth_m", c.pass_depth_m, ">= 0");
  const DampingSettings& dm = c.damping;
  if (dm.model != DampingModel::restitution && dm.model != DampingModel::local) {
    errors.push_back({"damping.model", std::to_string(static_cast<int>(dm.model)), "restitution or local"});
  } else if (dm.model == DampingModel::local) {
    if (!(dm.local_coefficient >= 0.0) || !(dm.local_coefficient < 1.0)) {
      add_error(errors, "damping.local_coefficient", dm.local_coefficient, "in [0, 1)");
    }
  } else if (dm.local_coefficient != 0.0) {
    add_error(errors, "damping.local_coefficient", dm.local_coefficient,
              "0 with damping.model restitution (the coefficient acts only with the local model)");
  }

  const ContactSettings& ct = c.contact;
  if (ct.normal_model != NormalModel::hertz && ct.normal_model != NormalModel::linear) {
    errors.push_back({"contact.normal_model", std::to_string(static_cast<int>(ct.normal_model)), "hertz or linear"});
  }
  static constexpr const char* material_names[] = {"grain", "straw", "steel"};
  for (std::size_t a = 0; a < material_count; ++a) {
    const std::string f = std::string("contact.materials[") + std::to_string(a) + "] (" + material_names[a] + ").";
    const MaterialProperties& m = ct.materials[a];
    if (!(m.youngs_modulus_pa > 0.0) || !std::isfinite(m.youngs_modulus_pa)) {
      add_error(errors, f + "youngs_modulus_pa", m.youngs_modulus_pa, "> 0");
    }
    if (!(m.poisson_ratio > -1.0) || !(m.poisson_ratio < 0.5)) {
      add_error(errors, f + "poisson_ratio", m.poisson_ratio, "in (-1, 0.5)");
    }
    for (std::size_t b = 0; b < material_count; ++b) {
      const std::string g = "contact.pairs[" + std::to_string(a) + "][" + std::to_string(b) + "].";
      const PairProperties& p = ct.pairs[a][b];
      const PairProperties& q = ct.pairs[b][a];
      if (!(p.friction >= 0.0) || !std::isfinite(p.friction)) add_error(errors, g + "friction", p.friction, ">= 0");
      if (!(p.restitution > 0.0) || !(p.restitution <= 1.0)) {
        add_error(errors, g + "restitution", p.restitution, "in (0, 1]");
      }
      if (!(p.rolling_friction >= 0.0) || !std::isfinite(p.rolling_friction)) {
        add_error(errors, g + "rolling_friction", p.rolling_friction, ">= 0");
      }
      if (b < a) {
        const std::string mirror = "contact.pairs[" + std::to_string(b) + "][" + std::to_string(a) + "].";
        if (p.friction != q.friction) add_error(errors, g + "friction", p.friction, "= " + mirror + "friction (symmetric table)");
        if (p.restitution != q.restitution) {
          add_error(errors, g + "restitution", p.restitution, "= " + mirror + "restitution (symmetric table)");
        }
        if (p.rolling_friction != q.rolling_friction) {
          add_error(errors, g + "rolling_friction", p.rolling_friction, "= " + mirror + "rolling_friction (symmetric table)");
        }
      }
    }
  }
  if (!(ct.linear_normal_stiffness_n_per_m > 0.0) || !std::isfinite(ct.linear_normal_stiffness_n_per_m)) {
    add_error(errors, "contact.linear_normal_stiffness_n_per_m", ct.linear_normal_stiffness_n_per_m, "> 0");
  }
  if (!(ct.tangential_stiffness_ratio >= 0.0) || !std::isfinite(ct.tangential_stiffness_ratio)) {
    add_error(errors, "contact.tangential_stiffness_ratio", ct.tangential_stiffness_ratio, ">= 0");
  }

  const BoxSettings& b = c.box;
  if (!(b.length_x_m > 0.0) || !std::isfinite(b.length_x_m)) add_error(errors, "box.length_x_m", b.length_x_m, "> 0");
  if (!(b.length_y_m > 0.0) || !std::isfinite(b.length_y_m)) add_error(errors, "box.length_y_m", b.length_y_m, "> 0");
  if (!(b.height_m > 0.0) || !std::isfinite(b.height_m)) add_error(errors, "box.height_m", b.height_m, "> 0");
  if (b.lateral != LateralBoundary::walls && b.lateral != LateralBoundary::periodic) {
    errors.push_back({"box.lateral", std::to_string(static_cast<int>(b.lateral)), "walls or periodic"});
  }
  if (!(b.grating.aperture_m > 0.0) || !std::isfinite(b.grating.aperture_m)) {
    add_error(errors, "box.grating.aperture_m", b.grating.aperture_m, "> 0");
  }
  if (!(b.grating.bar_width_m > 0.0) || !std::isfinite(b.grating.bar_width_m)) {
    add_error(errors, "box.grating.bar_width_m", b.grating.bar_width_m, "> 0");
  }
  if (b.lateral == LateralBoundary::periodic && b.grating.enabled && b.grating.aperture_m > 0.0 &&
      b.grating.bar_width_m > 0.0 && std::isfinite(b.grating.aperture_m + b.grating.bar_width_m)) {
    const double pitch = b.grating.aperture_m + b.grating.bar_width_m;
    for (const auto& [field, length] : {std::pair{"box.length_x_m", b.length_x_m}, std::pair{"box.length_y_m", b.length_y_m}}) {
      if (!(length > 0.0) || !std::isfinite(length)) continue;  // named above
      if (std::string expected = periodic_side_mismatch(length, pitch); !expected.empty()) {
        add_error(errors, field, length, std::move(expected));
      }
    }
  }
  const OscillationSettings& o = b.oscillation;
  if (!(o.amplitude_m >= 0.0) || !std::isfinite(o.amplitude_m)) add_error(errors, "box.oscillation.amplitude_m", o.amplitude_m, ">= 0");
  if (!(o.frequency_hz >= 0.0) || !std::isfinite(o.frequency_hz)) {
    add_error(errors, "box.oscillation.frequency_hz", o.frequency_hz, ">= 0");
  }
  if (!std::isfinite(o.phase_rad)) add_error(errors, "box.oscillation.phase_rad", o.phase_rad, "finite");
  if (!(o.ramp_periods >= 0.0) || !std::isfinite(o.ramp_periods)) {
    add_error(errors, "box.oscillation.ramp_periods", o.ramp_periods, ">= 0");
  }

  double largest_extent = 0.0;  // largest cell a body needs, for the periodic check
  for (std::size_t i = 0; i < c.spheres.size(); ++i) {
    detail::validate_sphere(c, c.spheres[i], "spheres[" + std::to_string(i) + "]", errors);
    largest_extent = std::max(largest_extent, 2.0 * c.spheres[i].radius_m);
  }
  for (std::size_t i = 0; i < c.straws.size(); ++i) {
    detail::validate_straw(c, c.straws[i], "straws[" + std::to_string(i) + "]", errors);
    largest_extent =
        std::max(largest_extent, detail::straw_rest_length_m(c.straws[i]) + 2.0 * c.straws[i].properties.outer_radius_m);
  }
  if (b.lateral == LateralBoundary::periodic && std::isfinite(largest_extent)) {
    const double need = 3.0 * (largest_extent + in.neighbour_skin_m);
    if (b.length_x_m < need) add_error(errors, "box.length_x_m", b.length_x_m, ">= " + number_text(need) + " m (3 search cells, periodic)");
    if (b.length_y_m < need) add_error(errors, "box.length_y_m", b.length_y_m, ">= " + number_text(need) + " m (3 search cells, periodic)");
  }
  if (errors.empty()) {
    detail::CriticalStep worst{std::numeric_limits<double>::infinity(), ""};
    for (const SphereSpec& s : c.spheres) {
      const auto cs = detail::critical_step_of_sphere(c, s);
      if (cs.dt_s < worst.dt_s) worst = cs;
    }
    const ContactLaw law = ContactLaw::from_settings(c.contact);
    for (const StrawSpec& s : c.straws) {
      const auto cs = detail::critical_step_of_straw(c, law, s);
      if (cs.dt_s < worst.dt_s) worst = cs;
    }
    detail::check_time_step(c, worst, errors);
  }
  return errors;
}

namespace {

// The lightest and smallest body of one kind: a lower bound on m* and R* of any pair it is in.
struct ContactPartner {
  double mass_kg = std::numeric_limits<double>::infinity();
  double radius_m = std::numeric_limits<double>::infinity();
  Material material = Material::grain;
  std::string name;  ///< "a kernel"
  std::string pair;  ///< "two kernels"
  bool present = false;
  void take(double m, double r) {
    mass_kg = std::min(mass_kg, m);
    radius_m = std::min(radius_m, r);
    present = true;
  }
};

}  // namespace

TimeStepLimits time_step_limits(const SimulationConfig& c) {
  TimeStepLimits out;
  detail::CriticalStep worst{std::numeric_limits<double>::infinity(), ""};
  for (const SphereSpec& s : c.spheres) {
    const auto cs = detail::critical_step_of_sphere(c, s);
    if (cs.dt_s < worst.dt_s) worst = cs;
  }
  const ContactLaw law = ContactLaw::from_settings(c.contact);
  for (const StrawSpec& s : c.straws) {
    const auto cs = detail::critical_step_of_straw(c, law, s);
    if (cs.dt_s < worst.dt_s) worst = cs;
  }
  out.stable_dt_s = c.integration.dt_safety_factor * worst.dt_s;
  out.stable_limited_by = worst.limited_by;

  std::vector<ContactPartner> partners;
  const char* sphere_names[material_count][2] = {
      {"a kernel", "two kernels"}, {"a straw sphere", "two straw spheres"}, {"a steel sphere", "two steel spheres"}};
  for (std::size_t m = 0; m < material_count; ++m) {
    ContactPartner p;
    p.material = static_cast<Material>(m);
    p.name = sphere_names[m][0];
    p.pair = sphere_names[m][1];
    for (const SphereSpec& s : c.spheres) {
      if (s.material == p.material && s.mass_kg > 0.0 && s.radius_m > 0.0) p.take(s.mass_kg, s.radius_m);
    }
    if (p.present) partners.push_back(p);
  }
  ContactPartner end_node;
  end_node.material = Material::straw;
  end_node.name = "a straw end node";
  end_node.pair = "two straw end nodes";
  for (const StrawSpec& s : c.straws) {
    const double l = detail::straw_rest_length_m(s);
    if (l > 0.0 && s.properties.unit_mass_kg_per_m > 0.0 && s.properties.outer_radius_m > 0.0) {
      end_node.take(0.5 * s.properties.unit_mass_kg_per_m * l, s.properties.outer_radius_m);
    }
  }
  if (end_node.present) partners.push_back(end_node);

  const double v = detail::reference_impact_speed(c);
  out.shortest_contact_s = std::numeric_limits<double>::infinity();
  auto consider = [&](const ContactPartner& a, const ContactPartner* b) {
    // b = nullptr: steel (walls, bars) of infinite mass and radius.
    const double m = b ? a.mass_kg * b->mass_kg / (a.mass_kg + b->mass_kg) : a.mass_kg;
    const double r = b ? a.radius_m * b->radius_m / (a.radius_m + b->radius_m) : a.radius_m;
    const Material mb = b ? b->material : Material::steel;
    const double t_c = c.contact.normal_model == NormalModel::hertz
                           ? hertz_contact_time_s(law.pair(a.material, mb), m, r, v)
                           : std::numbers::pi * std::sqrt(m / c.contact.linear_normal_stiffness_n_per_m);
    if (t_c < out.shortest_contact_s) {
      out.shortest_contact_s = t_c;
      out.contact_limited_by = !b ? a.name + " on steel" : b == &a ? a.pair : a.name + " and " + b->name;
    }
  };
  for (std::size_t i = 0; i < partners.size(); ++i) {
    consider(partners[i], nullptr);
    for (std::size_t j = i; j < partners.size(); ++j) consider(partners[i], &partners[j]);
  }
  if (std::isfinite(out.shortest_contact_s)) {
    if (c.contact.normal_model == NormalModel::hertz) out.contact_limited_by += " at " + number_text(v) + " m/s";
  }
  out.contact_dt_s = out.shortest_contact_s / min_steps_per_contact;
  return out;
}

double critical_time_step_s(const SimulationConfig& c) {
  double dt = std::numeric_limits<double>::infinity();
  for (const SphereSpec& s : c.spheres) dt = std::min(dt, detail::critical_step_of_sphere(c, s).dt_s);
  if (c.straws.empty()) return dt;
  const ContactLaw law = ContactLaw::from_settings(c.contact);
  for (const StrawSpec& s : c.straws) dt = std::min(dt, detail::critical_step_of_straw(c, law, s).dt_s);
  return dt;
}

}  // namespace winnow::engine
