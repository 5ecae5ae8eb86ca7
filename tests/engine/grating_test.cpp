// SPDX-License-Identifier: MIT
// The grating: a sphere smaller than the aperture falls through and is reported; a larger one
// rests on the bars. Straw that falls through is reported too. Round bars (a grate of rods):
// their contacts against the circle's geometry, and what a round crest does that a flat top does
// not. Plus the box's motion.
#include "scenes.hpp"
#include "winnow/engine/contact_geometry.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace winnow::engine {
namespace {

struct Recorder : Observer {
  std::vector<PassedBody> passed;
  void on_passed(const PassedBody& b) override { passed.push_back(b); }
};

SimulationConfig grating_box() {
  SimulationConfig c = test::empty_box(0.1);
  c.box.grating.enabled = true;
  c.gravity_m_per_s2 = Vec3(0, 0, -9.81);
  c.integration.dt_s = 5e-6;
  test::set_all_pairs(c, 0.5, 0.5);
  return c;
}

TEST(Grating, SphereSmallerThanApertureFallsThrough) {
  SimulationConfig c = grating_box();
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  // Slightly off the aperture's centre, so it brushes a bar on the way.
  const double r = 0.45 * c.box.grating.aperture_m;
  c.spheres = {test::sphere({2.5 * pitch + 0.0003, 3.5 * pitch, 0.02}, Vec3::Zero(), r, 1e-4)};
  Simulation sim(c);
  Recorder rec;
  for (int s = 0; s < 40000 && sim.sphere_count() > 0; ++s) sim.step(c.integration.dt_s, &rec);
  ASSERT_EQ(rec.passed.size(), 1u);
  EXPECT_EQ(rec.passed[0].kind, BodyKind::sphere);
  EXPECT_EQ(rec.passed[0].id, 0u);
  EXPECT_DOUBLE_EQ(rec.passed[0].mass_kg, 1e-4);
  // Free fall from 20 mm to −r: t = √(2 (0.02 + r)/g), give or take the brush with the bar.
  EXPECT_NEAR(rec.passed[0].time_s, std::sqrt(2 * (0.02 + r) / 9.81), 0.01);
  EXPECT_EQ(sim.sphere_count(), 0u);
}

// A ball 1.16 apertures across dropped over an aperture, after 0.5 s: it must lie still, on the
// bars, at `z_rest` (its weight's contact overlap is microns: 2 % of that height).
void expect_ball_rests_over_an_aperture(BarShape shape, double z_rest) {
  SimulationConfig c = grating_box();
  c.box.grating.bar_shape = shape;
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  c.spheres = {test::sphere({2.5 * pitch, 3.5 * pitch, 0.02}, Vec3::Zero(), 0.58 * c.box.grating.aperture_m, 1e-4)};
  Simulation sim(c);
  Recorder rec;
  for (int s = 0; s < 100000; ++s) sim.step(c.integration.dt_s, &rec);
  EXPECT_TRUE(rec.passed.empty());
  ASSERT_EQ(sim.sphere_count(), 1u);
  EXPECT_NEAR(sim.sphere_positions()[0].z(), z_rest, 0.02 * z_rest);
  EXPECT_LT(sim.sphere_velocities()[0].norm(), 1e-3);
}

TEST(Grating, SphereLargerThanApertureRestsOnTheBars) {
  // On the four bar edges at x, y = ±a/2 from its centre: z = √(r² − (a/2)²).
  const GratingSettings g;
  const double r = 0.58 * g.aperture_m;
  expect_ball_rests_over_an_aperture(BarShape::square, std::sqrt(r * r - 0.25 * g.aperture_m * g.aperture_m));
}

TEST(Grating, StrawAlongAnApertureFallsThroughAndIsReported) {
  SimulationConfig c = grating_box();
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  // A short straw vertical above the middle of an aperture.
  c.straws.push_back(test::straight_straw({2.5 * pitch, 2.5 * pitch, 0.01}, Vec3(0, 0, 1), 0.02, 2));
  c.integration.dt_s = 0.9 * 0.5 * critical_time_step_s(c);
  Simulation sim(c);
  Recorder rec;
  for (int s = 0; s < 400000 && sim.straw_count() > 0; ++s) sim.step(sim.dt_s(), &rec);
  ASSERT_EQ(rec.passed.size(), 1u);
  EXPECT_EQ(rec.passed[0].kind, BodyKind::straw);
  EXPECT_NEAR(rec.passed[0].mass_kg, 0.02 * StrawProperties{}.unit_mass_kg_per_m, 1e-12);
}

// A straw dropped across the bars along y comes to rest on them: its node heights ≈ R above
// z = 0, the square bars' tops or the rods' crests (sagging over a 15 mm span is tiny).
void expect_lying_straw_rests_on_the_bars(BarShape shape) {
  SimulationConfig c = grating_box();
  c.box.grating.bar_shape = shape;
  c.straws.push_back(test::straight_straw({0.02, 0.0337, 0.01}, Vec3(1, 0, 0), 0.06, 4));
  c.integration.dt_s = 0.9 * 0.5 * critical_time_step_s(c);
  Simulation sim(c);
  Recorder rec;
  while (sim.time_s() < 0.3) sim.step(sim.dt_s(), &rec);
  EXPECT_TRUE(rec.passed.empty());
  for (const Vec3& x : sim.straw_node_positions()) EXPECT_NEAR(x.z(), 0.002, 2e-4);
}

TEST(Grating, LyingStrawRestsOnTheBars) { expect_lying_straw_rests_on_the_bars(BarShape::square); }

// ---------------------------------------------------------------- round bars

TEST(RoundBars, ABallTouchesTheCircle) {
  // A round bar along y at x = 0.045 (diameter 3 mm, crest at z = 0, axis at z = −1.5 mm) and a
  // 2 mm ball at angle φ from the crest, `gap` from the surface: the overlap is −gap and the
  // normal radial, at every angle (a square bar's top would give the normal +z over its width).
  const double w = 0.003, r = 0.002;
  const Bar bar{1, 0.045, 0.0, w, true};
  const Vec3 axis(0.045, 0.03, -0.5 * w);
  for (double phi : {0.0, 0.3, -0.7, 1.2, 1.5707963, 2.5, -3.0}) {
    const Vec3 n(std::sin(phi), 0.0, std::cos(phi));
    for (double gap : {-2e-4, -1e-6, 1e-6}) {
      const auto g = sphere_bar_contact(axis + (0.5 * w + r + gap) * n, r, bar);
      if (gap > 0.0) {
        EXPECT_FALSE(g.has_value()) << phi;
        continue;
      }
      ASSERT_TRUE(g.has_value()) << phi;
      EXPECT_NEAR(g->overlap, -gap, 1e-15) << phi;
      EXPECT_LT((g->normal - n).norm(), 1e-12) << phi;
    }
  }
}

TEST(RoundBars, ASegmentIsPushedAsACapsuleOnTheRod) {
  // 2 000 random segments (18.75 mm, the default straw's, R = 2 mm) near a round bar along x:
  // the deepest overlap the contacts carry, F(δ_max) = F(δ_c) + F(max δ_end) (contact_geometry.hpp,
  // p = 3/2), against R + w/2 − the distance from the segment to the rod's axis, computed as
  // that of two capsules (segment_closest_points, with the axis a 1 m segment); each end's
  // contact against its own distance from the axis. Rounding only: 1e-12 m.
  const double w = 0.003, R = 0.002, l = 0.01875, p = 1.5;
  const Bar bar{0, 0.03, 0.0, w, true};
  const Vec3 a0(-0.5, 0.03, -0.5 * w), a1(0.5, 0.03, -0.5 * w);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int crossing = 0, ends = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 mid(0.01 * u(rng), 0.03 + 0.006 * u(rng), 0.001 + 0.002 * u(rng));
    const Vec3 d = Vec3(u(rng), u(rng), 0.5 * u(rng)).normalized();
    const Vec3 p0 = mid - 0.5 * l * d, p1 = mid + 0.5 * l * d;
    const SegmentClosestPoints cp = segment_closest_points(p0, p1 - p0, a0, a1 - a0);
    const double dist = (p0 + cp.s * (p1 - p0) - a0 - cp.t * (a1 - a0)).norm();
    if (dist < 0.5 * w) continue;  // the axis inside the rod: not a contact the bed makes
    const double expected = R + 0.5 * w - dist;
    const SegmentBarContacts c = segment_bar_contacts(p0, p1, R, bar, p);
    double deepest_end = 0.0;
    for (int e = 0; e < 2; ++e) {
      const Vec3& x = e == 0 ? p0 : p1;
      const double end_overlap = R + 0.5 * w - std::hypot(x.y() - 0.03, x.z() + 0.5 * w);
      if (end_overlap > 1e-12) {
        ASSERT_TRUE(c.end[e].has_value()) << k;
        EXPECT_NEAR(c.end[e]->overlap, end_overlap, 1e-12) << k;
        deepest_end = std::max(deepest_end, c.end[e]->overlap);
        ++ends;
      } else if (end_overlap < -1e-12) {
        EXPECT_FALSE(c.end[e].has_value()) << k;
      }
    }
    const double carried = c.crossing ? std::pow(std::pow(c.crossing->overlap, p) + std::pow(deepest_end, p), 1.0 / p)
                                      : deepest_end;
    if (expected > 1e-12) {
      EXPECT_NEAR(carried, expected, 1e-12) << k;
      if (c.crossing) {
        ++crossing;
        // The normal: from the axis out through the segment's closest point.
        const Vec3 q = p0 + cp.s * (p1 - p0) - (a0 + cp.t * (a1 - a0));
        EXPECT_LT((c.crossing->normal - q.normalized()).norm(), 1e-9) << k;
      }
    } else if (expected < -1e-12) {
      EXPECT_FALSE(c.crossing.has_value()) << k;
      EXPECT_EQ(carried, 0.0) << k;
    }
  }
  EXPECT_GT(crossing, 200);  // the draw did reach both kinds of contact
  EXPECT_GT(ends, 100);
}

