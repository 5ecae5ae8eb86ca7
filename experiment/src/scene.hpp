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
/// Height of the grain layer grain_release lays above the highest straw point.
[[nodiscard]] double grain_layer_height_m(const ExperimentConfig& config);
/// The engine's time-step limits (engine::time_step_limits: dt_safety_factor × the critical step,
/// and the shortest contact / min_steps_per_contact) on a representative scene (one straw, one
/// kernel of the smallest radius); their dt_s() is the largest dt_s the experiment accepts and the
/// one it chooses.
[[nodiscard]] engine::TimeStepLimits time_step_limits(const ExperimentConfig& config);

}  // namespace winnow::experiment::detail
