// SPDX-License-Identifier: MIT
#pragma once
// Straw that passes the grating: where, when and how it went through (DESIGN §2.3 step 4).
//
// A straw counts as passed, and leaves the engine, in the step in which its last node goes below
// the grating's bar tops (engine::PassedBody: every node below −pass_depth, 0 in the experiment);
// its record is the straw as it was then, in the box frame (bar tops at z = 0). Its top end is
// then still in the opening it came through, so its orientation is that of its passage.
//
// End-on or tilted. A straight straw (a cylinder of radius R with rounded ends) tilted by θ from
// the vertical crosses the slab of bars, w deep (square bars of width w, top at 0, bottom at −w),
// through one square opening of side a. Leaning in the plane of one set of bars, its horizontal
// section at any height is an ellipse of semi-axes R/cos θ along the lean and R across, and its
// centre moves w tan θ over the slab's depth, so inside the slab it covers
//     2R / cos θ + w tan θ   along the lean,   2R across,
// which fits the opening iff 2R/cos θ + w tan θ ≤ a, i.e. a cos θ − w sin θ ≥ 2R, i.e.
//     θ ≤ θ* = arccos(2R / √(a² + w²)) − arctan(w / a).
// (The upper part of the straw reaches over the bars but above their tops, where nothing stops it.)
// Leaning towards the opening's diagonal the footprint spans w tan θ/√2 + R√2 √(1 + 1/cos²θ)
// along x and along y, which allows more tilt, and a bent straw more still. So a straight straw
// within θ* of the vertical passes one opening whichever way it leans: that is "end-on". A straw
// tilted more than θ* passed leaning towards a diagonal, bent, or turned on its way: "tilted".
// Defaults (a = 12 mm, w = 3 mm, R = 2 mm): θ* = 57.1° (diagonal limit 65.4°); the small preset
// has the same grating and straw radius.
//
// Round bars (settings.bar_shape "round": rods of diameter w, crests at 0, axes at −w/2, a clear
// a between neighbours). Leaning in the plane across one set of rods, the straw's axis passes
// the rods' axes, (a + w)/2 either side of the opening's middle, at (a + w)/2 · cos θ when it
// runs through that middle (the inner common tangent of the two rods grown by R, the steepest
// line between them, does), which must be at least w/2 + R:
//     θ ≤ θ* = arccos((w + 2R) / (a + w)).
// Leaning towards the diagonal each set of rods sees a smaller tilt, so again the bound holds
// whichever way it leans. Defaults' grating with round rods: θ* = 62.2°.

#include "winnow/engine/config.hpp"
#include "winnow/engine/observer.hpp"

#include <cstddef>
#include <span>

namespace winnow::experiment {

struct StrawPass {
  double t_s = 0.0;        ///< since release (negative: during settling/agitation)
  double mass_kg = 0.0;
  /// Centre of mass (box frame: bar tops at z = 0; with periodic sides x, y are not wrapped) [m].
  engine::Vec3 position_m = engine::Vec3::Zero();
  engine::Vec3 axis = engine::Vec3::UnitZ();  ///< unit end-to-end direction, pointing up (z ≥ 0)
  double tilt_rad = 0.0;      ///< angle between the end-to-end vector and the vertical, in [0, π/2]
  double max_bend_rad = 0.0;  ///< the largest angle between neighbouring segments (0 straight)
  bool end_on = false;        ///< tilt_rad ≤ θ* of the grating (end_on_max_tilt_rad)
};

/// θ* [rad]: the largest tilt from the vertical at which a straight straw of radius
/// straw_radius_m passes a square opening aperture_m between bars bar_width_m wide (square bars
/// as deep; round ones of that diameter), whichever way it leans (header comment). 0 when
/// 2R ≥ a (no straight straw fits).
[[nodiscard]] double end_on_max_tilt_rad(double aperture_m, double bar_width_m, double straw_radius_m,
                                         engine::BarShape bar_shape = engine::BarShape::square);

/// The record of a straw the engine reported as passed (body.kind == straw), its time taken
/// from release_time_s, classified against end_on_max_tilt_rad.
[[nodiscard]] StrawPass straw_pass(const engine::PassedBody& body, double release_time_s, double end_on_max_tilt_rad);

/// How many straws passed, and how.
struct StrawPassage {
  std::size_t passed = 0;
  std::size_t end_on = 0;
  std::size_t tilted = 0;
  double end_on_max_tilt_rad = 0.0;  ///< θ*, the threshold that split them
};
[[nodiscard]] StrawPassage straw_passage(std::span<const StrawPass> passes, double end_on_max_tilt_rad);

}  // namespace winnow::experiment
