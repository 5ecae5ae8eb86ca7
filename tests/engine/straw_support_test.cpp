// SPDX-License-Identifier: MIT
// How a straw lying on the grating or on a solid floor is held (issue 9, contact defects 1 and 5):
// a segment across two parallel bars rests on both, a segment on the floor on both of its ends,
// each support with its own tangential history, so the straw sticks on an incline below the
// friction angle and slides above it. The scenes use the small experiment's box and materials
// (contact modulus 1e7 Pa, straw–steel μ = 0.4, e = 0.4) and the time step the experiment would
// choose for the straw (safety factor × critical_time_step_s). The incline is made as in
// friction_test.cpp: settle under vertical gravity, then add m Δg on every node.
#include "scenes.hpp"
#include "winnow/engine/contact_law.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace winnow::engine {
namespace {

constexpr double g = 9.81;

experiment::ExperimentConfig small_experiment() { return *experiment::preset("small"); }

// The small experiment's still box and materials with only `straws` in it.
SimulationConfig experiment_scene(bool grating, std::vector<StrawSpec> straws) {
  SimulationConfig c = experiment::initial_scene(experiment::validate(small_experiment()).value());
  c.spheres.clear();
  c.straws = std::move(straws);
  c.box.grating.enabled = grating;
  c.integration.dt_s = c.integration.dt_safety_factor * critical_time_step_s(c);
  return c;
}

StrawProperties crop_straw() { return experiment::straw_properties(small_experiment().crop); }

// A straight straw of `segments` segments of length l along x, its first node at `start`, the
// far end `rise_m` higher (a real landing is never exactly level; a level one would hide the
// difference between one support and two).
StrawSpec lying_straw(const Vec3& start, double l, int segments, double rise_m) {
  StrawSpec s;
  s.properties = crop_straw();
  for (int j = 0; j <= segments; ++j) s.nodes.push_back(start + Vec3(l * j, 0.0, rise_m * j / segments));
  return s;
}

double node_mass_kg(const StrawSpec& s, std::size_t j) {
  const double l = (s.nodes[1] - s.nodes[0]).norm();
  const double m = s.properties.unit_mass_kg_per_m * l;
  return j == 0 || j + 1 == s.nodes.size() ? 0.5 * m : m;
}

// Normal force of a straw–steel contact of overlap δ (the law's spring; at rest there is no
// damping and the tangential part is zero, so this is the whole contact force).
double support_force_n(const SimulationConfig& c, double overlap_m) {
  const ContactLaw law = ContactLaw::from_settings(c.contact);
  if (overlap_m <= 0.0) return 0.0;
  return normal_spring(law, law.pair(Material::straw, Material::steel), overlap_m, crop_straw().outer_radius_m).force;
}

void run_for(Simulation& sim, double seconds) {
  const double end = sim.time_s() + seconds;
  while (sim.time_s() < end) sim.step(sim.dt_s());
}

// Tilts gravity by `angle` about y (the incline goes down towards +x): m g (sin α, 0, 1 − cos α)
// on every node on top of the vertical gravity the straw settled under.
void tilt(Simulation& sim, const StrawSpec& s, double angle) {
  for (std::size_t j = 0; j < s.nodes.size(); ++j) {
    sim.set_node_external_force(j, node_mass_kg(s, j) * g * Vec3(std::sin(angle), 0.0, 1.0 - std::cos(angle)));
  }
}

double mean_x(const Simulation& sim) {
  double x = 0.0;
  for (const Vec3& p : sim.straw_node_positions()) x += p.x();
  return x / static_cast<double>(sim.straw_node_positions().size());
}

double max_speed(const Simulation& sim) {
  double v = 0.0;
  for (const Vec3& u : sim.straw_node_velocities()) v = std::max(v, u.norm());
  return v;
}

const double mu = small_experiment().crop.straw_steel_friction;

// Resting after 0.3 s of settling: the nodes move at ~1e-14 m/s (measured), while a support
// that comes and goes (one end held at a time, the other dropping) keeps them at ~1e-4 m/s.
constexpr double at_rest_m_per_s = 1e-6;

// ---------------------------------------------------------------- on the grating (defect 1)

// One segment of the default straw (0.15 m / 8 = 18.75 mm) along x across the two bars that run
// along y at x = 3p and 4p, centred between them, in the middle of an aperture row: its axis
// crosses each bar's top at t = 0.1 and 0.9, so each bar carries half its weight, m_node g.
struct TwoBarScene {
  SimulationConfig config;
  StrawSpec straw;
  double pitch_m;
};

TwoBarScene two_bar_scene() {
  const experiment::ExperimentSettings s = small_experiment().settings;
  const double p = s.aperture_m + s.bar_width_m;
  const double l = 0.15 / 8;
  const double R = crop_straw().outer_radius_m;
  StrawSpec straw = lying_straw({3.5 * p - 0.5 * l, 3.5 * p, R + 2e-6}, l, 1, 10e-6);
  return {experiment_scene(true, {straw}), straw, p};
}

TEST(StrawOnGrating, SegmentAcrossTwoParallelBarsRestsOnBoth) {
  const TwoBarScene scene = two_bar_scene();
  Simulation sim(scene.config);
  run_for(sim, 0.3);
  const auto x = sim.straw_node_positions();
  const double R = crop_straw().outer_radius_m;
  for (int bar = 3; bar <= 4; ++bar) {
    const double t = (bar * scene.pitch_m - x[0].x()) / (x[1].x() - x[0].x());
    const double z = (1.0 - t) * x[0].z() + t * x[1].z();  // axis height over the bar (top at z = 0)
    // 1 %: the residual bounce after 0.3 s of settling (contact damping, e = 0.4) is far below it.
    EXPECT_NEAR(support_force_n(scene.config, R - z), node_mass_kg(scene.straw, 0) * g,
                0.01 * node_mass_kg(scene.straw, 0) * g)
        << "bar " << bar << " at t = " << t;
  }
  EXPECT_LT(max_speed(sim), at_rest_m_per_s);
}

double two_bar_slide_m(double angle, double seconds) {
  const TwoBarScene scene = two_bar_scene();
  Simulation sim(scene.config);
  run_for(sim, 0.3);
  const double x0 = mean_x(sim);
  tilt(sim, scene.straw, angle);
  run_for(sim, seconds);
  return mean_x(sim) - x0;
}

TEST(StrawOnGrating, SticksOnTwoBarsBelowTheFrictionAngle) {
  const double slide = two_bar_slide_m(0.9 * std::atan(mu), 0.2);
  // Sticking: the elastic give of the two tangential springs under the tilt's tangential load,
  // well under a micrometre; a sliding segment would have gone millimetres in 0.2 s.
  EXPECT_LT(std::abs(slide), 2e-6);
}

TEST(StrawOnGrating, SlidesOnTwoBarsAboveTheFrictionAngleWithCoulombAcceleration) {
  const double angle = 1.15 * std::atan(mu);
  // 0.08 s: 1.9 mm of sliding, so the trailing end, which starts 1.875 mm short of its bar's
  // centre line, is still over that bar's top (it leaves it after 3.4 mm).
  const double seconds = 0.08;
  const double expected = 0.5 * g * (std::sin(angle) - mu * std::cos(angle)) * seconds * seconds;
  // 3 %: the tangential springs' start-up. Friction reaches μ N only once the springs have
  // stretched ~0.1 µm, and until then the straw accelerates almost freely: it starts sliding
  // with ~4e-4 m/s more than Coulomb's law gives (measured), 1.4 % of the distance here.
  EXPECT_NEAR(two_bar_slide_m(angle, seconds), expected, 0.03 * expected);
}

// ---------------------------------------------------------------- on the floor (defect 5)

SimulationConfig floor_scene(const StrawSpec& straw) { return experiment_scene(false, {straw}); }

// One segment of the small experiment's straw (80 mm / 3), flat on the floor: each end node
// carries its own weight, m_node g.
TEST(StrawOnFloor, SegmentRestsOnBothEnds) {
  const double R = crop_straw().outer_radius_m;
  const StrawSpec straw = lying_straw({0.03, 0.05, R + 2e-6}, 0.08 / 3, 1, 10e-6);
  const SimulationConfig c = floor_scene(straw);
  Simulation sim(c);
  run_for(sim, 0.3);
  for (std::size_t j = 0; j < 2; ++j) {
    const double weight = node_mass_kg(straw, j) * g;
    // 1 %: as on the grating, the residual bounce is far below it.
    EXPECT_NEAR(support_force_n(c, R - sim.straw_node_positions()[j].z()), weight, 0.01 * weight) << "node " << j;
  }
  EXPECT_LT(max_speed(sim), at_rest_m_per_s);
}

// The small experiment's whole straw (3 segments, 4 nodes) flat on the floor: every node is held,
// the interior joints once each (joint ownership), so the contact forces at the nodes add up to
// the straw's weight. How the weight is shared among them depends on the straw's bending
// stiffness against the contacts', so only the sum is checked.
TEST(StrawOnFloor, StrawIsHeldAtEveryNodeOnce) {
  const double R = crop_straw().outer_radius_m;
  const StrawSpec straw = lying_straw({0.01, 0.05, R + 2e-6}, 0.08 / 3, 3, 10e-6);
  const SimulationConfig c = floor_scene(straw);
  Simulation sim(c);
  run_for(sim, 0.3);
  double sum = 0.0;
  double weight = 0.0;
  for (std::size_t j = 0; j < straw.nodes.size(); ++j) {
    const double f = support_force_n(c, R - sim.straw_node_positions()[j].z());
    EXPECT_GT(f, 0.0) << "node " << j << " is not held";
    sum += f;
    weight += node_mass_kg(straw, j) * g;
  }
  // 1 %: as above. A joint pushed twice would sit higher and its overlap would show about
  // half its share; a node held part-time would sit lower and show more.
  EXPECT_NEAR(sum, weight, 0.01 * weight);
  EXPECT_LT(max_speed(sim), at_rest_m_per_s);
}

double floor_slide_m(double angle, double seconds) {
  const double R = crop_straw().outer_radius_m;
  // From x = 5 mm: 13 mm of room before the far end meets the wall at x = 0.1 m.
  const StrawSpec straw = lying_straw({0.005, 0.05, R + 2e-6}, 0.08 / 3, 3, 10e-6);
  Simulation sim(floor_scene(straw));
  run_for(sim, 0.3);
  const double x0 = mean_x(sim);
  tilt(sim, straw, angle);
  run_for(sim, seconds);
  return mean_x(sim) - x0;
}

TEST(StrawOnFloor, SticksBelowTheFrictionAngle) {
  // As on the grating: micrometres at most when sticking, millimetres when sliding.
  EXPECT_LT(std::abs(floor_slide_m(0.9 * std::atan(mu), 0.2)), 2e-6);
}

TEST(StrawOnFloor, SlidesAboveTheFrictionAngleWithCoulombAcceleration) {
  const double angle = 1.15 * std::atan(mu);
  const double seconds = 0.15;  // 6.8 mm of sliding
  const double expected = 0.5 * g * (std::sin(angle) - mu * std::cos(angle)) * seconds * seconds;
  // 3 %: as on the grating (1 % of the distance here).
  EXPECT_NEAR(floor_slide_m(angle, seconds), expected, 0.03 * expected);
}

}  // namespace
}  // namespace winnow::engine
