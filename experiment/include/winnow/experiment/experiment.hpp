// SPDX-License-Identifier: MIT
#pragma once
// The stationary separation experiment after Baader (1969), Huisman (1978) and Beck (1992),
// DESIGN §2.3: fill the box with straw, let it settle, agitate it, release a grain layer on top
// all at once (t = 0 of the curve), and record the separated grain fraction
//   S(t) = separated grain mass / released grain mass
// until duration_s or S ≥ stop_fraction. Pure computation: data leaves through ExperimentObserver.

#include "winnow/engine/config.hpp"
#include "winnow/engine/observer.hpp"
#include "winnow/engine/simulation.hpp"
#include "winnow/engine/state_record.hpp"
#include "winnow/experiment/straw_pass.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stop_token>
#include <string>
#include <utility>
#include <vector>

namespace winnow::experiment {

using engine::ConfigError;

enum class SpreadKind : std::uint8_t { none, uniform, normal };

/// How the straw fill is made (DESIGN §2.3 step 1; README "The bed the grain meets").
enum class FillMethod : std::uint8_t {
  /// Laid at once, without overlap, in horizontal layers of randomly placed, slightly tilted
  /// straws, each layer on the one below (random sequential adsorption: a layer jams at 9–25 % of
  /// its area), then settled with the box still.
  layers,
  /// Laid as layers, then tapped down: the box vibrates gently (tap_periods periods, peak speed
  /// tap_speed_m_per_s, peak acceleration tap_acceleration_g · g, so that the bed lifts off and
  /// lands once a period) and stops at the bottom of a period, where it is at rest; then the bed
  /// settles. Tapping is how a loose fibre fill is densified (a tapped-density test).
  tapped,
};

/// The taps of FillMethod::tapped. The peak speed is a tapped-density tester's impact (a 3 mm
/// drop, √(2 g · 3 mm) = 0.24 m/s; ASTM D7481, USP ⟨616⟩); the peak acceleration 1.5 g lifts the
/// bed off the floor in every period, as a tap does; f = a_peak / (2π v_peak) = 9.4 Hz, amplitude
/// v_peak² / a_peak = 4.2 mm. Ten taps (1.04 s to the stop) take the small preset's bed from
/// φ = 0.160 to 0.17–0.18 (README); the first taps compact most (compaction goes as the log of
/// the number of taps, Knight et al. 1995).
inline constexpr double tap_speed_m_per_s = 0.25;
inline constexpr double tap_acceleration_g = 1.5;
inline constexpr int tap_periods = 10;

/// Bounds of crop fields that no time step guards (validate(); docs/fields.md). A restitution of
/// 10⁻⁶ is a dead stop already (the Hertz dashpot runs to 1e-20 and blows up at 1e-100); torsion
/// is integrated implicitly and runs to 1e14 Pa, blowing up at 1e308 (both found by replaying
/// the bus fuzzer's stream): 1e13 Pa is twenty times diamond's shear modulus.
inline constexpr double min_restitution = 1e-6;
inline constexpr double max_shear_modulus_pa = 1e13;

/// Crop properties (the factors of a sensitivity study). Names follow the paper: L, R, e, E_b,
/// E_e, ML, GR, GW.
struct CropParameters {
  double straw_length_m = 0.15;                ///< L
  double straw_radius_m = 0.002;               ///< R (outer)
  double straw_wall_m = 0.0003;                ///< e
  double straw_bending_modulus_pa = 5.0e9;     ///< E_b
  double straw_tensile_modulus_pa = 1.0e8;     ///< E_e (softened; bounds dt only)
  /// G for torsion (0 = off). Wheat straw's rigidity modulus was measured at 267–547 MPa by
  /// torque on stem internodes (O'Dogherty, Huber, Dyson & Marshall 1995, "A study of the
  /// physical and mechanical properties of wheat straw", J. Agric. Eng. Res. 62, 133–142, with no
  /// effect of maturity); 400 MPa is the middle of that range (only the abstract's range could be
  /// read, not the per-internode table). It sets no time step (straw.hpp).
  double straw_shear_modulus_pa = 4.0e8;
  double straw_unit_mass_kg_per_m = 4.0e-4;    ///< ML
  double straw_damping_ratio = 0.2;
  int straw_segments = 8;
  double grain_radius_m = 0.002;               ///< GR
  double grain_mass_kg = 4.5e-5;               ///< GW
  SpreadKind grain_radius_spread = SpreadKind::none;
  double grain_radius_spread_m = 0.0;          ///< half-width (uniform) or standard deviation (normal)
  double grain_youngs_modulus_pa = 5.0e7;
  double straw_youngs_modulus_pa = 5.0e7;
  double steel_youngs_modulus_pa = 5.0e7;
  double grain_grain_friction = 0.5, grain_straw_friction = 0.5, grain_steel_friction = 0.4;
  double straw_straw_friction = 0.6, straw_steel_friction = 0.4;
  double grain_grain_restitution = 0.5, grain_straw_restitution = 0.4, grain_steel_restitution = 0.6;
  double straw_straw_restitution = 0.3, straw_steel_restitution = 0.4;
  double grain_rolling_friction = 0.0;
};

/// Experiment settings: the box, its motion, the amounts of crop, the timing.
struct ExperimentSettings {
  double box_length_x_m = 0.30;
  double box_length_y_m = 0.30;
  double box_height_m = 0.50;  ///< ≥ the straw fill as laid plus the grain layer (validate())
  engine::LateralBoundary lateral = engine::LateralBoundary::walls;
  double aperture_m = 0.012;
  double bar_width_m = 0.003;
  /// Cross-section of the grating's bars: "square" (side bar_width_m, top face at z = 0) or
  /// "round" (diameter bar_width_m, crest at z = 0), engine::BarShape.
  engine::BarShape bar_shape = engine::BarShape::square;
  double amplitude_m = 0.050;
  double frequency_hz = 3.5;
  double straw_area_density_kg_per_m2 = 1.5;
  double grain_area_density_kg_per_m2 = 0.2;
  /// Settling, box still, after the fill (laid, and tapped with FillMethod::tapped): the straw
  /// falls onto the grating until the bed is at rest, i.e. the kinetic energy per body (straw
  /// nodes, box frame) at the end of a sample interval is below settle_kinetic_energy_per_body_j,
  /// but for at most settle_s (the cap; the result says whether it was reached).
  double settle_s = 2.0;
  /// 1e-10 J: a straw node (about 1e-5 kg) moving at about 4 mm/s, 5e-4 of its m g R.
  double settle_kinetic_energy_per_body_j = 1.0e-10;
  double agitation_s = 2.0;        ///< box oscillates before the grain is released (ramp included)
  /// The amplitude ramp at the start of agitation, in periods of the motion (raised cosine,
  /// engine::OscillationSettings): the box starts without a velocity jump. 0 = full amplitude at
  /// once; else ≥ 0.5 and ending within agitation_s.
  double agitation_ramp_periods = 1.0;
  double duration_s = 10.0;        ///< after release
  double stop_fraction = 0.99;
  double sample_interval_s = 0.01;
  std::vector<double> snapshot_times_s;  ///< after release; snapshots reach the observer
  engine::NormalModel normal_model = engine::NormalModel::hertz;
  double dt_s = 0.0;               ///< 0 = choose: safety factor · critical step
  std::uint64_t seed = 1;
  int threads = 1;
  /// Where the motion loses energy (engine::DampingSettings): "restitution" (the contact
  /// restitutions and the straw's internal damping alone) or "local" (those plus local
  /// non-viscous damping of coefficient local_damping_coefficient on contact and straw-spring
  /// forces relative to the box, as Yade and PFC; set the restitutions to 1 for that scheme alone).
  engine::DampingModel damping_model = engine::DampingModel::restitution;
  double local_damping_coefficient = 0.0;  ///< λ ∈ [0, 1) with damping_model local; 0 otherwise
  /// How the straw fill is made (FillMethod). settle_s caps the settling that follows the taps;
  /// those take their own tap_duration_s().
  FillMethod fill_method = FillMethod::tapped;
};

struct ExperimentConfig {
  CropParameters crop{};
  ExperimentSettings settings{};
};

class Validation;
struct BodyLimit;

/// An ExperimentConfig that validate() accepted. Only validate() makes one and nothing changes it
/// afterwards, so run_experiment and initial_scene take it without checking again (the engine
/// still checks its own SimulationConfig at its boundary). It reads as the plain value it holds.
class ValidExperiment {
 public:
  [[nodiscard]] const ExperimentConfig& config() const { return m_config; }
  [[nodiscard]] const CropParameters& crop() const { return m_config.crop; }
  [[nodiscard]] const ExperimentSettings& settings() const { return m_config.settings; }
  operator const ExperimentConfig&() const { return m_config; }  // implicit: it is one, read-only

