// SPDX-License-Identifier: MIT
// winnow-checkpoint-cost: what a checkpoint of an experiment costs (README "Checkpoints"), without
// running it to the end: runs the experiment (default: the default preset) for a few sample
// intervals, takes a checkpoint after each, and prints the bytes, the time to gather the state,
// to write it (tmp, seal, fsync, rename) and to read it back and resume (scene, restore).
#include "winnow/archive/checkpoint.hpp"
#include "winnow/experiment/experiment.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>

namespace {

using clock_type = std::chrono::steady_clock;
double ms_since(clock_type::time_point t) { return 1e3 * std::chrono::duration<double>(clock_type::now() - t).count(); }

class Measure final : public winnow::experiment::ExperimentObserver {
 public:
  Measure(std::filesystem::path file, int units) : m_file(std::move(file)), m_units(units) {}
  bool checkpoint_due() override {
    m_asked = clock_type::now();
    return true;
  }
  void on_checkpoint(const winnow::engine::StateRecord& record) override {
    const double gather_ms = ms_since(m_asked);
    const auto start = clock_type::now();
    const auto bytes = winnow::archive::write_checkpoint(m_file, record);
    std::printf("checkpoint %d: step %llu, %zu fields, %.2f MB, gather %.1f ms, write %.1f ms\n", ++m_taken,
                static_cast<unsigned long long>(record.scalar<std::uint64_t>("engine.steps")), record.fields.size(),
                1e-6 * static_cast<double>(bytes), gather_ms, ms_since(start));
    std::fflush(stdout);
    if (m_taken >= m_units) stop.request_stop();
  }
  std::stop_source stop;

 private:
  std::filesystem::path m_file;
  int m_units;
  int m_taken = 0;
  clock_type::time_point m_asked;
};

// Resumes and stops at once (after the restore, before a step).
class StopAtOnce final : public winnow::experiment::ExperimentObserver {};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"winnow-checkpoint-cost: bytes and milliseconds of an experiment's checkpoint"};
  std::string preset = "default", file = "checkpoint-cost.ckpt";
  int units = 3;
  app.add_option("--preset", preset, "experiment preset")->capture_default_str();
  app.add_option("--units", units, "checkpoints to take (one per sample interval)")->capture_default_str();
  app.add_option("--file", file, "checkpoint file")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const auto config = winnow::experiment::preset(preset);
  if (!config) return 2;
  auto start = clock_type::now();
  const auto checked = winnow::experiment::validate(*config).value();
  const auto body = winnow::experiment::body_count(*config);
  std::printf("%s: %zu straws x %zu nodes + %zu kernels; validate %.0f ms\n", preset.c_str(), body.straws,
              body.nodes_per_straw, body.kernels, ms_since(start));
  Measure measure(file, units);
  start = clock_type::now();
  winnow::experiment::run_experiment(checked, measure, measure.stop.get_token());
  std::printf("ran %d sample intervals in %.0f ms\n", units, ms_since(start));
  start = clock_type::now();
  const auto record = winnow::archive::read_checkpoint(file);
  const double read_ms = ms_since(start);
  start = clock_type::now();
  std::stop_source stopped;
  stopped.request_stop();
  StopAtOnce none;
  winnow::experiment::run_experiment(checked, none, stopped.get_token(), &record);
  std::printf("read %.1f ms; resume (scene laid, bodies built, state restored) %.0f ms\n", read_ms, ms_since(start));
  std::filesystem::remove(file);
  return 0;
}
