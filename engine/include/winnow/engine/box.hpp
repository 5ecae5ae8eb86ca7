// SPDX-License-Identifier: MIT
#pragma once
// The box in its own frame: footprint [0, Lx] × [0, Ly], the grating's bar tops at z = 0, a lid
// at z = height when closed. The engine integrates in this frame; the box's vertical motion
// z(t) = A r(t − t0) sin(2π f (t − t0) + φ) (r the amplitude ramp, OscillationSettings) enters as
// the inertial force −m z''(t) on every body (a translating frame needs nothing else), and world
// positions are box positions + z(t).
//
// Grating: bars of square cross-section w (top at z = 0, bottom at −w), or round of diameter w
// (GratingSettings::bar_shape; crest at z = 0, axis at −w/2), running along x at
// y = k·p and along y at x = k·p, pitch p = aperture + w, for integer k with the centre line
// inside [0, L] (with walls) or for every k (periodic: the lattice repeats with the box, so
// validate() requires L to be a whole number n of pitches, and bar k and bar k + n are one bar
// with one key, bar_key()). The apertures are the p − w squares between them.
// The bars near a body are found by index arithmetic: k from floor((u − reach)/p) to
// ceil((u + reach)/p), O(1) per body. Where an x-bar and a y-bar cross, both can report the same
// top-face contact; the caller (obstacles.cpp) drops a contact whose point lies over the crossing
// bar when that bar reports one with the same normal, so a body on a crossing is pushed once,
// while a body resting on several bars away from their crossings keeps every support.

#include "winnow/engine/config.hpp"
#include "winnow/engine/contact_geometry.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace winnow::engine {

/// Identifies a wall or bar in a body's contact slots (stable over time).
/// 0..5: walls x=0, x=Lx, y=0, y=Ly, floor (grating disabled), lid; bars: 16 + 2·(k + 2^20) + axis.
/// (A straw segment's end contacts with a wall or bar set bit 31 (far end) or, on a bar, bit 30
/// (near end) of the obstacle's key, obstacles.hpp.)
using ObstacleKey = std::uint32_t;
inline constexpr ObstacleKey no_obstacle = 0xffffffffu;

/// With periodic sides each side must hold a whole number of bar pitches (pitch_m = aperture +
/// bar width) for the grating to repeat with the box. Empty when `length_m` does; otherwise what
/// is expected, with the nearest allowed lengths, for a ConfigError's `expected`.
[[nodiscard]] std::string periodic_side_mismatch(double length_m, double pitch_m);

class Box {
 public:
  Box() = default;
  explicit Box(const BoxSettings& settings);

  [[nodiscard]] const BoxSettings& settings() const { return m_settings; }
  [[nodiscard]] bool periodic() const { return m_settings.lateral == LateralBoundary::periodic; }
  [[nodiscard]] double pitch_m() const { return m_pitch; }

  /// Box displacement, velocity and acceleration at time t.
  [[nodiscard]] double z_m(double t) const;
  [[nodiscard]] double velocity_m_per_s(double t) const;
  [[nodiscard]] double acceleration_m_per_s2(double t) const;
  /// Restarts the motion at time t_now (phase relative to t_now).
  void set_oscillation(const OscillationSettings& oscillation, double t_now);
  /// The time the current motion started at (t0 above; a checkpoint keeps it).
  [[nodiscard]] double oscillation_start_s() const { return m_t0; }

  /// Range of indices k of the bars running along `axis` (0: x, 1: y) whose section may lie within
  /// `reach` of the across coordinate u (y for axis 0, x for axis 1). Empty (k_lo > k_hi) when
  /// the grating is off.
  void bar_range(int axis, double u, double reach, long& k_lo, long& k_hi) const;
  [[nodiscard]] Bar bar(int axis, long k) const {
    return Bar{axis, static_cast<double>(k) * m_pitch, 0.0, m_bar_width, m_round_bars};
  }
  /// The key of bar k along `axis`. With periodic sides bar k and bar k + n (n pitches per side)
  /// are one bar, so a kernel that crosses the seam while touching it keeps its contact history.
  [[nodiscard]] ObstacleKey bar_key(int axis, long k) const {
    if (periodic()) {
      const long n = axis == 0 ? m_k_max_y : m_k_max_x;
      if (n > 0) k = ((k % n) + n) % n;
    }
    return 16u + 2u * static_cast<std::uint32_t>(k + (1L << 20)) + static_cast<std::uint32_t>(axis);
  }
  /// The plane walls that exist: normal pointing into the box, a point on it, its key.
  struct Wall {
    Vec3 point;
    Vec3 normal;
    ObstacleKey key;
  };
  [[nodiscard]] const std::vector<Wall>& walls() const { return m_walls; }

 private:
  BoxSettings m_settings{};
  double m_pitch = 0.015;
  double m_bar_width = 0.003;
  bool m_round_bars = false;
  long m_k_max_x = 0;  ///< last bar index across x (bars along y at x = k p)
  long m_k_max_y = 0;
  double m_t0 = 0.0;
  std::vector<Wall> m_walls;
};

}  // namespace winnow::engine
