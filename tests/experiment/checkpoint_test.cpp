// SPDX-License-Identifier: MIT
// Checkpoints of run_experiment (experiment.hpp, "Checkpoints"): a run resumed from a checkpoint
// taken in any phase (inside the taps, settling, agitating, separating; at a sample boundary or
// inside a sample interval) ends with the result of the uninterrupted run and passes through the
// same states, bit for bit, on 1 and 2 threads; a checkpoint that does not fit (another config,
// another format, a missing, misshapen, non-finite or out-of-range field) is refused naming it;
// and the saved contact histories matter (zeroing them changes the run), so the bit-for-bit
// equality is the test of a complete state. The scene is the small preset's crop and box with a
// thinner bed and short phases (a few seconds a run).
#include "winnow/engine/state_record.hpp"
#include "winnow/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stop_token>
#include <thread>
#include <variant>

namespace winnow::experiment {
namespace {

using engine::StateField;
using engine::StateRecord;

ExperimentConfig short_run(FillMethod fill, int threads = 1) {
  ExperimentConfig c = *preset("small");
  c.settings.fill_method = fill;
  c.settings.straw_area_density_kg_per_m2 = 0.15;  // 47 straws, 188 nodes
  c.settings.grain_area_density_kg_per_m2 = 0.6;   // 133 kernels, two layers
  c.settings.box_height_m = 0.12;
  c.settings.settle_s = 0.06;     // the cap: 6 sample intervals
  c.settings.agitation_s = 0.15;  // 15, the ramp (half a period, 0.143 s) included
  c.settings.agitation_ramp_periods = 0.5;
  c.settings.duration_s = 0.2;    // 20
  c.settings.snapshot_times_s = {0.0, 0.05};
  c.settings.threads = threads;
  return c;
}

// Takes a checkpoint after every unit (units counted from `first_unit`), keeps them, and asks
// the run to stop after unit `stop_after` (with a checkpoint of where it stopped).
class Recorder final : public ExperimentObserver {
 public:
  explicit Recorder(std::uint64_t first_unit = 0, std::uint64_t stop_after = 0)
      : m_unit(first_unit), m_stop_after(stop_after) {}
  bool checkpoint_due() override {
    ++m_unit;
    if (m_stop_after > 0 && m_unit >= m_stop_after) stop.request_stop();
    return true;
  }
  bool checkpoint_on_stop() const override { return true; }
  void on_checkpoint(const StateRecord& record) override { checkpoints.push_back({m_unit, record}); }
  void on_samples(std::span<const CurvePoint> points) override { samples.insert(samples.end(), points.begin(), points.end()); }
  void on_snapshot(const engine::Snapshot& s) override { snapshot_times.push_back(s.time_s); }

  struct Taken {
    std::uint64_t unit;
    StateRecord record;
  };
  std::vector<Taken> checkpoints;
  std::vector<CurvePoint> samples;
  std::vector<double> snapshot_times;
  std::stop_source stop;

