// SPDX-License-Identifier: MIT
#pragma once
// The value that describes one whole simulation, in SI units. Built at the edge (JSON, see
// config/), checked once by validate(), then handed to Simulation and never changed. Nothing in
// the engine reads a string to choose a model: choices are enums.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

namespace winnow::engine {

using Vec3 = Eigen::Vector3d;

/// The three materials of the separation experiment.
enum class Material : std::uint8_t { grain = 0, straw = 1, steel = 2 };
inline constexpr std::size_t material_count = 3;

/// Elastic properties of one material.
struct MaterialProperties {
  double youngs_modulus_pa = 5.0e7;  ///< softened contact modulus (DEM practice, DESIGN §2.2)
  double poisson_ratio = 0.3;
};

/// Properties of one pair of materials.
struct PairProperties {
  double friction = 0.5;          ///< Coulomb coefficient μ [-]
  double restitution = 0.5;       ///< normal coefficient of restitution e ∈ (0, 1] [-]
  double rolling_friction = 0.0;  ///< constant-torque rolling resistance μ_r [-] (0 = off)
};

enum class NormalModel : std::uint8_t {
  hertz,   ///< Hertz normal + Mindlin tangential, Tsuji/Antypov damping (restitution ~ independent of speed)
  linear,  ///< linear spring-dashpot normal + linear tangential spring
};

struct ContactSettings {
  NormalModel normal_model = NormalModel::hertz;
  std::array<MaterialProperties, material_count> materials{};
  /// Symmetric table indexed [a][b] by Material; validate() checks symmetry.
  std::array<std::array<PairProperties, material_count>, material_count> pairs{};
  /// Linear model only: normal stiffness k_n [N/m]; tangential k_t = tangential_stiffness_ratio · k_n.
  double linear_normal_stiffness_n_per_m = 1.0e4;
  double tangential_stiffness_ratio = 2.0 / 7.0;