TEST(RoundBars, ABallOverAnApertureRestsOnTheFourRods) {
  // On the four rods' curved sides: its centre r + w/2 from each axis, p/2 away across and w/2
  // below the crest, z = √((r + w/2)² − (p/2)²) − w/2.
  const GratingSettings g;
  const double r = 0.58 * g.aperture_m, w = g.bar_width_m, pitch = g.aperture_m + w;
  expect_ball_rests_over_an_aperture(BarShape::round,
                                     std::sqrt((r + 0.5 * w) * (r + 0.5 * w) - 0.25 * pitch * pitch) - 0.5 * w);
}

// A kernel (r = 2 mm) set down at rest on the bar along y at x = 3 p, 0.1 mm off its middle,
// half-way between two x-bars; where it is after 0.3 s (or that it passed).
struct OnTheBar {
  bool passed = false;
  Vec3 x = Vec3::Zero();
  double speed = 0.0;
};
OnTheBar kernel_set_on_a_bar(BarShape shape) {
  SimulationConfig c = grating_box();
  c.box.grating.bar_shape = shape;
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  const double r = 0.002;
  c.spheres = {test::sphere({3.0 * pitch + 1e-4, 3.5 * pitch, r}, Vec3::Zero(), r, 4.5e-5)};
  Simulation sim(c);
  Recorder rec;
  while (sim.time_s() < 0.3 && sim.sphere_count() > 0) sim.step(c.integration.dt_s, &rec);
  OnTheBar out;
  out.passed = !rec.passed.empty();
  if (sim.sphere_count() > 0) {
    out.x = sim.sphere_positions()[0];
    out.speed = sim.sphere_velocities()[0].norm();
  }
  return out;
}