 private:
  std::uint64_t m_unit;
  std::uint64_t m_stop_after;
};

bool same_bits(const StateField& a, const StateField& b) {
  if (a.name != b.name || a.columns != b.columns || a.values.index() != b.values.index()) return false;
  return std::visit(
      [&](const auto& va) {
        const auto& vb = std::get<std::decay_t<decltype(va)>>(b.values);
        return va.size() == vb.size() && (va.empty() || std::memcmp(va.data(), vb.data(), va.size() * sizeof(va[0])) == 0);
      },
      a.values);
}

// Every field of two records, bit for bit (the first difference named).
std::string record_difference(const StateRecord& a, const StateRecord& b) {
  if (a.fields.size() != b.fields.size()) return "field counts " + std::to_string(a.fields.size()) + " and " + std::to_string(b.fields.size());
  for (std::size_t i = 0; i < a.fields.size(); ++i) {
    if (!same_bits(a.fields[i], b.fields[i])) return "field " + a.fields[i].name;
  }
  return {};
}

std::string result_difference(const ExperimentResult& a, const ExperimentResult& b) {
  if (a.curve.size() != b.curve.size()) return "curve lengths";
  for (std::size_t i = 0; i < a.curve.size(); ++i) {
    if (std::memcmp(&a.curve[i], &b.curve[i], sizeof(CurvePoint)) != 0) return "curve point " + std::to_string(i);
  }
  if (a.straw_passed.size() != b.straw_passed.size()) return "straw pass counts";
  for (std::size_t i = 0; i < a.straw_passed.size(); ++i) {
    const StrawPass &p = a.straw_passed[i], &q = b.straw_passed[i];
    if (p.t_s != q.t_s || p.position_m != q.position_m || p.axis != q.axis || p.tilt_rad != q.tilt_rad) return "straw pass " + std::to_string(i);
  }
  if (a.steps != b.steps) return "steps";
  if (a.settle_s != b.settle_s || a.settle_capped != b.settle_capped ||
      a.settle_kinetic_energy_per_body_j != b.settle_kinetic_energy_per_body_j) return "settling";
  if (std::memcmp(&a.bed, &b.bed, sizeof(BedState)) != 0) return "bed";
  if (a.released_grain_mass_kg != b.released_grain_mass_kg || a.grain_count != b.grain_count) return "grain";
  if (a.reached_stop_fraction != b.reached_stop_fraction || a.cancelled != b.cancelled) return "end";
  return {};
}

Phase phase_of(const StateRecord& r) { return static_cast<Phase>(r.scalar<std::uint8_t>("run.phase")); }

TEST(Checkpoint, ARunResumedInEveryPhaseEndsAsTheUninterruptedRunBitForBit) {
  const ValidExperiment one = validate(short_run(FillMethod::layers)).value();
  Recorder plain_observer;
  const ExperimentResult plain = run_experiment(one, static_cast<ExperimentObserver&>(plain_observer));
  // Taking checkpoints changes nothing.
  Recorder straight;
  const ExperimentResult uninterrupted = run_experiment(one, straight);
  ASSERT_EQ(result_difference(plain, uninterrupted), "");
  // The scene is what the test claims: straw and grain through the grating, grain separated.
  EXPECT_GT(uninterrupted.curve.back().fraction, 0.0);
  EXPECT_EQ(uninterrupted.curve.size(), 21u);
  ASSERT_GT(straight.checkpoints.size(), 20u);

  // One checkpoint in each phase, and two while separating.
  std::vector<std::size_t> picks;
  for (Phase phase : {Phase::settling, Phase::agitating, Phase::separating}) {
    for (std::size_t i = 1; i < straight.checkpoints.size(); ++i) {
      if (phase_of(straight.checkpoints[i].record) == phase) {
        picks.push_back(i + 1 < straight.checkpoints.size() ? i + 1 : i);
        break;
      }
    }
  }
  picks.push_back(straight.checkpoints.size() - 4);
  ASSERT_EQ(picks.size(), 4u);
  EXPECT_EQ(phase_of(straight.checkpoints[picks[0]].record), Phase::settling);
  EXPECT_EQ(phase_of(straight.checkpoints[picks[1]].record), Phase::agitating);
  EXPECT_EQ(phase_of(straight.checkpoints[picks[2]].record), Phase::separating);
  // Resumed on 2 threads (the checkpoints were taken on 1), and the first one after the release
  // on 1 as well.
  for (std::size_t pick : picks) {
    for (int threads : {1, 2}) {
      if (threads == 1 && pick != picks[2]) continue;
      SCOPED_TRACE("resumed after unit " + std::to_string(straight.checkpoints[pick].unit) + " on " +
                   std::to_string(threads) + " threads");
      const ValidExperiment config = validate(short_run(FillMethod::layers, threads)).value();
      Recorder resumed(straight.checkpoints[pick].unit);
      const ExperimentResult result = run_experiment(config, resumed, {}, &straight.checkpoints[pick].record);
      EXPECT_EQ(result_difference(result, uninterrupted), "");
      // The last state (every position, velocity, spin, history and list) is the same.
      ASSERT_FALSE(resumed.checkpoints.empty());
      EXPECT_EQ(resumed.checkpoints.back().unit, straight.checkpoints.back().unit);
      EXPECT_EQ(record_difference(resumed.checkpoints.back().record, straight.checkpoints.back().record), "");
      // The observer saw the whole curve and every snapshot once.
      EXPECT_EQ(resumed.samples.size(), uninterrupted.curve.size());
      EXPECT_EQ(resumed.snapshot_times.size(), 2u);
    }
  }
}

TEST(Checkpoint, ATappedFillResumedInsideTheTapsPassesThroughTheSameStates) {
  // Stopped after 8 tap chunks (a checkpoint of where it stopped), resumed from chunk 3.
  const ValidExperiment one = validate(short_run(FillMethod::tapped)).value();
  Recorder straight(0, 8);
  const ExperimentResult stopped = run_experiment(one, straight, straight.stop.get_token());
  EXPECT_TRUE(stopped.cancelled);
  ASSERT_GE(straight.checkpoints.size(), 8u);
  EXPECT_EQ(phase_of(straight.checkpoints.back().record), Phase::filling);
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    const ValidExperiment config = validate(short_run(FillMethod::tapped, threads)).value();
    Recorder resumed(3, 8);
    run_experiment(config, resumed, resumed.stop.get_token(), &straight.checkpoints[2].record);
    ASSERT_FALSE(resumed.checkpoints.empty());
    EXPECT_EQ(record_difference(resumed.checkpoints.back().record, straight.checkpoints.back().record), "");
  }
}

TEST(Checkpoint, ARunStoppedInsideASampleIntervalResumesFromThere) {
  // A stop at a moment of the wall clock (inside a sample interval, mostly) hands over a
  // checkpoint of that step; the run resumed from it ends as the uninterrupted one.
  const ValidExperiment one = validate(short_run(FillMethod::layers)).value();
  Recorder plain;
  const ExperimentResult uninterrupted = run_experiment(one, static_cast<ExperimentObserver&>(plain));
  for (int wait_ms : {150, 700}) {
    SCOPED_TRACE(wait_ms);
    Recorder stopping;
    std::jthread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
      stopping.stop.request_stop();
    });
    const ExperimentResult stopped = run_experiment(one, stopping, stopping.stop.get_token());
    stopper.join();
    ASSERT_TRUE(stopped.cancelled);
    ASSERT_FALSE(stopping.checkpoints.empty());
    const StateRecord& at_stop = stopping.checkpoints.back().record;
    std::printf("stopped after %.0f ms in phase %s at step %llu, %llu steps into the sample\n", 1.0 * wait_ms,
                to_string(phase_of(at_stop)), static_cast<unsigned long long>(at_stop.scalar<std::uint64_t>("engine.steps")),
                static_cast<unsigned long long>(at_stop.scalar<std::uint64_t>("run.partial_steps")));
    Recorder resumed;
    const ExperimentResult result = run_experiment(one, resumed, {}, &at_stop);
    EXPECT_EQ(result_difference(result, uninterrupted), "");
  }
}

