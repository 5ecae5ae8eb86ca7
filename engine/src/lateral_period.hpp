// SPDX-License-Identifier: MIT
#pragma once
// The lateral boundary's geometry, written once: with periodic sides (BoxSettings::lateral) the
// box repeats along x and y with periods L_x, L_y; with walls every shift below is zero.

#include "winnow/engine/config.hpp"

#include <cmath>

namespace winnow::engine {

struct LateralPeriod {
  bool periodic = false;
  double length_x_m = 0.0;
  double length_y_m = 0.0;

  /// The shortest image of a separation d: d − L·round(d/L) along x and y.
  [[nodiscard]] Vec3 minimum_image(Vec3 d) const {
    if (periodic) {
      d.x() -= length_x_m * std::nearbyint(d.x() / length_x_m);
      d.y() -= length_y_m * std::nearbyint(d.y() / length_y_m);
    }
    return d;
  }
  /// The shift s = minimum_image(d) − d of a separation d = a − b: b − s is the image of b
  /// nearest to a (zero without periodic sides).
  [[nodiscard]] Vec3 image_shift(const Vec3& d) const { return minimum_image(d) - d; }
  /// Maps a position into the periodic cell [0, L_x) × [0, L_y) (call only when periodic).
  void wrap(Vec3& x) const {
    x.x() -= length_x_m * std::floor(x.x() / length_x_m);
    x.y() -= length_y_m * std::floor(x.y() / length_y_m);
  }
};

}  // namespace winnow::engine