TEST(RoundBars, AKernelOffTheCrestRollsOffWhereASquareBarHoldsIt) {
  // The cross-check's finding (bench/crosscheck/README.md, "Bar tops decide it"): kernels come to
  // rest on flat bar tops and stay there, while round bars shed them. On the crest of a rod the
  // kernel sits at an unstable equilibrium (its centre 3.5 mm from the axis: 0.1 mm grows as
  // e^{λt}, λ = √(5 g / (7 · 3.5 mm)) = 45 /s rolling, so it is off in about 0.1 s) and falls
  // into the 12 mm aperture beside it; on a 3 mm flat top the same kernel rests where it was put.
  const OnTheBar round = kernel_set_on_a_bar(BarShape::round);
  EXPECT_TRUE(round.passed);
  const OnTheBar square = kernel_set_on_a_bar(BarShape::square);
  const double pitch = GratingSettings{}.aperture_m + GratingSettings{}.bar_width_m;
  EXPECT_FALSE(square.passed);
  EXPECT_NEAR(square.x.x(), 3.0 * pitch + 1e-4, 1e-5);  // 10 µm: the settling of the contact
  EXPECT_NEAR(square.x.z(), 0.002, 1e-5);
  EXPECT_LT(square.speed, 1e-3);
}

TEST(RoundBars, LyingStrawRestsOnTheRods) { expect_lying_straw_rests_on_the_bars(BarShape::round); }

