// SPDX-License-Identifier: MIT
// Simulation::state() and restore() (state.cpp): a Simulation restored from the state of another
// after k steps, in a fresh object built from the same config, goes on as the original does, bit
// for bit (positions, velocities, spins, ids and the whole next state), on 1 and 2 threads, in a
// shaken grating box where grain falls on straw (every pair type, wall and bar contacts, bodies
// passing, many list rebuilds), with and without rolling resistance; every part of the state
// matters (changing one changes the run); and a record that does not fit is refused naming the
// field, leaving the simulation as it was.
#include "scenes.hpp"

#include "winnow/engine/state_record.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <variant>

namespace winnow::engine {
namespace {

// The determinism test's mixture with the grain thrown down at 1 m/s, so that it lands on the
// straw and the grating within 55 ms (14 000 steps of 3.95 µs).
SimulationConfig scene(int threads, double rolling) {
  SimulationConfig c = test::shaken_mixture(threads);
  for (SphereSpec& s : c.spheres) s.velocity.z() = -1.0;
  if (rolling > 0.0) test::set_all_pairs(c, 0.5, 0.5, rolling);
  return c;
}

template <class T>
bool same(std::span<const T> a, std::span<const T> b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The first field in which two records differ, or empty.
std::string difference(const StateRecord& a, const StateRecord& b) {
  if (a.fields.size() != b.fields.size()) return "the field count";
  for (std::size_t i = 0; i < a.fields.size(); ++i) {
    const StateField &x = a.fields[i], &y = b.fields[i];
    const bool equal = x.name == y.name && x.columns == y.columns && x.values.index() == y.values.index() &&
                       std::visit(
                           [&](const auto& vx) {
                             const auto& vy = std::get<std::decay_t<decltype(vx)>>(y.values);
                             return same(std::span(vx), std::span(vy));
                           },
                           x.values);
    if (!equal) return x.name;
  }
  return {};
}

// The first of the bodies' motion (and the rebuild count) in which two simulations differ, then
// (with whole_state) the first field of their states.
std::string trajectory_difference(const Simulation& a, const Simulation& b, bool whole_state = true) {
  if (a.step_count() != b.step_count() || a.time_s() != b.time_s()) return "time";
  if (!same(a.sphere_ids(), b.sphere_ids())) return "sphere ids";
  if (!same(a.sphere_positions(), b.sphere_positions())) return "sphere positions";
  if (!same(a.sphere_velocities(), b.sphere_velocities())) return "sphere velocities";
  if (!same(a.sphere_angular_velocities(), b.sphere_angular_velocities())) return "sphere angular velocities";
  if (!same(a.straw_node_positions(), b.straw_node_positions())) return "node positions";
  if (!same(a.straw_node_velocities(), b.straw_node_velocities())) return "node velocities";
  if (!same(a.straw_spins(), b.straw_spins())) return "spins";
  if (a.neighbour_rebuild_count() != b.neighbour_rebuild_count()) return "rebuild count";
  return whole_state ? difference(a.state(), b.state()) : std::string();
}

struct Passed : Observer {
  std::size_t spheres = 0, straws = 0;
  void on_passed(const PassedBody& b) override { ++(b.kind == BodyKind::sphere ? spheres : straws); }
};

constexpr int total_steps = 16000;  // 63 ms: grain on the straw, kernels through the grating

TEST(Checkpoint, ARestoredSimulationGoesOnBitForBit) {
  for (double rolling : {0.0, 0.05}) {
    const SimulationConfig config = scene(1, rolling);
    Simulation straight(config);
    Passed passed;
    std::vector<std::pair<int, StateRecord>> taken;
    for (int k = 1; k <= total_steps; ++k) {
      straight.step(config.integration.dt_s, &passed);
      if (k == 1 || k == 8000 || k == 13500) taken.emplace_back(k, straight.state());
    }
    // The scene is what the test claims: grain on straw, grain on grain, bodies passed, rebuilds.
    const auto pairs = straight.neighbour_pairs(false);
    EXPECT_GT(pairs.sphere_segment.size(), 0u);
    EXPECT_GT(pairs.sphere_sphere.size(), 15u);
    EXPECT_GT(passed.spheres, 0u);
    EXPECT_GT(straight.neighbour_rebuild_count(), 100u);
    for (const auto& [k, state] : taken) {
      for (int threads : {1, 2}) {
        SCOPED_TRACE("rolling " + std::to_string(rolling) + ", from step " + std::to_string(k) + " on " +
                     std::to_string(threads) + " threads");
        Simulation resumed(scene(threads, rolling));
        resumed.restore(state);
        EXPECT_EQ(difference(resumed.state(), state), "");
        for (int s = k; s < total_steps; ++s) resumed.step(config.integration.dt_s);
        EXPECT_EQ(trajectory_difference(resumed, straight), "");
      }
    }
  }
}

template <class T>
std::vector<T>& values_of(StateRecord& r, const std::string& name) {
  for (auto& f : r.fields) {
    if (f.name == name) return std::get<std::vector<T>>(f.values);
  }
  throw std::runtime_error("no field " + name);
}

TEST(Checkpoint, EveryPartOfTheStateChangesTheRun) {
  // One part changed in the state at step 13 500 (histories and forces zeroed, the rebuild
  // reference moved to the current positions, a rebuild asked for, the box motion restarted
  // later, the time shifted): within 100 steps the run is another.
  const SimulationConfig config = scene(1, 0.05);
  Simulation straight(config);
  for (int k = 0; k < 13500; ++k) straight.step(config.integration.dt_s);
  // At a step without a rebuild, where the rebuild reference is not the current positions.
  for (std::uint64_t rebuilds = 0; rebuilds != straight.neighbour_rebuild_count();) {
    rebuilds = straight.neighbour_rebuild_count();
    straight.step(config.integration.dt_s);
  }
  const StateRecord state = straight.state();
  auto zero = [](const char* field) {
    return std::pair{std::string(field), std::function<void(StateRecord&)>([field](StateRecord& r) {
                       auto& v = values_of<double>(r, field);
                       ASSERT_TRUE(std::any_of(v.begin(), v.end(), [](double x) { return x != 0.0; })) << field;
                       std::fill(v.begin(), v.end(), 0.0);
                     })};
  };
  std::vector<std::pair<std::string, std::function<void(StateRecord&)>>> changes = {
      zero("engine.pairs.ss_shear"), zero("engine.pairs.ss_rolling"), zero("engine.pairs.sg_shear"),
      zero("engine.pairs.sg_rolling"), zero("engine.pairs.gg_shear"), zero("engine.spheres.slot_shear"),
      zero("engine.spheres.slot_rolling"), zero("engine.segments.slot_shear"), zero("engine.spheres.force"),
      zero("engine.spheres.torque"), zero("engine.nodes.force"), zero("engine.nodes.spin_torque"),
      zero("engine.nodes.spin"), zero("engine.spheres.w"),
      {"x_at_build", [](StateRecord& r) {
         values_of<double>(r, "engine.spheres.x_at_build") = values_of<double>(r, "engine.spheres.x");
         values_of<double>(r, "engine.nodes.x_at_build") = values_of<double>(r, "engine.nodes.x");
       }},
      {"need_rebuild", [](StateRecord& r) { values_of<std::uint8_t>(r, "engine.need_rebuild")[0] = 1; }},
      {"oscillation_start_s", [](StateRecord& r) { values_of<double>(r, "engine.box.oscillation_start_s")[0] += 1e-3; }},
      {"time_s", [](StateRecord& r) { values_of<double>(r, "engine.time_s")[0] += 1e-3; }},
  };
  for (const auto& [name, change] : changes) {
    SCOPED_TRACE(name);
    StateRecord changed = state;
    change(changed);
    Simulation resumed(config), original(config);
    resumed.restore(changed);
    original.restore(state);  // goes on as `straight` did (the test above)
    // The motion compared after every step (not the states, which hold the change itself): a
    // moved rebuild reference shows as a rebuild at another step.
    bool differs = false;
    for (int k = 0; k < 100 && !differs; ++k) {
      resumed.step(config.integration.dt_s);
      original.step(config.integration.dt_s);
      differs = !trajectory_difference(resumed, original, false).empty();
    }
    EXPECT_TRUE(differs);
  }
}

bool starts_with(const std::string& text, const std::string& start) { return text.rfind(start, 0) == 0; }

std::string refusal(const StateRecord& record, const SimulationConfig& config) {
  Simulation sim(config);
  const StateRecord before = sim.state();
  try {
    sim.restore(record);
  } catch (const InvalidState& e) {
    EXPECT_EQ(difference(sim.state(), before), "") << "a refused restore changed the simulation";
    return e.what();
  }
  return "accepted";
}

// The lists a record holds were built with its skin; restored into a simulation of another skin
// (or from a record of a version that did not write it), they are rebuilt at the next step, since
// the rebuild trigger of the wider skin would take pairs beyond the narrower one for listed.
TEST(Checkpoint, ListsBuiltWithAnotherSkinAreRebuiltAtTheNextStep) {
  const SimulationConfig config = scene(1, 0.0);
  const double dt = config.integration.dt_s;
  Simulation original(config);
  for (int k = 0; k < 100; ++k) original.step(dt);
  const StateRecord record = original.state();
  auto rebuilds_in_next_step = [&](const SimulationConfig& c, const StateRecord& r) {
    Simulation sim(c);
    sim.restore(r);
    const std::uint64_t before = sim.neighbour_rebuild_count();
    sim.step(dt);
    return sim.neighbour_rebuild_count() - before;
  };
  SimulationConfig wider = config;
  wider.integration.neighbour_skin_m = 3.0 * config.integration.neighbour_skin_m;
  EXPECT_EQ(rebuilds_in_next_step(wider, record), 1u);
  StateRecord unrecorded = record;
  std::erase_if(unrecorded.fields, [](const StateField& f) { return f.name == "engine.pairs.skin_m"; });
  EXPECT_EQ(rebuilds_in_next_step(config, unrecorded), 1u);
  // With the record's own skin the run goes on as the original (here without a rebuild).
  Simulation same_skin(config);
  same_skin.restore(record);
  original.step(dt);
  same_skin.step(dt);
  EXPECT_EQ(trajectory_difference(original, same_skin), "");
  EXPECT_EQ(rebuilds_in_next_step(config, record), 0u);
}

TEST(Checkpoint, ARecordThatDoesNotFitIsRefusedNamingTheField) {
  const SimulationConfig config = scene(1, 0.0);
  Simulation sim(config);
  for (int k = 0; k < 100; ++k) sim.step(config.integration.dt_s);
  const StateRecord good = sim.state();
  ASSERT_EQ(refusal(good, config), "accepted");
  auto refused = [&](const std::function<void(StateRecord&)>& change) {
    StateRecord bad = good;
    change(bad);
    return refusal(bad, config);
  };
  EXPECT_EQ(refused([](StateRecord& r) { std::erase_if(r.fields, [](const StateField& f) { return f.name == "engine.nodes.v"; }); }),
            "state field engine.nodes.v is missing");
  EXPECT_EQ(refused([](StateRecord& r) { values_of<double>(r, "engine.nodes.v").resize(9); }),
            "state field engine.nodes.v has 3 rows, expected 60");
  EXPECT_EQ(refused([](StateRecord& r) { values_of<double>(r, "engine.spheres.x")[4] = std::numeric_limits<double>::infinity(); }),
            "state field engine.spheres.x holds inf at value 4, expected a finite number");
  EXPECT_EQ(refused([](StateRecord& r) { values_of<std::uint8_t>(r, "engine.nodes.fixed")[0] = 2; }),
            "state field engine.nodes.fixed holds 2 at row 0, expected 0 or 1");
  EXPECT_EQ(refused([](StateRecord& r) {
              auto& ids = values_of<std::uint32_t>(r, "engine.spheres.id");
              ids[1] = ids[0];
            }).substr(0, 36),
            "state field engine.spheres.id holds ");
  EXPECT_EQ(refused([](StateRecord& r) {
              auto& ids = values_of<std::uint32_t>(r, "engine.straws.id");
              std::swap(ids[0], ids[1]);
            }).substr(0, 35),
            "state field engine.straws.id holds ");
  EXPECT_EQ(refused([](StateRecord& r) { values_of<std::uint32_t>(r, "engine.pairs.ss_start")[1] = 1u << 31; }).substr(0, 59),
            "state field engine.pairs.ss_start is not a row index (expec");
  EXPECT_EQ(refused([](StateRecord& r) {
              auto& a = values_of<std::uint32_t>(r, "engine.pairs.gg_a");
              auto& b = values_of<std::uint32_t>(r, "engine.pairs.gg_b");
              ASSERT_GT(a.size(), 1u);
              std::swap(a[0], b[0]);
            }),
            "state fields engine.pairs.gg_a, gg_b are not sorted pairs a < b at row 0");
  EXPECT_EQ(refused([](StateRecord& r) {
              for (auto& f : r.fields) {
                if (f.name == "engine.steps") f.values = std::vector<double>{1.0};
              }
            }),
            "state field engine.steps does not hold uint64 values");
  EXPECT_TRUE(starts_with(refused([](StateRecord& r) { values_of<double>(r, "engine.box.oscillation")[0] = -0.01; }),
                          "state fields engine.box.oscillation*: invalid simulation config"));
}

}  // namespace
}  // namespace winnow::engine
