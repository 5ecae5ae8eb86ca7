// SPDX-License-Identifier: MIT
#include "winnow/engine/box.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace winnow::engine {

std::string periodic_side_mismatch(double length_m, double pitch_m) {
  // Otherwise the bar lattice (bars at k·p for every k) disagrees with its own image at the seam:
  // a kernel just inside x = L sees no bar where its image just past x = 0 overlaps one (a kick),
  // straw that has drifted across the seam sees bars shifted by L mod p, and the seam row of
  // apertures is narrower than the others.
  const double pitches = length_m / pitch_m;
  const double whole = std::max(1.0, std::round(pitches));
  if (std::abs(pitches - whole) <= 1e-9 * whole) return {};  // 1e-9: rounding of L/p for L = n p
  const double below = std::max(1.0, std::floor(pitches)) * pitch_m;
  return "a whole number of grating pitches with periodic sides, so that the grating repeats with the box "
         "(pitch = aperture + bar width = " +
         number_text(pitch_m) + " m; e.g. " + number_text(below) + " or " + number_text(below + pitch_m) + " m)";
}

Box::Box(const BoxSettings& settings) : m_settings(settings) {
  m_bar_width = settings.grating.bar_width_m;
  m_round_bars = settings.grating.bar_shape == BarShape::round;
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

namespace {

// The ramp r(τ) of config.hpp and its first two derivatives.
struct Ramp {
  double r = 1.0, dr = 0.0, ddr = 0.0;
};
Ramp ramp(const OscillationSettings& o, double tau) {
  if (!(o.ramp_periods > 0.0) || !(o.frequency_hz > 0.0)) return {};
  const double duration = o.ramp_periods / o.frequency_hz;
  if (tau >= duration) return {};
  if (tau <= 0.0) return {0.0, 0.0, 0.0};
  const double k = std::numbers::pi / duration;
  return {0.5 * (1.0 - std::cos(k * tau)), 0.5 * k * std::sin(k * tau), 0.5 * k * k * std::cos(k * tau)};
}

}  // namespace

double Box::z_m(double t) const {
  const OscillationSettings& o = m_settings.oscillation;
  if (!o.enabled) return 0.0;
  const double w = 2.0 * std::numbers::pi * o.frequency_hz;
  return o.amplitude_m * ramp(o, t - m_t0).r * std::sin(w * (t - m_t0) + o.phase_rad);
}

double Box::velocity_m_per_s(double t) const {
  const OscillationSettings& o = m_settings.oscillation;
  if (!o.enabled) return 0.0;
  const double w = 2.0 * std::numbers::pi * o.frequency_hz;
  const double phase = w * (t - m_t0) + o.phase_rad;
  const Ramp r = ramp(o, t - m_t0);
  return o.amplitude_m * (r.dr * std::sin(phase) + r.r * w * std::cos(phase));
}

double Box::acceleration_m_per_s2(double t) const {
  const OscillationSettings& o = m_settings.oscillation;
  if (!o.enabled) return 0.0;
  const double w = 2.0 * std::numbers::pi * o.frequency_hz;
  const double phase = w * (t - m_t0) + o.phase_rad;
  const Ramp r = ramp(o, t - m_t0);
  return o.amplitude_m * (r.ddr * std::sin(phase) + 2.0 * r.dr * w * std::cos(phase) - r.r * w * w * std::sin(phase));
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