// The checkpoint of the short run while separating with the most grain–grain contacts (contacts
// of every kind, histories in use).
StateRecord separating_checkpoint(const ValidExperiment& config) {
  Recorder r;
  run_experiment(config, r);
  std::size_t best = 0, most = 0;
  for (std::size_t i = 0; i < r.checkpoints.size(); ++i) {
    const StateRecord& c = r.checkpoints[i].record;
    if (phase_of(c) != Phase::separating) continue;
    const auto& shear = c.get<double>("engine.pairs.ss_shear", 3);
    const auto touching = static_cast<std::size_t>(std::count_if(shear.begin(), shear.end(), [](double x) { return x != 0.0; }));
    if (touching > most) best = i, most = touching;
  }
  EXPECT_GT(most, 0u) << "no grain–grain contact after the release";
  return r.checkpoints[best].record;
}

template <class T>
std::vector<T>& values_of(StateRecord& r, const std::string& name) {
  for (auto& f : r.fields) {
    if (f.name == name) return std::get<std::vector<T>>(f.values);
  }
  throw std::runtime_error("no field " + name);
}

std::string refusal(const ValidExperiment& config, const StateRecord& record) {
  Recorder r;
  try {
    run_experiment(config, r, {}, &record);
  } catch (const engine::InvalidState& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Checkpoint, ACheckpointThatDoesNotFitIsRefusedNamingWhatDiffers) {
  const ValidExperiment config = validate(short_run(FillMethod::layers)).value();
  const StateRecord good = separating_checkpoint(config);
  EXPECT_EQ(check_checkpoint(config, good).phase, Phase::separating);
  EXPECT_EQ(check_checkpoint(config, good).steps, good.scalar<std::uint64_t>("engine.steps"));

  ExperimentConfig other = short_run(FillMethod::layers);
  other.settings.seed = 2;
  EXPECT_EQ(refusal(validate(other).value(), good),
            "the checkpoint is of another experiment: settings.seed is 1 in the checkpoint, 2 in this one");
  other = short_run(FillMethod::layers);
  other.crop.straw_length_m = 0.081;
  EXPECT_NE(refusal(validate(other).value(), good).find("crop.straw_length_m is 0.08 in the checkpoint, 0.081 in this one"),
            std::string::npos);

  auto refused = [&](auto change) {
    StateRecord bad = good;
    change(bad);
    return refusal(config, bad);
  };
  EXPECT_EQ(refused([](StateRecord& r) { values_of<std::uint64_t>(r, "checkpoint.format_version")[0] = 7; }),
            "the checkpoint has format version 7, this build reads version 1");
  EXPECT_EQ(refused([](StateRecord& r) {
              std::erase_if(r.fields, [](const StateField& f) { return f.name == "engine.pairs.gg_shear"; });
            }),
            "state field engine.pairs.gg_shear is missing");
  EXPECT_NE(refused([](StateRecord& r) { values_of<double>(r, "engine.nodes.x")[7] = std::nan(""); })
                .find("state field engine.nodes.x holds nan at value 7, expected a finite number"),
            std::string::npos);
  EXPECT_NE(refused([](StateRecord& r) { values_of<std::uint32_t>(r, "engine.pairs.gg_b")[0] = 1u << 30; })
                .find("state field engine.pairs.gg_b holds 1073741824 at row 0, expected an index below"),
            std::string::npos);
  EXPECT_NE(refused([](StateRecord& r) { values_of<double>(r, "engine.spheres.v").pop_back(); })
                .find("state field engine.spheres.v has"),
            std::string::npos);
  EXPECT_NE(refused([](StateRecord& r) { values_of<std::uint32_t>(r, "engine.spheres.id")[0] = 99999; })
                .find("holds sphere 99999 that this simulation does not have"),
            std::string::npos);
  EXPECT_NE(refused([](StateRecord& r) { values_of<std::uint64_t>(r, "run.done")[0] = 21; }).find("run.done = 21"),
            std::string::npos);
  // The thread count is not part of the match: it changes no bit.
  EXPECT_EQ(refusal(validate(short_run(FillMethod::layers, 2)).value(), good), "accepted");
}

TEST(Checkpoint, TheContactHistoriesItHoldsChangeTheRun) {
  // Zeroing one kind of history (or the last pass's forces) in a checkpoint changes the resumed
  // run: the fields are read and matter, so a history left out would show as a differing run.
  // Each from the checkpoint where most of that history is in use. (Grain–grain contacts are few
  // and brief in this thin scene; tests/engine/checkpoint_test.cpp zeroes them in a dense one.)
  const ValidExperiment config = validate(short_run(FillMethod::layers)).value();
  Recorder straight;
  run_experiment(config, straight);
  auto nonzero = [](const std::vector<double>& v) {
    return static_cast<std::size_t>(std::count_if(v.begin(), v.end(), [](double x) { return x != 0.0; }));
  };
  for (const char* field : {"engine.pairs.sg_shear", "engine.pairs.gg_shear",
                            "engine.spheres.slot_shear", "engine.segments.slot_shear", "engine.nodes.force",
                            "engine.spheres.force"}) {
    SCOPED_TRACE(field);
    std::size_t best = 0, most = 0;
    for (std::size_t i = 0; i + 1 < straight.checkpoints.size(); ++i) {
      const std::size_t n = nonzero(straight.checkpoints[i].record.get<double>(field, straight.checkpoints[i].record.find(field)->columns));
      if (n > most) best = i, most = n;
    }
    ASSERT_GT(most, 0u) << "no history to lose";
    StateRecord changed = straight.checkpoints[best].record;
    auto& v = values_of<double>(changed, field);
    std::fill(v.begin(), v.end(), 0.0);
    // One unit on (the bodies the history acts on may leave the box before the end).
    Recorder r(straight.checkpoints[best].unit, straight.checkpoints[best + 1].unit);
    run_experiment(config, r, r.stop.get_token(), &changed);
    ASSERT_FALSE(r.checkpoints.empty());
    EXPECT_NE(record_difference(r.checkpoints.front().record, straight.checkpoints[best + 1].record), "")
        << "zeroing " << most << " values after unit " << straight.checkpoints[best].unit << " changed nothing";
  }
}

}  // namespace
}  // namespace winnow::experiment