// A periodic box of 12 pitches (0.18 m): bar 12 at x = L is bar 0 at x = 0.
SimulationConfig periodic_grating_box() {
  SimulationConfig c = grating_box();
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  c.box.lateral = LateralBoundary::periodic;
  c.box.length_x_m = c.box.length_y_m = 12 * pitch;
  return c;
}

TEST(Grating, PeriodicSeamBarPushesLikeEveryOtherBar) {
  // A kernel on the top face of the bar at the seam x = L ≡ 0, just inside x = L or just past
  // x = 0, is pushed up exactly as on an interior bar (the grating repeats with the box). Before
  // issue 9 required L = n·p, a 0.17 m box (11.33 pitches) had no bar at x = L: the kernel at
  // L − δ fell, and crossing to δ it met bar 0 at full overlap.
  SimulationConfig c = periodic_grating_box();
  c.gravity_m_per_s2 = Vec3::Zero();
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  const double L = c.box.length_x_m;
  const double r = 0.002, overlap = 1e-5, delta = 0.0005;  // δ < half the 3 mm bar: over its top face
  auto push_after_one_step = [&](double x) {
    SimulationConfig one = c;
    one.spheres = {test::sphere({x, 2.5 * pitch, r - overlap}, Vec3::Zero(), r)};
    Simulation sim(one);
    sim.step(one.integration.dt_s);
    return sim.sphere_velocities()[0].z();
  };
  const double interior = push_after_one_step(6 * pitch - delta);
  ASSERT_GT(interior, 0.0);
  // The same contact at other places of the lattice: positions differ by whole pitches, so the
  // overlap agrees to rounding of x (1e-17 m against a 1e-5 m overlap).
  for (double x : {L - delta, delta, 6 * pitch + delta}) EXPECT_NEAR(push_after_one_step(x), interior, 1e-9 * interior) << x;
}

