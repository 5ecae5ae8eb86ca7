// SPDX-License-Identifier: MIT
#include "winnow/engine/box.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace winnow::engine {

Box::Box(const BoxSettings& settings) : m_settings(settings) {
  m_bar_width = settings.grating.bar_width_m;
  m_pitch = settings.grating.aperture_m + settings.grating.bar_width_m;
  m_k_max_x = static_cast<long>(std::floor(settings.length_x_m / m_pitch + 1e-9));
  m_k_max_y = static_cast<long>(std::floor(settings.length_y_m / m_pitch + 1e-9));
  if (!periodic()) {
    m_walls.push_back({Vec3(0, 0, 0), Vec3(1, 0, 0), 0});
    m_walls.push_back({Vec3(settings.length_x_m, 0, 0), Vec3(-1, 0, 0), 1});
    m_walls.push_back({Vec3(0, 0, 0), Vec3(0, 1, 0), 2});
    m_walls.push_back({Vec3(0, settings.length_y_m, 0), Vec3(0, -1, 0), 3});
  }
  if (!settings.grating.enabled) m_walls.push_back({Vec3(0, 0, 0), Vec3(0, 0, 1), 4});
  if (settings.closed_top) m_walls.push_back({Vec3(0, 0, settings.height_m), Vec3(0, 0, -1), 5});
}

double Box::z_m(double t) const {
  const OscillationSettings& o = m_settings.oscillation;
  if (!o.enabled) return 0.0;
  return o.amplitude_m * std::sin(2.0 * std::numbers::pi * o.frequency_hz * (t - m_t0) + o.phase_rad);
}

double Box::velocity_m_per_s(double t) const {
  const OscillationSettings& o = m_settings.oscillation;
  if (!o.enabled) return 0.0;
  const double w = 2.0 * std::numbers::pi * o.frequency_hz;
  return o.amplitude_m * w * std::cos(w * (t - m_t0) + o.phase_rad);
}

double Box::acceleration_m_per_s2(double t) const {
  const OscillationSettings& o = m_settings.oscillation;
  if (!o.enabled) return 0.0;
  const double w = 2.0 * std::numbers::pi * o.frequency_hz;
  return -o.amplitude_m * w * w * std::sin(w * (t - m_t0) + o.phase_rad);
}

void Box::set_oscillation(const OscillationSettings& oscillation, double t_now) {
  m_settings.oscillation = oscillation;
  m_t0 = t_now;
}

void Box::bar_range(int axis, double u, double reach, long& k_lo, long& k_hi) const {
  if (!m_settings.grating.enabled) {
    k_lo = 1;
    k_hi = 0;
    return;
  }
  const double half = 0.5 * m_bar_width + reach;
  k_lo = static_cast<long>(std::ceil((u - half) / m_pitch));
  k_hi = static_cast<long>(std::floor((u + half) / m_pitch));
  if (!periodic()) {
    k_lo = std::max(k_lo, 0L);
    k_hi = std::min(k_hi, axis == 0 ? m_k_max_y : m_k_max_x);
  }
}

}  // namespace winnow::engine
