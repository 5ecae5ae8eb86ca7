// SPDX-License-Identifier: MIT
#pragma once
// The experiment's scene as scene.cpp (which builds it), experiment.cpp (which runs it) and
// validation.cpp (which checks that it fits and is stable) see it. Internal to winnow::experiment.

#include "winnow/experiment/experiment.hpp"

#include <random>

namespace winnow::experiment::detail {

[[nodiscard]] double footprint_m2(const ExperimentSettings& s);
/// One straw: L · ML.
[[nodiscard]] double straw_mass_kg(const CropParameters& c);
/// The kernel radius range of the spread (normal: truncated at ±3σ).
[[nodiscard]] double max_grain_radius_m(const CropParameters& c);
[[nodiscard]] double min_grain_radius_m(const CropParameters& c);
/// One kernel radius as the experiment draws it (DESIGN §2.1): GR, or the spread about it, a
/// normal one truncated at ±3σ; the calibration tests draw theirs with it too.
[[nodiscard]] double grain_radius_sample(const CropParameters& c, std::mt19937_64& rng);
/// The contact settings of kernels among themselves and on steel (the calibration tests' scenes:
/// no straw), from the crop set's moduli, frictions, restitutions and rolling friction.
[[nodiscard]] engine::ContactSettings kernel_contact(const CropParameters& crop, engine::NormalModel normal_model);
/// Height of the straw fill as initial_scene lays it (its highest point, node + R), before it is
/// settled or tapped (FillMethod): the fill itself is laid (tens of milliseconds for the
/// presets), nothing is estimated.
[[nodiscard]] double fill_height_m(const ExperimentConfig& config);
/// The square lattice the grain layer is laid on (one kernel per site and level): its pitch
/// (2.3 r_max) and its sites across the box. Saturated, so that a kernel of 5e-324 m still gives a
/// count (validation refuses more than max_grain_lattice_sites).
struct GrainLattice {
  double pitch_m = 0.0;
  std::size_t nx = 1, ny = 1;
  [[nodiscard]] double sites() const { return static_cast<double>(nx) * static_cast<double>(ny); }
};
[[nodiscard]] GrainLattice grain_lattice(const ExperimentConfig& config);
/// The most sites a level of the grain layer may have: laying it holds and shuffles every site
/// (8 bytes each), whatever the kernel count. 10⁷ sites (80 MB) is a kernel of r_max ≥ 0.14 mm in
/// a 1 m × 1 m box, 0.04 mm in the default 0.3 m box, 0.014 mm in the small preset's 0.1 m box:
/// smaller than any cereal, seed or grain the model is for (wheat's r is 1.7–2 mm), and far below
/// the 2·10⁹ sites (15 GB) of a 1 µm kernel, which stopped a server (test bus_fuzz, seed 1).
inline constexpr double max_grain_lattice_sites = 1e7;
/// Height of the grain layer grain_release lays above the highest straw point.
[[nodiscard]] double grain_layer_height_m(const ExperimentConfig& config);
/// The engine's time-step limits (engine::time_step_limits: dt_safety_factor × the critical step,
/// and the shortest contact / min_steps_per_contact) on a representative scene (one straw, one
/// kernel of the smallest radius); their dt_s() is the largest dt_s the experiment accepts and the
/// one it chooses.
[[nodiscard]] engine::TimeStepLimits time_step_limits(const ExperimentConfig& config);

}  // namespace winnow::experiment::detail