 private:
  friend Validation validate(ExperimentConfig config, const BodyLimit& limit);
  explicit ValidExperiment(ExperimentConfig config) : m_config(std::move(config)) {}
  ExperimentConfig m_config;
};

/// What validate() returns: the checked config, or every problem found (never both).
class Validation {
 public:
  [[nodiscard]] bool ok() const { return m_valid.has_value(); }
  /// Every problem, each naming its field (prefix "crop." or "settings."); empty when ok().
  [[nodiscard]] const std::vector<ConfigError>& errors() const { return m_errors; }
  /// The checked config. Throws engine::InvalidConfig listing errors() when not ok().
  [[nodiscard]] const ValidExperiment& value() const&;
  [[nodiscard]] ValidExperiment value() &&;

 private:
  friend Validation validate(ExperimentConfig config, const BodyLimit& limit);
  explicit Validation(ValidExperiment valid) : m_valid(std::move(valid)) {}
  explicit Validation(std::vector<ConfigError> errors) : m_errors(std::move(errors)) {}
  std::optional<ValidExperiment> m_valid;
  std::vector<ConfigError> m_errors;
};

/// The most bodies (body_count(): grains + straw nodes) validate() accepts, and who sets it (for
/// the error). validate() lays the straw fill to measure its height, in a time that grows as the
/// straw count times a layer's straws, so the count is checked first: a server passes its own
/// max_bodies here, or one request of 2 million bodies held its main thread for minutes
/// (issue 10, bus fuzzing).
struct BodyLimit {
  std::size_t max_bodies = 2'000'000;
  std::string name = "the experiment's limit";  ///< e.g. "this server's max_bodies"
};

/// Checks the crop set and the settings once: every problem, each naming its field, value and
/// allowed range, including "straw does not fit in the box", the body limit and the engine's
/// time-step limit.
[[nodiscard]] Validation validate(ExperimentConfig config, const BodyLimit& limit = {});

/// The bodies an experiment makes (DESIGN §2.3), over the box footprint A = box_length_x_m ·
/// box_length_y_m: straws = round(straw_area_density · A / (L · ML)), kernels =
/// round(grain_area_density · A / GW); each straw is segments + 1 nodes.
struct BodyCount {
  std::size_t straws = 0;
  std::size_t kernels = 0;
  std::size_t nodes_per_straw = 0;
  [[nodiscard]] std::size_t bodies() const { return straws * nodes_per_straw + kernels; }
};
/// For a config that passed the first checks of validate() (positive sizes and densities).
[[nodiscard]] BodyCount body_count(const ExperimentConfig& config);

/// A number as the errors of validate() write it (the engine's formatter).
using engine::number_text;

/// The shipped examples: "default" (DESIGN §2.3) and "small" (seconds to a minute on one core).
[[nodiscard]] std::optional<ExperimentConfig> preset(std::string_view name);
[[nodiscard]] std::vector<std::string> preset_names();

struct CurvePoint {
  double t_s = 0.0;        ///< since release
  double fraction = 0.0;   ///< S(t)
};

enum class Phase : std::uint8_t { filling, settling, agitating, separating, done };

/// The phase's name at the edges (JobStatus.phase, winnow-run's progress line).
[[nodiscard]] constexpr const char* to_string(Phase phase) {
  switch (phase) {
    case Phase::filling: return "filling";
    case Phase::settling: return "settling";
    case Phase::agitating: return "agitating";
    case Phase::separating: return "separating";
    case Phase::done: return "done";
  }
  return "unknown";
}

struct Progress {
  Phase phase = Phase::filling;
  double fraction_done = 0.0;      ///< of the whole run's simulated time, 0..1
  double simulated_s = 0.0;        ///< total simulated time so far (all phases)
  double separated_fraction = 0.0;
  std::uint64_t steps = 0;
};

class ExperimentObserver {
 public:
  virtual ~ExperimentObserver() = default;
  /// About every sample interval of simulated time.
  virtual void on_progress(const Progress& /*progress*/) {}
  /// New curve points since the last call (increments, in time order).
  virtual void on_samples(std::span<const CurvePoint> /*points*/) {}
  virtual void on_snapshot(const engine::Snapshot& /*snapshot*/) {}
  /// Asked after every unit of the run (a sample interval; a tap chunk while filling): whether
  /// to take a checkpoint now. When true, on_checkpoint follows at once.
  [[nodiscard]] virtual bool checkpoint_due() { return false; }
  /// Whether a run that is stopped (stop token) hands over a checkpoint of where it stopped.
  [[nodiscard]] virtual bool checkpoint_on_stop() const { return false; }
  /// The whole state of the run (see "Checkpoints" below), to be written out (archive/checkpoint.hpp).
  virtual void on_checkpoint(const engine::StateRecord& /*checkpoint*/) {}
};

/// The straw bed as the grain meets it (at release). Masses are the engine's lumped node masses
/// (ML·l on an interior node, half on an end node, l = L / segments), positions in the box frame
/// (bar tops of the grating at z = 0).
struct BedState {
  /// h = z₉₅ + R: z₉₅ the smallest node height with at least 95 % of the straw mass at or below it,
  /// plus the straw radius (the top of the straw there; one layer lying on the grating is 2R).
  /// Above the grating's bar tops; the world height of that level is height_m + box_z_m.
  double height_m = 0.0;
  /// φ = 0.95 · N π R² L / (A h): the straw's envelope volume (tube with its lumen) below the
  /// bed height over the box volume below it, A the footprint, N the straws in the box.
  double solid_fraction = 0.0;
  /// Σ ½ m v² over the straw nodes, v relative to the box [J].
  double kinetic_energy_j = 0.0;
  /// ⟨|cos θ|⟩ over the segments, θ the angle between a segment's axis and the vertical:
  /// 0 for straw lying flat, 1/2 for an isotropic tangle, 1 for straw standing upright.
  double mean_abs_cos_vertical = 0.0;
  double box_z_m = 0.0;  ///< box displacement at that instant (world = box frame + this)
};

/// The bed state of straw nodes (box frame, straw after straw, each with segments + 1 nodes) and
/// their velocities relative to the box.
[[nodiscard]] BedState bed_state(const ExperimentConfig& config, std::span<const engine::Vec3> node_positions,
                                 std::span<const engine::Vec3> node_velocities, double box_z_m);

/// The time step of an experiment and what bounds it (engine::time_step_limits on one straw and
/// the smallest kernel): dt_s = sample_interval_s / ⌈sample_interval_s / wanted⌉, wanted =
/// settings.dt_s or, for 0, limits.dt_s() = min(stable step, shortest contact / min_steps_per_contact).
struct TimeStep {
  double dt_s = 0.0;
  engine::TimeStepLimits limits;
  double shortest_contact_steps = 0.0;  ///< limits.shortest_contact_s / dt_s (≥ min_steps_per_contact when chosen)
};
[[nodiscard]] TimeStep time_step(const ValidExperiment& checked);

struct ExperimentResult {
  std::vector<CurvePoint> curve;       ///< S sampled every sample_interval_s from t = 0
  std::vector<StrawPass> straw_passed;  ///< every straw that passed the grating, in order (straw_pass.hpp)
  StrawPassage straw_passage;           ///< how many passed, end-on and tilted, and the threshold θ*
  double released_grain_mass_kg = 0.0;
  std::size_t grain_count = 0;
  std::size_t straw_count = 0;
  double straw_mass_kg = 0.0;
  bool reached_stop_fraction = false;
  bool cancelled = false;
  std::uint64_t steps = 0;
  double dt_s = 0.0;
  TimeStep time_step;                             ///< dt_s and what bounds it
  double settle_s = 0.0;                          ///< how long the settling took (after the taps, if any)
  bool settle_capped = false;                     ///< settle_s (the cap) reached before the bed was at rest
  double settle_kinetic_energy_per_body_j = 0.0;  ///< at the end of settling
  BedState bed;                                   ///< at release, before the grain is added
};

/// The engine's straw properties of a crop set (radius, wall, unit mass, moduli, damping).
[[nodiscard]] engine::StrawProperties straw_properties(const CropParameters& crop);

/// The box motion of the agitation phase: amplitude_m at frequency_hz, phase 0 at the start of
/// agitation, with the amplitude ramp of agitation_ramp_periods.
[[nodiscard]] engine::OscillationSettings agitation_motion(const ExperimentSettings& settings);

/// The taps of FillMethod::tapped (tap_speed_m_per_s, tap_acceleration_g, a ramp of one period),
/// and how long they last: tap_periods − 1/4 periods, which ends at the bottom of a period
/// (z = −a, ż = 0), where the box is switched off without a velocity step.
[[nodiscard]] engine::OscillationSettings tap_motion();
[[nodiscard]] double tap_duration_s();

/// The experiment's scene before settling: the box (still), the materials and the straw fill laid
/// without overlap, with dt chosen as run_experiment chooses it. For benchmarks and tests. The
/// fill is as laid for every fill_method: run_experiment taps it (FillMethod::tapped).
[[nodiscard]] engine::SimulationConfig initial_scene(const ValidExperiment& checked);

/// The grain layer that run_experiment releases: kernels on a jittered lattice whose lowest layer
/// sits just above `top_z_m` (box frame, the highest straw point), at rest in the world frame, so
/// moving at −box_velocity relative to the box (the engine's bodies live in the box frame).
[[nodiscard]] std::vector<engine::SphereSpec> grain_release(const ExperimentConfig& config, double top_z_m,
                                                            double box_velocity_m_per_s = 0.0);

// Checkpoints. A checkpoint is the whole state of a run as named arrays (engine::StateRecord):
// the engine's (Simulation::state: bodies, contact histories, neighbour lists as built, box
// motion, time), where the phase machine is (the phase, the sample intervals or tap steps done in
// it, the steps done into the next), what it has gathered (the curve, the straw passes, the
// settling, the bed, the snapshots taken), the format version and every field of the
// experiment's config. A run resumed from one gives the result the uninterrupted run gives, bit
// for bit, on any thread count (tests/experiment/checkpoint_test.cpp). The observer sees the
// curve points and snapshots from before the checkpoint again, at the resume.

/// The format of run_experiment's checkpoints (the field "checkpoint.format_version").
inline constexpr std::uint64_t checkpoint_format_version = 1;

/// Where a checkpoint stands, for log lines: the phase it is in, the steps and simulated time.
struct CheckpointSummary {
  Phase phase = Phase::filling;
  std::uint64_t steps = 0;
  double simulated_s = 0.0;
};
/// Checks that `checkpoint` is one of this experiment that this build reads (format version,
/// every config field but settings.threads, the run's own fields); throws engine::InvalidState
/// naming what differs or is damaged. The engine's part is checked when run_experiment restores it.
[[nodiscard]] CheckpointSummary check_checkpoint(const ValidExperiment& checked, const engine::StateRecord& checkpoint);

/// The engine simulation a checkpoint of run_experiment resumes (the scene rebuilt from the
/// config, the kernels released again when it was taken after the release, then its state):
/// for benchmarks and probes of a real bed at any phase (winnow-thread-balance --experiment F --checkpoint C). Throws
/// engine::InvalidState as check_checkpoint does, or for an engine part that does not fit.
[[nodiscard]] engine::Simulation simulation_at_checkpoint(const ValidExperiment& checked,
                                                          const engine::StateRecord& checkpoint);

/// Runs the whole experiment (checked by validate(); `validate(config).value()` throws
/// engine::InvalidConfig when it is not). Returns early with cancelled = true when stop is
/// requested. With `resume_from`, a checkpoint of this experiment (on_checkpoint), it goes on
/// from there; a checkpoint that does not fit throws engine::InvalidState before any step.
ExperimentResult run_experiment(const ValidExperiment& checked, ExperimentObserver& observer,
                                std::stop_token stop = {}, const engine::StateRecord* resume_from = nullptr);

}  // namespace winnow::experiment