TEST(Grating, KernelRollingAcrossThePeriodicSeamKeepsItsContactHistory) {
  // A kernel rolls in +x over the top of the y-bar at the seam (it wraps from x = L to 0 while
  // touching it), pushed along by a tilted gravity (1 m/s² along x, μ = 0.5: it slides first,
  // then rolls after 2 v0 / (7 μ g) = 6 ms), and again over an interior bar. The two runs are one
  // motion translated by 6 pitches, so their velocities agree step by step. A rolling kernel's
  // tangential spring holds the static force (2/7) m g_x; if the seam bar's two indices (12 and
  // 0) were two contacts, that spring would restart at the wrap. (A sliding kernel would not
  // show it: its spring refills to μN within one step.)
  SimulationConfig c = periodic_grating_box();
  c.gravity_m_per_s2 = Vec3(1.0, 0.0, -9.81);
  const double pitch = c.box.grating.aperture_m + c.box.grating.bar_width_m;
  const double L = c.box.length_x_m;
  const double r = 0.002, v0 = 0.1;
  auto run = [&](double x0) {
    SimulationConfig one = c;
    one.spheres = {test::sphere({x0, 2.5 * pitch, r}, Vec3(v0, 0, 0), r)};
    Simulation sim(one);
    std::vector<Vec3> v;
    bool wrapped = false;
    for (int s = 0; s < 4000; ++s) {  // 20 ms: about 1.9 mm, from 1 mm before the bar's centre line to 0.9 mm past it
      sim.step(one.integration.dt_s);
      v.push_back(sim.sphere_velocities()[0]);
      wrapped = wrapped || sim.sphere_positions()[0].x() < 0.5 * L;
    }
    return std::pair{v, wrapped};
  };
  const auto [seam, wrapped] = run(L - 0.001);
  const auto [interior, unused] = run(6 * pitch - 0.001);
  ASSERT_TRUE(wrapped) << "the kernel never crossed the seam";
  // Friction acted: frictionless, v_x would be v0 + g_x t = 0.12 m/s.
  ASSERT_LT(interior.back().x(), v0 + 1.0 * 0.02 - 1e-3);
  for (std::size_t s = 0; s < seam.size(); ++s) {
    // 1e-9 m/s: both runs see the same overlaps up to rounding of x (1e-17 m).
    ASSERT_NEAR((seam[s] - interior[s]).norm(), 0.0, 1e-9) << "step " << s;
  }
}

TEST(Box, OscillatesSinusoidally) {
  SimulationConfig c = grating_box();
  c.box.oscillation = {0.05, 3.5, 0.3, true};
  c.spheres = {test::sphere({0.05, 0.05, 0.05})};
  Simulation sim(c);
  for (int s = 0; s < 1000; ++s) sim.step(c.integration.dt_s);
  const double t = sim.time_s();
  EXPECT_NEAR(sim.box_z_m(), 0.05 * std::sin(2 * std::numbers::pi * 3.5 * t + 0.3), 1e-12);
  // A free sphere, at rest in the box frame at t = 0, moves in the world as a projectile.
  const double v0 = 0.05 * 2 * std::numbers::pi * 3.5 * std::cos(0.3);
  const double world_z = sim.snapshot().sphere_positions[0].z();
  EXPECT_NEAR(world_z, 0.05 + 0.05 * std::sin(0.3) + v0 * t - 0.5 * 9.81 * t * t, 1e-9);
}

// The box's position and velocity sampled every step across the switch from still to oscillating
// at t_start (the agitation start of the experiment).
struct BoxTrace {
  std::vector<double> t, z, v;
};
BoxTrace trace_switch_on(const OscillationSettings& motion, double before_s, double after_s) {
  SimulationConfig c = grating_box();
  c.box.oscillation = motion;
  c.box.oscillation.enabled = false;  // still at first, as while settling
  c.spheres = {test::sphere({0.05, 0.05, 0.05})};
  Simulation sim(c);
  BoxTrace trace;
  auto sample = [&] {
    trace.t.push_back(sim.time_s());
    trace.z.push_back(sim.box_z_m());
    trace.v.push_back(sim.box_velocity_m_per_s());
  };
  sample();
  while (sim.time_s() < before_s) sim.step(c.integration.dt_s), sample();
  sim.set_oscillation(motion);
  while (sim.time_s() < before_s + after_s) sim.step(c.integration.dt_s), sample();
  return trace;
}

