// SPDX-License-Identifier: MIT
#pragma once
// The three fixed workloads of winnow-bench (issue 2, "A benchmark"):
//   (a) spheres only, exactly the anchor workload of ../shared/bench (LIGGGHTS/Yade): a closed box
//       0.15 m high, shaken z(t) = 0.015 sin(2π·5 t), Hertz–Mindlin E = 1e8 Pa, ν = 0.3, e = 0.5,
//       μ = 0.5, ρ = 1300 kg/m³, dt = 1e-5 s, skin 0.4 mm, from the anchor's starting state;
//       larger sizes tile the 20 000-sphere state in x and y (each tile 0.2 m, box grows with it);
//   (b) straw only: the default experiment's straw fill (8 segments, 1.5 kg/m²) over several box
//       footprints, settled with the box still, then shaken; whole periods timed;
//   (c) the mixture: the bed of (b) plus the released grain layer, one period timed right after
//       the release (the grain falls into the bed during it).

#include "measure.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace winnow::bench {

/// How the anchor's velocities (world frame) enter the engine's SphereSpec.
enum class VelocityFrame : std::uint8_t {
  world,  ///< SphereSpec::velocity is the world-frame velocity
  box,    ///< SphereSpec::velocity is relative to the moving box (subtract ż_box(0))
};

struct SphereBoxCase {
  std::string inputs_dir;       ///< folder with state_5000.txt, state_20000.txt
  std::uint64_t spheres = 5000; ///< 5000, 20000 or 20000 · tiles (40000 = 2×1, 80000 = 2×2, ...)
  int threads = 1;
  std::uint64_t warm_steps = 100;
  std::uint64_t timed_steps = 20000;  ///< one period of 5 Hz at dt = 1e-5
  std::uint64_t sample_every = 1000;  ///< like the LIGGGHTS thermo output
  std::string trace_csv;              ///< where the (t_s, mean_z_m) trace is written ("" = nowhere)
  VelocityFrame velocity_frame = VelocityFrame::box;
};

/// Workload (a). Returns one result.
[[nodiscard]] std::vector<CaseResult> run_sphere_box(const SphereBoxCase& c);

struct StrawBedCase {
  double box_m = 0.30;                ///< square footprint of the grating box
  int threads = 1;
  double settle_s = 0.25;             ///< box still, straw falls onto the grating (not timed)
  std::uint64_t warm_steps = 100;     ///< shaking, not timed
  double periods = 1.0;               ///< timed, shaking; steps = round(periods / (f dt))
  std::uint64_t timed_steps_override = 0;  ///< > 0: time this many steps instead (quick mode)
  bool mixture = true;                ///< after (b), release the grain and time (c)
  std::uint64_t sample_every = 1000;
};

/// Workloads (b) and, with mixture, (c), in one process on the same bed. Returns one or two results.
[[nodiscard]] std::vector<CaseResult> run_straw_bed(const StrawBedCase& c);

}  // namespace winnow::bench