  [[nodiscard]] const PairProperties& pair(Material a, Material b) const {
    return pairs[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
  }
};

/// Vertical sinusoidal motion of the whole box, τ the time since the motion was switched on:
///   z(τ) = A r(τ) sin(2π f τ + φ),  r(τ) = ½ (1 − cos(π τ / T)) for τ < T, 1 after,
/// T = ramp_periods / f. The raised-cosine amplitude ramp starts the motion with z, ż and (for
/// φ = 0) z̈ continuous, r' = 0 at both ends of the ramp, so no body sees a velocity step; after the
/// ramp the motion is A sin(2π f τ + φ) exactly. ramp_periods = 0: full amplitude at once (a step
/// of A·2πf in velocity). The ramp's peak speed exceeds A·2πf by at most √(1 + 1/(16 n²)) for
/// n = ramp_periods ≥ 1 (3 % for one period), inside the time-step rule's 0.5 m/s margin.
struct OscillationSettings {
  double amplitude_m = 0.050;
  double frequency_hz = 3.5;
  double phase_rad = 0.0;
  bool enabled = true;  ///< false: the box stands still (filling, settling)
  double ramp_periods = 0.0;  ///< n, length of the amplitude ramp in periods of the motion (≥ 0)
};

/// The cross-section of a grating bar: a square of side bar_width_m (top face at z = 0), or a
/// circle of diameter bar_width_m (its crest at z = 0, axis at −bar_width_m/2) as a grate of
/// rods, and as the round bars of Yade's cross-check scene (bench/crosscheck).
enum class BarShape : std::uint8_t {
  square,
  round,
};

/// Floor of the box: square apertures between bars of square or round cross-section. With
/// enabled = false the floor is a solid plane.
struct GratingSettings {
  bool enabled = true;
  double aperture_m = 0.012;   ///< clear width of one square opening
  double bar_width_m = 0.003;  ///< width (and height) of one bar: the square's side, the circle's diameter
  BarShape bar_shape = BarShape::square;
};

enum class LateralBoundary : std::uint8_t {
  walls,     ///< four side walls (steel)
  periodic,  ///< periodic in x and y (a representative patch without wall effects)
};

/// The box: footprint [0, length_x] × [0, length_y], floor (bar tops) at z = 0 in the box frame,
/// open top at height_m (a lid closes it when closed_top is set). The box frame moves vertically.
struct BoxSettings {
  double length_x_m = 0.30;
  double length_y_m = 0.30;
  double height_m = 0.40;
  bool closed_top = false;
  LateralBoundary lateral = LateralBoundary::walls;
  GratingSettings grating{};
  OscillationSettings oscillation{};
};

/// Properties of one straw, a hollow tube (DESIGN §2.1):
///   I_b = π/4 · (R⁴ − (R−e)⁴),  A = π (R² − (R−e)²),  l = L / segments,
///   k_e = E_e A / l (axial), k_b = E_b I_b / l (bending, per joint), k_t = G · 2 I_b / l (torsion).
struct StrawProperties {
  double outer_radius_m = 0.002;             ///< R
  double wall_m = 0.0003;                    ///< e, 0 < e ≤ R
  double unit_mass_kg_per_m = 4.0e-4;        ///< ML
  double tensile_modulus_pa = 1.0e8;         ///< E_e, softened (only bounds dt)
  double bending_modulus_pa = 5.0e9;         ///< E_b
  double shear_modulus_pa = 0.0;             ///< G for torsion, k_t = G J / l (straw.hpp); 0 = no torsion (spins free)
  double damping_ratio = 0.2;                ///< viscous damping of every internal spring
};

/// One straw: its node positions (segments = nodes − 1, all of equal rest length, taken from the
/// initial positions: l = polyline length / segments, each within 1 %; the rest shape is
/// straight and untwisted), its node velocities (empty = at rest; box frame) and the spins of its
/// segments about their own axes (empty = none; one per segment, right-handed about the
/// direction node j → node j+1).
struct StrawSpec {
  std::vector<Vec3> nodes;
  std::vector<Vec3> velocities;
  std::vector<double> spins_rad_per_s;
  StrawProperties properties{};
};

/// One sphere (a grain kernel). Position and velocities are in the box frame (box.hpp): a sphere
/// at rest in the world while the box moves has velocity (0, 0, −v_box(t)).
struct SphereSpec {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
  double radius_m = 0.002;
  double mass_kg = 4.5e-5;
  Material material = Material::grain;
};

struct IntegrationSettings {
  double dt_s = 1.0e-5;
  double neighbour_skin_m = 0.0004;  ///< Verlet skin: the lists are rebuilt before two bodies can close in by more
  /// dt must not exceed safety_factor · (the stiffest spring's or contact's critical step)
  double dt_safety_factor = 0.5;
  int threads = 1;
};

/// Where the motion loses energy (DESIGN §2.2).
enum class DampingModel : std::uint8_t {
  restitution,  ///< the contact law's dashpots (set by each pair's restitution) and the straw's internal damping
  local,        ///< the above plus local non-viscous damping of coefficient λ (Cundall's scheme, as Yade and PFC)
};

/// Local non-viscous damping (Cundall 1987, "Distinct element models of rock and soil structure";
/// Yade's NewtonIntegrator.damping with dampGravity = false; PFC's "local damping"). With
/// model = local, before each kick every component of the damped force F of a body is changed
/// against the body's velocity v relative to the box (the engine's frame):
///   F_i ← F_i − λ |F_i| sign(v_i)     i = x, y, z,   λ = local_coefficient ∈ [0, 1).
/// The damped force of a sphere is the sum of its contacts, and its torque M (all of it contact
/// torque) is damped the same way against ω; that of a straw node is its contacts plus its
/// internal springs (axial, bending, torsion's node forces and their viscous parts), and a straw
/// segment's spin torque (its contacts) is damped against its spin (the torsion springs' torques
/// are integrated with the spins, straw.hpp, and keep only their own viscous damping). Gravity, the box's inertial force,
/// external forces and the background drag are never damped, so free flight in the box is not
/// slowed.
/// A linear contact without dashpot (e = 1) then rebounds with e = √((1 − λ)/(1 + λ)): the force
/// is (1 + λ) k δ while the overlap grows and (1 − λ) k δ while it shrinks, so ½ m v_out² =
/// (1 − λ)/(1 + λ) · ½ m v_in². The restitutions still act with this model (set them to 1 for the
/// scheme alone, as the other codes run it). Because the force is up to (1 + λ) times the spring's,
/// every critical step (critical_time_step_s) is divided by √(1 + λ).
/// Rest: with gravity undamped the scheme has no single rest state. A body whose contact force F
/// lies within [W/(1 + λ), W/(1 − λ)] of the rest of its load W is held by a damping of at most
/// λ |F|, as by static friction. sign(v_i) is therefore taken implicitly, at the velocity of the
/// next half step, with sign(0) the interval [−1, 1]: where a damping of at most λ |F_i| stops
/// the body within the step it only stops it. (An explicit sign makes a resting body chatter at
/// ~λ g dt and creep toward F = W/(1 − λ), the faster the smaller dt.) Away from rest the two are
/// the same but for the instant of the switch, which moves by half a step.
struct DampingSettings {
  DampingModel model = DampingModel::restitution;
  double local_coefficient = 0.0;  ///< λ [-], in [0, 1); 0 with model = restitution
};

/// Everything one simulation needs. Positions are in the box frame at t = 0.
struct SimulationConfig {
  IntegrationSettings integration{};
  Vec3 gravity_m_per_s2{0.0, 0.0, -9.81};
  ContactSettings contact{};
  DampingSettings damping{};
  BoxSettings box{};
  std::vector<SphereSpec> spheres;
  std::vector<StrawSpec> straws;
  /// A body whose lowest point is this far below the floor is taken out and reported passed.
  /// Spheres: centre below −(radius + pass_depth_m); straw: every node below −pass_depth_m.
  double pass_depth_m = 0.0;
};

/// One problem found by validate(): which field, what it held, what was expected.
/// A number as configuration errors write it (printf "%.6g"): every layer's errors use this one.
[[nodiscard]] std::string number_text(double value);

struct ConfigError {
  std::string field;     ///< dotted path, e.g. "straws[3].properties.wall_m"
  std::string value;     ///< the offending value as text
  std::string expected;  ///< e.g. "> 0 and ≤ outer_radius_m (0.002)"
  [[nodiscard]] std::string message() const { return field + " = " + value + ": expected " + expected; }
};

/// Thrown by Simulation's constructor (and add_spheres/add_straws, run_experiment) when
/// validate() finds problems; what() lists every error's message().
class InvalidConfig : public std::exception {
 public:
  explicit InvalidConfig(std::vector<ConfigError> errors);
  [[nodiscard]] const char* what() const noexcept override { return m_what.c_str(); }
  [[nodiscard]] const std::vector<ConfigError>& errors() const { return m_errors; }

