// SPDX-License-Identifier: MIT
// Straw that passes the grating (experiment/straw_pass.hpp): the record of its passage (time,
// centre of mass, orientation) against free-fall kinematics, and the end-on threshold θ* against
// the engine's own bars: a straight straw moving along its axis through one opening passes
// untouched exactly when its footprint in the bars' slab fits the opening, as the derivation says.
// Conditions of the default experiment: its straw (L = 0.15 m, R = 2 mm, 8 segments), its grating
// (12 mm apertures, 3 mm bars), its materials and its dt; the box is widened to 0.45 m so that
// the strongly tilted straws of the geometry tests stay clear of the side walls.
#include "winnow/engine/simulation.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <tuple>
#include <numbers>

namespace winnow::experiment {
namespace {

using engine::Vec3;

constexpr double degree = std::numbers::pi / 180.0;

struct Recorder : engine::Observer {
  std::vector<engine::PassedBody> passed;
  void on_passed(const engine::PassedBody& b) override { passed.push_back(b); }
};

// The default experiment's scene without its fill, in a 0.45 m box (its bars square, or round).
struct Scene {
  ExperimentConfig config = *preset("default");
  engine::SimulationConfig sim;
  double pitch_m = 0.0;
  double end_on_tilt_rad = 0.0;
  explicit Scene(engine::BarShape bars = engine::BarShape::square) {
    // A thin fill, cleared below: the fill does not enter dt (the straw, the kernel, the box
    // motion and height do), and the default's 2 250 straws take a second to lay.
    config.settings.straw_area_density_kg_per_m2 = 0.01;
    config.settings.bar_shape = bars;
    sim = initial_scene(validate(config).value());
    sim.straws.clear();
    sim.box.length_x_m = sim.box.length_y_m = 0.45;
    pitch_m = config.settings.aperture_m + config.settings.bar_width_m;
    end_on_tilt_rad = end_on_max_tilt_rad(config.settings.aperture_m, config.settings.bar_width_m,
                                          config.crop.straw_radius_m, bars);
  }
  // The centre of the opening between bars k, k + 1 along x and along y.
  [[nodiscard]] Vec3 opening_centre(long k) const { const double u = (static_cast<double>(k) + 0.5) * pitch_m;
    return {u, u, 0.0}; }
};

// A straight straw of the experiment's crop on the line through `through` along unit `up`
// (pointing up), its lowest node `lowest_z_m` above the bar tops, all nodes at velocity v.
engine::StrawSpec straw_on_line(const ExperimentConfig& config, const Vec3& through, const Vec3& up, double lowest_z_m,
                                const Vec3& v) {
  const auto& c = config.crop;
  engine::StrawSpec s;
  s.properties = straw_properties(c);
  const double s0 = (lowest_z_m - through.z()) / up.z();
  for (int j = 0; j <= c.straw_segments; ++j) {
    s.nodes.push_back(through + (s0 + c.straw_length_m * j / c.straw_segments) * up);
    s.velocities.push_back(v);
  }
  return s;
}

TEST(StrawPass, TheSceneRunsAtTheDefaultExperimentsTimeStep) {
  EXPECT_EQ(Scene().sim.integration.dt_s, initial_scene(validate(*preset("default")).value()).integration.dt_s);
}

TEST(StrawPass, TheEndOnLimitIsWhereTheFootprintFillsTheOpening) {
  // θ* from its closed form against the footprint it was derived from, 2R/cos θ + w tan θ = a,
  // for the default grating and two others (rounding only: 1e-12 m).
  for (const auto& [a, w, r] : {std::tuple{0.012, 0.003, 0.002}, std::tuple{0.010, 0.002, 0.0015},
                                std::tuple{0.020, 0.005, 0.004}}) {
    const double theta = end_on_max_tilt_rad(a, w, r);
    EXPECT_NEAR(2 * r / std::cos(theta) + w * std::tan(theta), a, 1e-12) << "a = " << a;
  }
  // The default: 57.1°; a straw as thick as the opening fits at no tilt.
  EXPECT_NEAR(end_on_max_tilt_rad(0.012, 0.003, 0.002) / degree, 57.096, 1e-3);
  EXPECT_EQ(end_on_max_tilt_rad(0.004, 0.003, 0.002), 0.0);
}

TEST(StrawPass, AStrawDroppedEndOnIsRecordedAsFreeFallSays) {
  Scene scene;
  const Vec3 centre = scene.opening_centre(12);
  const double g = -scene.sim.gravity_m_per_s2.z();
  const double lowest_z = 0.004;  // its lower end cap 2 mm above the bar tops
  scene.sim.straws = {straw_on_line(scene.config, centre, Vec3::UnitZ(), lowest_z, Vec3::Zero())};
  engine::Simulation sim(scene.sim);
  Recorder rec;
  const double dt = sim.dt_s();
  while (sim.straw_count() > 0 && sim.time_s() < 1.0) sim.step(dt, &rec);
  ASSERT_EQ(rec.passed.size(), 1u);
  const StrawPass pass = straw_pass(rec.passed[0], 0.0, scene.end_on_tilt_rad);
  // It leaves in the step in which its top node falls below the bar tops: z_top − g t²/2 < 0.
  const double top_z = lowest_z + scene.config.crop.straw_length_m;
  const double t_pass = std::sqrt(2 * top_z / g);
  EXPECT_GE(pass.t_s, t_pass - 1e-12);
  EXPECT_LT(pass.t_s, t_pass + dt);  // the first step after the crossing
  // Its centre of mass then: half-way up, fallen g t²/2 (velocity Verlet is exact under a constant
  // force, so only rounding: 1e-9 m); x, y where it started.
  EXPECT_NEAR(pass.position_m.z(), lowest_z + 0.5 * scene.config.crop.straw_length_m - 0.5 * g * pass.t_s * pass.t_s,
              1e-9);
  EXPECT_NEAR(pass.position_m.x(), centre.x(), 1e-12);
  EXPECT_NEAR(pass.position_m.y(), centre.y(), 1e-12);
  EXPECT_NEAR(pass.mass_kg, scene.config.crop.straw_length_m * scene.config.crop.straw_unit_mass_kg_per_m, 1e-15);
  EXPECT_LT(pass.tilt_rad, 1e-12);
  EXPECT_LT(pass.max_bend_rad, 1e-9);
  EXPECT_NEAR(pass.axis.z(), 1.0, 1e-12);
  EXPECT_TRUE(pass.end_on);
}

// A straight straw moving at 1 m/s along its own axis (tilt θ from the vertical, leaning towards
// azimuth φ) on a line through the middle of an opening's slab, so its footprint there is centred
// in the opening and stays put: no gravity, so the only force it can meet is a bar's.
struct Throw {
  bool touched = false;                  ///< some node's velocity changed: it met a bar
  std::optional<StrawPass> pass;         ///< its record, when it passed
  double t_untouched_s = 0.0;            ///< when its top node crosses the bar tops untouched
  Vec3 com_untouched_m = Vec3::Zero();   ///< its centre of mass at the time it was recorded, untouched
  Vec3 up = Vec3::UnitZ();
};
Throw throw_along_axis(double tilt_rad, double azimuth_rad, engine::BarShape bars = engine::BarShape::square) {
  Scene scene(bars);
  scene.sim.gravity_m_per_s2 = Vec3::Zero();
  const double w = scene.config.settings.bar_width_m;
  const Vec3 middle = scene.opening_centre(15) - Vec3(0, 0, 0.5 * w);
  Throw out;
  out.up = Vec3(std::sin(tilt_rad) * std::cos(azimuth_rad), std::sin(tilt_rad) * std::sin(azimuth_rad), std::cos(tilt_rad));
  const double speed = 1.0;
  const double lowest_z = 0.0025;  // the lower end cap 0.5 mm above the bar tops along the vertical
  scene.sim.straws = {straw_on_line(scene.config, middle, out.up, lowest_z, -speed * out.up)};
  engine::Simulation sim(scene.sim);
  Recorder rec;
  const double dt = sim.dt_s();
  // The top node, at z_top = lowest_z + L cos θ, reaches z = 0 after z_top / (v cos θ).
  const double length = scene.config.crop.straw_length_m;
  out.t_untouched_s = (lowest_z + length * out.up.z()) / (speed * out.up.z());
  while (sim.straw_count() > 0 && sim.time_s() < out.t_untouched_s + 0.05) {
    sim.step(dt, &rec);
    for (const Vec3& v : sim.straw_node_velocities()) out.touched |= (v + speed * out.up).norm() > 1e-9;
  }
  if (!rec.passed.empty()) {
    out.pass = straw_pass(rec.passed[0], 0.0, scene.end_on_tilt_rad);
    const Vec3 com0 = middle + ((lowest_z - middle.z()) / out.up.z() + 0.5 * length) * out.up;
    out.com_untouched_m = com0 - speed * out.pass->t_s * out.up;
  }
  return out;
}

TEST(StrawPass, AStrawLeaningInTheBarPlaneWithinTheLimitPassesUntouchedEndOn) {
  const double theta = end_on_max_tilt_rad(0.012, 0.003, 0.002) - 1.5 * degree;  // 0.27 mm clear each side
  const Throw t = throw_along_axis(theta, 0.0);
  EXPECT_FALSE(t.touched);
  ASSERT_TRUE(t.pass.has_value());
  EXPECT_GE(t.pass->t_s, t.t_untouched_s - 1e-12);
  EXPECT_LT(t.pass->t_s, t.t_untouched_s + 1e-5);  // the step after the crossing (dt = 8 µs)
  EXPECT_LT((t.pass->position_m - t.com_untouched_m).norm(), 1e-9);
  EXPECT_NEAR(t.pass->tilt_rad, theta, 1e-9);
  EXPECT_LT((t.pass->axis - t.up).norm(), 1e-9);
  EXPECT_TRUE(t.pass->end_on);
}

TEST(StrawPass, AStrawLeaningInTheBarPlaneBeyondTheLimitMeetsABar) {
  const double theta = end_on_max_tilt_rad(0.012, 0.003, 0.002) + 1.5 * degree;  // 0.30 mm too wide each side
  const Throw t = throw_along_axis(theta, 0.0);
  EXPECT_TRUE(t.touched);
}

// Round rods (settings.bar_shape "round"): θ* = arccos((w + 2R)/(a + w)) = 62.2° for the default
// grating, 5.1° more than its square bars allow (straw_pass.hpp). The straw runs through the
// opening's middle at the rods' axes' height, −w/2, where the steepest line between two rods does.
TEST(StrawPass, BetweenRoundBarsAStrawWithinTheLimitPassesUntouchedEndOn) {
  const double theta = end_on_max_tilt_rad(0.012, 0.003, 0.002, engine::BarShape::round);
  EXPECT_NEAR(theta / degree, 62.18, 0.01);
  const Throw t = throw_along_axis(theta - 1.0 * degree, 0.0, engine::BarShape::round);  // 0.12 mm clear each side
  EXPECT_FALSE(t.touched);
  ASSERT_TRUE(t.pass.has_value());
  EXPECT_TRUE(t.pass->end_on);
  // The same tilt between square bars meets one: it is beyond their θ* (57.1°).
  EXPECT_TRUE(throw_along_axis(theta - 1.0 * degree, 0.0).touched);
}

TEST(StrawPass, BetweenRoundBarsAStrawBeyondTheLimitMeetsABar) {
  const double theta = end_on_max_tilt_rad(0.012, 0.003, 0.002, engine::BarShape::round) + 1.0 * degree;  // 0.12 mm too close
  EXPECT_TRUE(throw_along_axis(theta, 0.0, engine::BarShape::round).touched);
}

TEST(StrawPass, AStrawLeaningTowardsTheDiagonalPassesTiltedBeyondTheLimit) {
  // 62°: beyond θ* = 57.1°, within the diagonal limit 65.4° (straw_pass.hpp), where the footprint
  // w tan θ/√2 + R√2 √(1 + 1/cos²θ) = 10.65 mm leaves 0.68 mm each side of the 12 mm opening.
  const double theta = 62.0 * degree;
  const Throw diagonal = throw_along_axis(theta, 45.0 * degree);
  EXPECT_FALSE(diagonal.touched);
  ASSERT_TRUE(diagonal.pass.has_value());
  EXPECT_LT(diagonal.pass->t_s, diagonal.t_untouched_s + 1e-5);
  EXPECT_LT((diagonal.pass->position_m - diagonal.com_untouched_m).norm(), 1e-9);
  EXPECT_NEAR(diagonal.pass->tilt_rad, theta, 1e-9);
  EXPECT_FALSE(diagonal.pass->end_on);
  // The same tilt leaning along a bar does not fit: the diagonal is what let it through.
  EXPECT_TRUE(throw_along_axis(theta, 0.0).touched);
}

TEST(StrawPass, TheRecordOfABentStrawIsItsNodesAsItLeft) {
  // A straw kinked 15° at its top joint, dropped through an opening: the engine's record (centre
  // of mass, end-to-end vector, largest joint angle) against the same figures computed here from
  // its node positions in the step it left (read by the observer, before the straw is dropped).
  Scene scene;
  const auto& c = scene.config.crop;
  const double l = c.straw_length_m / c.straw_segments;
  const double kink = 15.0 * degree;
  engine::StrawSpec straw = straw_on_line(scene.config, scene.opening_centre(12) - Vec3(0.0024, 0, 0), Vec3::UnitZ(),
                                          0.004, Vec3::Zero());
  straw.nodes.back() = straw.nodes[straw.nodes.size() - 2] + l * Vec3(std::sin(kink), 0, std::cos(kink));
  // A limp, undamped straw (E_b = 1 kPa: the kink rings with a period of about half a second), so
  // that it is still bent when it leaves 0.18 s later; the default straw straightens on the way.
  straw.properties.bending_modulus_pa = 1e3;
  straw.properties.damping_ratio = 0.0;
  scene.sim.straws = {straw};
  engine::Simulation sim(scene.sim);
  struct AsItLeft : engine::Observer {
    const engine::Simulation* sim = nullptr;
    std::vector<engine::PassedBody> passed;
    std::vector<Vec3> nodes;
    void on_passed(const engine::PassedBody& b) override {
      passed.push_back(b);
      nodes.assign(sim->straw_node_positions().begin(), sim->straw_node_positions().end());
    }
  } rec;
  rec.sim = &sim;
  while (sim.straw_count() > 0 && sim.time_s() < 1.0) sim.step(sim.dt_s(), &rec);
  ASSERT_EQ(rec.passed.size(), 1u);
  const engine::PassedBody& b = rec.passed[0];
  const std::size_t n = rec.nodes.size();
  ASSERT_EQ(n, static_cast<std::size_t>(c.straw_segments + 1));
  for (const Vec3& x : rec.nodes) EXPECT_LT(x.z(), 0.0);  // it left when every node was below the bar tops
  // Lumped masses: interior nodes ML l, the two ends half of it.
  Vec3 com = 0.5 * (rec.nodes.front() + rec.nodes.back());
  for (std::size_t j = 1; j + 1 < n; ++j) com += rec.nodes[j];
  com /= static_cast<double>(n - 1);
  EXPECT_LT((b.position_m - com).norm(), 1e-12);
  EXPECT_LT((b.end_to_end_m - (rec.nodes.back() - rec.nodes.front())).norm(), 1e-15);
  double bend = 0.0;
  for (std::size_t j = 1; j + 1 < n; ++j) {
    const Vec3 u1 = (rec.nodes[j] - rec.nodes[j - 1]).normalized(), u2 = (rec.nodes[j + 1] - rec.nodes[j]).normalized();
    bend = std::max(bend, std::acos(std::clamp(u1.dot(u2), -1.0, 1.0)));
  }
  EXPECT_NEAR(b.max_bend_rad, bend, 1e-7);  // acos loses digits near 1
  EXPECT_GT(b.max_bend_rad, 1.0 * degree);  // still bent as it left
}

TEST(StrawPass, TheRecordOfABentStrawNamesItsLargestJoint) {
  // An engine record by hand: a straw whose end-to-end vector leans 70° and whose nodes bend 30°
  // at one joint: tilted, with max_bend passed through, axis pointing up whatever the node order.
  engine::PassedBody body;
  body.kind = engine::BodyKind::straw;
  body.time_s = 2.5;
  body.end_to_end_m = -0.1 * Vec3(std::sin(70 * degree), 0, std::cos(70 * degree));
  body.max_bend_rad = 30 * degree;
  const StrawPass p = straw_pass(body, 2.0, end_on_max_tilt_rad(0.012, 0.003, 0.002));
  EXPECT_DOUBLE_EQ(p.t_s, 0.5);
  EXPECT_NEAR(p.tilt_rad, 70 * degree, 1e-12);
  EXPECT_GT(p.axis.z(), 0.0);
  EXPECT_DOUBLE_EQ(p.max_bend_rad, 30 * degree);
  EXPECT_FALSE(p.end_on);
  const std::vector<StrawPass> passes{p, StrawPass{.end_on = true}, StrawPass{.end_on = true}};
  const StrawPassage counts = straw_passage(passes, 1.0);
  EXPECT_EQ(counts.passed, 3u);
  EXPECT_EQ(counts.end_on, 2u);
  EXPECT_EQ(counts.tilted, 1u);
}

}  // namespace
}  // namespace winnow::experiment
