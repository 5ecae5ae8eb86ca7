// SPDX-License-Identifier: MIT
// The restitution of every pair type at the time step the experiment chooses (issue 9, defect 4):
// kernel–kernel, kernel–straw, straw–straw, kernel–bar, kernel–wall, straw–bar, straw–wall (bars
// square, and round: settings.bar_shape), with
// the small and the default experiments' materials, restitutions and dt (initial_scene), at
// impact speeds the experiment sees (the box moves at up to 1.1 m/s: 0.2, 1 and 3 m/s; a Hertz
// contact shortens as t_c ∝ v^(−1/5)), on straw end nodes (half a segment's mass) and on segment
// mid points, and at 8 phases of the step against the first touch, every one within 3 % of the
// set restitution (the bound). Gravity is off and the box still: e is the pair's,
// −(separating normal speed after)/(approach speed), read at the first step without overlap.
// Straws here are one segment of the experiment's segment length l = L / segments, so its two
// nodes carry the end-node mass ML l/2 and its middle the mass of an interior node (the lever
// rule: 1/m = (1−t)²/m_0 + t²/m_1); a longer straw adds its springs to the end node's motion.
#include "scenes.hpp"
#include "winnow/engine/contact_geometry.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>

namespace winnow::engine {
namespace {

// The experiment's engine settings without bodies: materials, restitutions, grating and dt as
// initial_scene chooses them; gravity off, and a 0.1 m box (the experiment's footprint only
// slows the cell grid down; bars and walls are the same).
struct ExperimentContacts {
  SimulationConfig base;
  experiment::CropParameters crop;
  StrawProperties straw;
  double segment_m = 0.0;
};

ExperimentContacts make_experiment_contacts(const std::string& preset) {
  ExperimentContacts e;
  const experiment::ExperimentConfig config = *experiment::preset(preset);
  e.base = experiment::initial_scene(experiment::validate(config).value());
  e.base.straws.clear();
  e.base.spheres.clear();
  e.base.gravity_m_per_s2 = Vec3::Zero();
  e.base.box.length_x_m = e.base.box.length_y_m = e.base.box.height_m = 0.1;
  e.crop = config.crop;
  e.straw = experiment::straw_properties(config.crop);
  e.segment_m = config.crop.straw_length_m / config.crop.straw_segments;
  return e;
}

// Laid once per preset (initial_scene lays the whole fill: about a second for the default).
const ExperimentContacts& experiment_contacts(const std::string& preset) {
  if (preset == "small") {
    static const ExperimentContacts small = make_experiment_contacts("small");
    return small;
  }
  static const ExperimentContacts full = make_experiment_contacts("default");
  return full;
}

enum class Pair {
  kernel_kernel,
  kernel_straw_middle,
  kernel_straw_end,
  straw_straw_middle,
  straw_straw_end,
  kernel_bar,
  kernel_round_bar,
  kernel_wall,
  straw_bar_middle,
  straw_bar_end,
  straw_round_bar_end,
  straw_wall_ends,
};

const char* name(Pair p) {
  switch (p) {
    case Pair::kernel_kernel: return "kernel_kernel";
    case Pair::kernel_straw_middle: return "kernel_straw_middle";
    case Pair::kernel_straw_end: return "kernel_straw_end";
    case Pair::straw_straw_middle: return "straw_straw_middle";
    case Pair::straw_straw_end: return "straw_straw_end";
    case Pair::kernel_bar: return "kernel_bar";
    case Pair::kernel_round_bar: return "kernel_round_bar";
    case Pair::kernel_wall: return "kernel_wall";
    case Pair::straw_bar_middle: return "straw_bar_middle";
    case Pair::straw_bar_end: return "straw_bar_end";
    case Pair::straw_round_bar_end: return "straw_round_bar_end";
    case Pair::straw_wall_ends: return "straw_wall_ends";
  }
  return "?";
}

// One collision: the scene with the surfaces `gap` apart and closing at `speed`, its surface
// distance (< 0 in contact) and the separating normal speed.
struct Collision {
  SimulationConfig config;
  std::function<double(const Simulation&)> gap;
  std::function<double(const Simulation&)> separating_speed;
  double restitution = 0.0;
};

double point_segment_distance(const Vec3& x, const Vec3& a, const Vec3& b) {
  const double t = closest_parameter_on_segment(x, a, b - a);
  return (a + t * (b - a) - x).norm();
}

double segment_segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const SegmentClosestPoints cp = segment_closest_points(p0, p1 - p0, q0, q1 - q0);
  return (p0 + cp.s * (p1 - p0) - q0 - cp.t * (q1 - q0)).norm();
}

Collision collision(const ExperimentContacts& e, Pair pair, double gap, double speed) {
  Collision c;
  c.config = e.base;
  const double r = e.crop.grain_radius_m, m = e.crop.grain_mass_kg, R = e.straw.outer_radius_m, l = e.segment_m;
  const Vec3 centre(0.05, 0.05, 0.05);
  const double pitch = e.base.box.grating.aperture_m + e.base.box.grating.bar_width_m;
  auto kernel = [&](const Vec3& x, const Vec3& v) { return test::sphere(x, v, r, m); };
  auto straw = [&](const Vec3& a, const Vec3& b, const Vec3& v, StrawProperties p) {
    StrawSpec s;
    s.properties = p;
    s.nodes = {a, b};
    s.velocities = {v, v};
    return s;
  };
  auto pair_e = [&](Material a, Material b) { return e.base.contact.pair(a, b).restitution; };
  const Vec3 down(0.0, 0.0, -speed);
  switch (pair) {
    case Pair::kernel_kernel:  // head-on along x
      c.config.spheres = {kernel(centre - Vec3(r + 0.5 * gap, 0, 0), Vec3(0.5 * speed, 0, 0)),
                          kernel(centre + Vec3(r + 0.5 * gap, 0, 0), Vec3(-0.5 * speed, 0, 0))};
      c.gap = [r](const Simulation& s) { return (s.sphere_positions()[1] - s.sphere_positions()[0]).norm() - 2.0 * r; };
      c.separating_speed = [](const Simulation& s) {
        const Vec3 d = (s.sphere_positions()[1] - s.sphere_positions()[0]).normalized();
        return (s.sphere_velocities()[1] - s.sphere_velocities()[0]).dot(d);
      };
      c.restitution = pair_e(Material::grain, Material::grain);
      break;
    case Pair::kernel_straw_middle:
    case Pair::kernel_straw_end: {  // a kernel falls onto a straw lying along x, at t = 1/2 or 0
      const double t = pair == Pair::kernel_straw_middle ? 0.5 : 0.0;
      const Vec3 a = centre - Vec3(t * l, 0, 0);
      c.config.straws = {straw(a, a + Vec3(l, 0, 0), Vec3::Zero(), e.straw)};
      c.config.spheres = {kernel(centre + Vec3(0, 0, r + R + gap), down)};
      c.gap = [r, R](const Simulation& s) {
        const auto n = s.straw_node_positions();
        return point_segment_distance(s.sphere_positions()[0], n[0], n[1]) - r - R;
      };
      c.separating_speed = [t](const Simulation& s) {
        const auto n = s.straw_node_velocities();
        return s.sphere_velocities()[0].z() - ((1.0 - t) * n[0].z() + t * n[1].z());
      };
      c.restitution = pair_e(Material::grain, Material::straw);
      break;
    }
    case Pair::straw_straw_middle:
    case Pair::straw_straw_end: {  // crossed straws, one falling on the other: middles or ends
      const bool ends = pair == Pair::straw_straw_end;
      const Vec3 q = centre + Vec3(0, 0, 2.0 * R + gap);
      if (ends) {
        c.config.straws = {straw(centre, centre + Vec3(l, 0, 0), Vec3::Zero(), e.straw),
                           straw(q, q + Vec3(0, l, 0), down, e.straw)};
      } else {
        c.config.straws = {straw(centre - Vec3(0.5 * l, 0, 0), centre + Vec3(0.5 * l, 0, 0), Vec3::Zero(), e.straw),
                           straw(q - Vec3(0, 0.5 * l, 0), q + Vec3(0, 0.5 * l, 0), down, e.straw)};
      }
      c.gap = [R](const Simulation& s) {
        const auto n = s.straw_node_positions();
        return segment_segment_distance(n[0], n[1], n[2], n[3]) - 2.0 * R;
      };
      c.separating_speed = [ends](const Simulation& s) {
        const auto n = s.straw_node_velocities();
        return ends ? n[2].z() - n[0].z() : 0.5 * (n[2].z() + n[3].z() - n[0].z() - n[1].z());
      };
      c.restitution = pair_e(Material::straw, Material::straw);
      break;
    }
    case Pair::kernel_round_bar:  // onto the crest of a round bar (its axis at z = −w/2)
    case Pair::kernel_bar:  // onto the top of the bar along y at x = 3 p, between two x-bars
      if (pair == Pair::kernel_round_bar) c.config.box.grating.bar_shape = BarShape::round;
      c.config.spheres = {kernel(Vec3(3.0 * pitch, 3.5 * pitch, r + gap), down)};
      c.gap = [r](const Simulation& s) { return s.sphere_positions()[0].z() - r; };
      c.separating_speed = [](const Simulation& s) { return s.sphere_velocities()[0].z(); };
      c.restitution = pair_e(Material::grain, Material::steel);
      break;
    case Pair::kernel_wall:  // against the side wall x = 0
      c.config.spheres = {kernel(Vec3(r + gap, 0.05, 0.05), Vec3(-speed, 0, 0))};
      c.gap = [r](const Simulation& s) { return s.sphere_positions()[0].x() - r; };
      c.separating_speed = [](const Simulation& s) { return s.sphere_velocities()[0].x(); };
      c.restitution = pair_e(Material::grain, Material::steel);
      break;
    case Pair::straw_bar_middle: {
      // Diagonally across the crossing of the bars at (3p, 3p), its middle on the crossing: the
      // only place a straw of either preset lies on one support (a 26.7 mm segment across one bar
      // also reaches the next ones); the x- and y-bar contacts there are one (obstacles.cpp).
      const Vec3 d = Vec3(1, 1, 0).normalized();
      const Vec3 a = Vec3(3.0 * pitch, 3.0 * pitch, R + gap) - 0.5 * l * d;
      c.config.straws = {straw(a, a + l * d, down, e.straw)};
      c.gap = [R](const Simulation& s) {
        const auto n = s.straw_node_positions();
        return 0.5 * (n[0].z() + n[1].z()) - R;
      };
      c.separating_speed = [](const Simulation& s) {
        const auto n = s.straw_node_velocities();
        return 0.5 * (n[0].z() + n[1].z());
      };
      c.restitution = pair_e(Material::straw, Material::steel);
      break;
    }
    case Pair::straw_round_bar_end:
    case Pair::straw_bar_end: {
      // Node 0 onto the top (or a round bar's crest) of the bar along y at x = 3 p, the straw
      // rising at 5° towards +x so that nothing else touches. The axial spring is made negligible (E_e = 1 Pa): otherwise the
      // far node, still falling, pulls on the end node through the tilted axis during the
      // contact (+2.1 % on e at 3 m/s, as dt → 0), which is the straw's spring, not the contact.
      if (pair == Pair::straw_round_bar_end) c.config.box.grating.bar_shape = BarShape::round;
      StrawProperties loose = e.straw;
      loose.tensile_modulus_pa = 1.0;
      const double tilt = 5.0 * std::numbers::pi / 180.0;
      const Vec3 a(3.0 * pitch, 3.5 * pitch, R + gap);
      c.config.straws = {straw(a, a + l * Vec3(std::cos(tilt), 0, std::sin(tilt)), down, loose)};
      c.gap = [R](const Simulation& s) { return s.straw_node_positions()[0].z() - R; };
      c.separating_speed = [](const Simulation& s) { return s.straw_node_velocities()[0].z(); };
      c.restitution = pair_e(Material::straw, Material::steel);
      break;
    }
    case Pair::straw_wall_ends: {  // flat against the side wall x = 0: both end nodes at once
      const Vec3 a(R + gap, 0.05 - 0.5 * l, 0.05);
      c.config.straws = {straw(a, a + Vec3(0, l, 0), Vec3(-speed, 0, 0), e.straw)};
      c.gap = [R](const Simulation& s) {
        const auto n = s.straw_node_positions();
        return std::min(n[0].x(), n[1].x()) - R;
      };
      c.separating_speed = [](const Simulation& s) {
        const auto n = s.straw_node_velocities();
        return 0.5 * (n[0].x() + n[1].x());
      };
      c.restitution = pair_e(Material::straw, Material::steel);
      break;
    }
  }
  return c;
}

struct Bounce {
  double restitution = -1.0;
  int contact_steps = 0;
};

Bounce bounce(const Collision& c, double speed) {
  Simulation sim(c.config);
  const double dt = c.config.integration.dt_s;
  Bounce b;
  for (int i = 0; i < 100000; ++i) {
    sim.step(dt);
    if (c.gap(sim) < 0.0) {
      ++b.contact_steps;
    } else if (b.contact_steps > 0) {
      b.restitution = c.separating_speed(sim) / speed;
      return b;
    }
  }
  return b;
}

struct Case {
  const char* preset;
  Pair pair;
  double speed_m_per_s;
};

class AtTheExperimentsTimeStep : public ::testing::TestWithParam<Case> {};

TEST_P(AtTheExperimentsTimeStep, RestitutionWithinThreePercentAtEveryPhase) {
  const Case k = GetParam();
  const ExperimentContacts& e = experiment_contacts(k.preset);
  const double dt = e.base.integration.dt_s;
  // 8 phases: the first touch at (j + ½)/8 of a step after a step, j = 0…7 (the surfaces start
  // (2 + phase) steps of travel apart).
  constexpr int phases = 8;
  double lowest = 1e9, highest = -1e9;
  for (int j = 0; j < phases; ++j) {
    const double phase = (j + 0.5) / phases;
    const Collision c = collision(e, k.pair, (2.0 + phase) * k.speed_m_per_s * dt, k.speed_m_per_s);
    const Bounce b = bounce(c, k.speed_m_per_s);
    ASSERT_GT(b.contact_steps, 0) << "no contact at phase " << phase;
    // 3 %: the bound, for the mean and for every phase alike.
    EXPECT_NEAR(b.restitution, c.restitution, 0.03 * c.restitution)
        << k.preset << " " << name(k.pair) << " at " << k.speed_m_per_s << " m/s, phase " << phase << ": "
        << b.contact_steps << " steps of " << dt << " s in contact";
    lowest = std::min(lowest, b.restitution / c.restitution - 1.0);
    highest = std::max(highest, b.restitution / c.restitution - 1.0);
  }
  RecordProperty("error_min_percent", std::to_string(100.0 * lowest));
  RecordProperty("error_max_percent", std::to_string(100.0 * highest));
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (const char* preset : {"small", "default"}) {
    for (Pair p : {Pair::kernel_kernel, Pair::kernel_straw_middle, Pair::kernel_straw_end, Pair::straw_straw_middle,
                   Pair::straw_straw_end, Pair::kernel_bar, Pair::kernel_round_bar, Pair::kernel_wall,
                   Pair::straw_bar_middle, Pair::straw_bar_end, Pair::straw_round_bar_end, Pair::straw_wall_ends}) {
      for (double v : {0.2, 1.0, 3.0}) cases.push_back({preset, p, v});
    }
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(EveryPair, AtTheExperimentsTimeStep, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           const Case& k = param_info.param;
                           return std::string(k.preset) + "_" + name(k.pair) + "_" +
                                  std::to_string(static_cast<int>(std::lround(10.0 * k.speed_m_per_s))) + "dm_per_s";
                         });

}  // namespace
}  // namespace winnow::engine
