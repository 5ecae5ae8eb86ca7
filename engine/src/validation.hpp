// SPDX-License-Identifier: MIT
#pragma once
// Checks shared by validate() and Simulation::add_spheres/add_straws (internal to the engine).

#include "winnow/engine/config.hpp"
#include "winnow/engine/contact_law.hpp"

#include <string>
#include <vector>

namespace winnow::engine::detail {

using winnow::engine::number_text;

void validate_sphere(const SimulationConfig& config, const SphereSpec& sphere, const std::string& prefix,
                     std::vector<ConfigError>& errors);
void validate_straw(const SimulationConfig& config, const StrawSpec& straw, const std::string& prefix,
                    std::vector<ConfigError>& errors);

/// Rest length of one segment: the polyline length / segments (0 for fewer than 2 nodes).
[[nodiscard]] double straw_rest_length_m(const StrawSpec& straw);

/// The critical step and what sets it (for the error message).
struct CriticalStep {
  double dt_s = 0.0;
  std::string limited_by;
};
[[nodiscard]] CriticalStep critical_step_of_sphere(const SimulationConfig& config, const SphereSpec& sphere);
/// `law` is the pair table of config.contact (ContactLaw::from_settings), made once by the caller.
[[nodiscard]] CriticalStep critical_step_of_straw(const SimulationConfig& config, const ContactLaw& law,
                                                 const StrawSpec& straw);

/// The dt check against a critical step (adds an error to `errors` when dt is too large).
void check_time_step(const SimulationConfig& config, const CriticalStep& critical, std::vector<ConfigError>& errors);

}  // namespace winnow::engine::detail