// Largest |Δż| and |Δz| between neighbouring samples, against the largest |z̈|·dt and |ż|·dt.
struct Jumps {
  double dv = 0.0, dz = 0.0, a_dt = 0.0, v_dt = 0.0;
};
Jumps jumps(const OscillationSettings& motion, const BoxTrace& trace) {
  const double w = 2 * std::numbers::pi * motion.frequency_hz;
  // Sup of |z̈| and |ż| of the ramped motion: A(ω² + 2ω|r'| + |r''|) and A(ω + |r'|).
  const double k = motion.ramp_periods > 0 ? std::numbers::pi * motion.frequency_hz / motion.ramp_periods : 0.0;
  const double a_max = motion.amplitude_m * (w * w + w * k + 0.5 * k * k);
  const double v_max = motion.amplitude_m * (w + 0.5 * k);
  Jumps j;
  for (std::size_t i = 1; i < trace.t.size(); ++i) {
    const double dt = trace.t[i] - trace.t[i - 1];
    j.dv = std::max(j.dv, std::abs(trace.v[i] - trace.v[i - 1]));
    j.dz = std::max(j.dz, std::abs(trace.z[i] - trace.z[i - 1]));
    j.a_dt = std::max(j.a_dt, a_max * dt);
    j.v_dt = std::max(j.v_dt, v_max * dt);
  }
  return j;
}

TEST(Box, AgitationStartsWithoutAVelocityJump) {
  // The experiment's agitation (the small preset's motion: 50 mm at 3.5 Hz, its ramp).
  const auto config = experiment::preset("small");
  ASSERT_TRUE(config.has_value());
  const OscillationSettings motion = experiment::agitation_motion(config->settings);
  ASSERT_GT(motion.ramp_periods, 0.0);
  const double ramp_s = motion.ramp_periods / motion.frequency_hz;
  const BoxTrace trace = trace_switch_on(motion, 0.01, ramp_s + 0.3);
  const Jumps j = jumps(motion, trace);
  // No step larger than one dt of the motion's own acceleration (velocity) or speed (position).
  EXPECT_LE(j.dv, j.a_dt);
  EXPECT_LE(j.dz, j.v_dt);
  EXPECT_LT(j.dv, 0.01 * motion.amplitude_m * 2 * std::numbers::pi * motion.frequency_hz);  // ≪ the old 1.1 m/s step
  // After the ramp: z = A sin(2π f τ), ż = A 2πf cos(2π f τ), τ since the start.
  const double w = 2 * std::numbers::pi * motion.frequency_hz;
  // The switch happened at the first sample time ≥ 0.01 s; measure τ from there.
  std::size_t start = 0;
  while (trace.t[start] < 0.01) ++start;
  std::size_t after = 0;
  for (std::size_t i = start; i < trace.t.size(); ++i) {
    const double tau = trace.t[i] - trace.t[start];
    if (tau < ramp_s + 1e-9) continue;
    ++after;
    ASSERT_NEAR(trace.z[i], motion.amplitude_m * std::sin(w * tau), 1e-12) << "tau = " << tau;
    ASSERT_NEAR(trace.v[i], motion.amplitude_m * w * std::cos(w * tau), 1e-10) << "tau = " << tau;
  }
  EXPECT_GT(after, 1000u);
}

TEST(Box, WithoutRampTheStartIsAVelocityStep) {
  // ramp_periods = 0 is the old start: the box jumps to A·2πf at once, far more than one dt of
  // acceleration gives; this is what the ramp removes.
  OscillationSettings motion{0.05, 3.5, 0.0, true, 0.0};
  const Jumps j = jumps(motion, trace_switch_on(motion, 0.01, 0.05));
  EXPECT_GT(j.dv, 100 * j.a_dt);
  EXPECT_NEAR(j.dv, 0.05 * 2 * std::numbers::pi * 3.5, 1e-3);
}

}  // namespace
}  // namespace winnow::engine