 private:
  std::vector<ConfigError> m_errors;
  std::string m_what;
};

/// Checks every field; returns all problems (empty = valid). Includes the time-step check:
/// dt_s above the stable limit gives an error whose `expected` names the largest stable value.
[[nodiscard]] std::vector<ConfigError> validate(const SimulationConfig& config);

/// The largest stable time step of this configuration (before the safety factor), the smallest of:
///   spheres, Hertz: the Rayleigh time π r √(ρ/G) / (0.1631 ν + 0.8766) (ρ from mass and radius);
///   spheres, linear: √(m / k_n);
///   straw end nodes (mass m_e = ML l/2), linear: √(m_e / k_n) against steel, √(m_e / (2 k_n))
///     against another straw's end node;
///   straw end nodes, Hertz: 2/ω (√(1+ζ²) − ζ) at the deepest overlap of an impact at the
///     reference speed v = 2π f A + √(2 |g| H) + 0.5 m/s (box speed plus a fall through the box
///     height; the box speed counts even while box.oscillation is disabled, since a still box is
///     switched to that motion later), ζ = c_n/2 the pair's damping ratio (contact_law.hpp), for
///     an end node on steel (m* = m_e, R* = R) and two end nodes (m* = m_e/2, R* = R/2);
///   straw springs: 2/ω_max (√(1+ζ²) − ζ) with ω_max = max(2√(k_e/m), 4√(k_b/m)/l) (straw.hpp;
///     torsion sets none: the spins go through it implicitly);
///   each divided by √(1 + λ) with local damping (DampingSettings: forces up to (1 + λ) times the springs').
/// The safety factor (integration.dt_safety_factor, 0.5) covers the rest: a node in several
/// contacts at once, or a contact on top of the straw's own springs.
/// +infinity for a configuration without bodies.
[[nodiscard]] double critical_time_step_s(const SimulationConfig& config);

/// Steps of dt in the shortest contact the experiment allows (time_step_limits). The restitution
/// of a Hertz contact at N steps per elastic contact time, over all phases of the step against
/// the first touch (contact_law.hpp, normal_force; a body on steel, tests/engine/contact_test.cpp):
///   e = 0.3: +0.4…+6.3 % at N = 6, +0.2…+4.0 % at N = 7, +0.3…+2.5 % at N = 8, +0.5…+1.2 % at N = 10;
///   e = 0.5: +0.3…+1.9 % at N = 6, 0…+1.3 % at N = 8;  e = 0.1: +2.5…+7.7 % at N = 8, +1.3…+3.3 % at N = 10
///   (the half-step dashpot before it, at N = 8: e = 0.3 up to 11 % off, mean −6.5 %; e = 0.4 up to 8.7 %).
/// 8 is the fewest that keeps every restitution the crop presets use (≥ 0.3) within 3 % with
/// room for a straw's own springs (+0.2 % measured, tests/engine/restitution_test.cpp); below
/// e = 0.3 the error grows (set a smaller dt_s for such crops).
inline constexpr double min_steps_per_contact = 8.0;

/// The two bounds of a time step, each with what sets it (time_step_limits).
struct TimeStepLimits {
  double stable_dt_s = 0.0;         ///< integration.dt_safety_factor × critical_time_step_s
  std::string stable_limited_by;    ///< the spring or contact of that critical step
  double shortest_contact_s = 0.0;  ///< t_c,min: the shortest contact the bodies can make
  std::string contact_limited_by;   ///< the pair of it, and the impact speed
  double contact_dt_s = 0.0;        ///< shortest_contact_s / min_steps_per_contact
  /// The step the experiment chooses (before rounding to its sample interval).
  [[nodiscard]] double dt_s() const { return stable_dt_s < contact_dt_s ? stable_dt_s : contact_dt_s; }
};

/// dt = min(dt_safety_factor × critical step, t_c,min / min_steps_per_contact): stable, and every
/// contact resolved well enough for its restitution. t_c,min is the elastic contact time of the
/// lightest and sharpest pair the bodies can form, at the reference impact speed of
/// critical_time_step_s (the box's peak speed plus a fall through the box height plus 0.5 m/s:
/// the fastest impact the experiment allows; a slower one lasts longer, t_c ∝ v^(−1/5)):
///   Hertz (contact_law.hpp) t_c = 2.9432 (15 m*/(16 E* √R*))^{2/5} v^{−1/5};  linear t_c = π √(m*/k_n);
/// pairs among the lightest, smallest body of each kind (the spheres of each material; the straws'
/// end nodes, ML l/2 with radius R) and steel (m* = m, R* = r): two straw end nodes
/// (m* = ML l/4, R* = R/2) is the shortest in the presets. +infinity for no bodies.
[[nodiscard]] TimeStepLimits time_step_limits(const SimulationConfig& config);

}  // namespace winnow::engine
