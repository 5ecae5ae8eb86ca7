// SPDX-License-Identifier: MIT
#include "winnow/server/request_mapping.hpp"

#include "winnow/config/experiment_json.hpp"
#include "winnow/config/untrusted_text.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace winnow::server {

using nlohmann::json;
using config::shown;

namespace {

std::string preset_list() {
  std::string names;
  for (const auto& n : experiment::preset_names()) names += (names.empty() ? "" : ", ") + n;
  return names;
}

void add(std::vector<std::string>& errors, const std::vector<engine::ConfigError>& found) {
  for (const auto& e : found) errors.push_back(e.message());
}

}  // namespace

int job_threads(const json& request, const ServerConfig& limits) {
  int threads = limits.threads_per_job;
  if (auto s = request.find("settings"); s != request.end() && s->contains("threads") && (*s)["threads"].is_number_integer()) {
    threads = std::clamp((*s)["threads"].get<int>(), 1, limits.threads_per_job);
  }
  return threads;
}

JobPlan job_plan(const experiment::ValidExperiment& valid) {
  const auto& s = valid.settings();
  const experiment::BodyCount count = experiment::body_count(valid);
  JobPlan plan;
  plan.kernels = count.kernels;
  plan.straws = count.straws;
  plan.segments = count.straws * (count.nodes_per_straw > 0 ? count.nodes_per_straw - 1 : 0);
  const double taps = s.fill_method == experiment::FillMethod::tapped ? experiment::tap_duration_s() : 0.0;
  plan.simulated_s = taps + s.settle_s + s.agitation_s + s.duration_s;
  plan.dt_s = experiment::time_step(valid).dt_s;
  plan.steps = std::ceil(plan.simulated_s / plan.dt_s);
  return plan;
}

Resolution resolve_request(const json& request, const std::map<std::string, json>& crop_sets,
                           const ServerConfig& limits) {
  Resolution out;
  const std::string set_id = request.value("crop_set_id", std::string());
  const json* set = nullptr;
  if (!set_id.empty()) {
    const auto it = crop_sets.find(set_id);
    if (it == crop_sets.end()) {
      out.errors.push_back("crop_set_id = \"" + shown(set_id) + "\": unknown crop set");
      return out;
    }
    set = &it->second;
  }
  // The preset under the job: the request's, else its crop set's (a set made over "small" means
  // a small job: issue 12), else none, and then every field must be given.
  out.preset = request.value("preset", std::string());
  const std::string set_preset = set ? set->value("preset", std::string()) : std::string();
  if (out.preset.empty() && !set_preset.empty()) {
    out.preset = set_preset;
    out.preset_from = set_id;
  }
  std::optional<experiment::ExperimentConfig> base;
  if (!out.preset.empty()) {
    base = experiment::preset(out.preset);
    if (!base) {
      out.errors.push_back((out.preset_from.empty() ? "preset" : "crop set \"" + shown(set_id) + "\" preset") + " = \"" +
                           shown(out.preset) + "\": unknown preset (known: " + preset_list() + ")");
      return out;
    }
  }
  experiment::ExperimentConfig resolved = base.value_or(experiment::ExperimentConfig{});
  std::vector<engine::ConfigError> problems;
  const bool strict = !base;
  std::vector<engine::ConfigError> found;  // with strict: the absent fields, told in one line below
  if (set) {
    experiment::CropParameters set_base = resolved.crop;
    if (!set_preset.empty()) {
      const auto p = experiment::preset(set_preset);
      if (!p) {
        out.errors.push_back("crop set \"" + shown(set_id) + "\" preset = \"" + shown(set_preset) + "\": unknown preset");
        return out;
      }
      set_base = p->crop;
    }
    // A set without a preset, under a job without one, gives every crop field itself.
    resolved.crop = config::crop_from_json(set->value("crop", json::object()), strict ? nullptr : &set_base,
                                         "crop_set[" + shown(set_id) + "].crop", found);
  }
  const experiment::CropParameters crop_base = resolved.crop;
  const experiment::ExperimentSettings settings_base = resolved.settings;
  // Without a preset every field is required (the crop set, when named, supplies the crop's), and
  // the absent ones are told in one line, not one each.
  resolved.crop = config::crop_from_json(request.value("crop", json::object()), strict && !set ? nullptr : &crop_base,
                                         "crop", found);
  resolved.settings = config::settings_from_json(request.value("settings", json::object()),
                                                 strict ? nullptr : &settings_base, "settings", found);
  std::vector<std::string> missing;
  const json request_crop = request.value("crop", json::object());
  for (auto& e : found) {
    if (e.value == "(missing)") {
      // A crop field the set lacks may come inline with the request.
      const std::string name = e.field.substr(e.field.rfind('.') + 1);
      if (e.field.starts_with("crop_set[") && request_crop.is_object() && request_crop.contains(name)) continue;
      missing.push_back(e.field);
    } else {
      problems.push_back(std::move(e));
    }
  }
  if (!missing.empty()) {
    std::string some;
    for (std::size_t i = 0; i < std::min<std::size_t>(missing.size(), 3); ++i) some += (i ? ", " : "") + missing[i];
    out.errors.push_back("preset: none named" + (set ? " (nor by crop set \"" + shown(set_id) + "\")" : std::string()) +
                         ", so every field is required, and " + std::to_string(missing.size()) + " are missing (" +
                         some + (missing.size() > 3 ? ", …" : "") + "): name a preset (" + preset_list() +
                         ") or give them all");
  }
  add(out.errors, problems);
  if (!out.errors.empty()) return out;

  resolved.settings.threads = job_threads(request, limits);
  // The body limit goes into validate(): it lays the straw fill, which must not happen for a job
  // over the limit (seconds to minutes on the main thread).
  const experiment::BodyLimit body_limit{
      static_cast<std::size_t>(std::clamp(limits.max_bodies, 0.0, 1e15)), "this server's max_bodies"};
  experiment::Validation validation = experiment::validate(std::move(resolved), body_limit);
  add(out.errors, validation.errors());
  if (!out.errors.empty()) return out;

  // The server's limits: a valid but absurd job must not occupy a worker for days or eat memory.
  using experiment::number_text;
  const experiment::ValidExperiment& valid = validation.value();
  const auto& s = valid.settings();
  const JobPlan plan = job_plan(valid);
  const double simulated = s.settle_s + s.agitation_s + s.duration_s;
  if (simulated > limits.max_simulated_s) {
    out.errors.push_back("settings.duration_s: settle_s + agitation_s + duration_s = " + number_text(simulated) +
                         " s exceeds this server's max_simulated_s = " + number_text(limits.max_simulated_s) + " s");
  }
  const experiment::BodyCount count = experiment::body_count(valid);  // within max_bodies (validate())
  // The step budget: a valid but tiny dt_s makes any simulated time a job of years. The count is
  // an upper bound of what run_experiment steps (the settling may end before settle_s).
  if (!(plan.steps <= limits.max_steps)) {
    out.errors.push_back("settings.dt_s = " + number_text(s.dt_s) + " s: the time step " + number_text(plan.dt_s) +
                         " s over " + number_text(plan.simulated_s) + " s simulated (taps, settle_s, agitation_s, "
                         "duration_s) is " + number_text(plan.steps) + " steps, over this server's max_steps = " +
                         number_text(limits.max_steps) + " (a larger dt_s, 0 = the engine's choice, or a shorter run)");
  }
  // Snapshots are held in memory until the job is archived.
  if (s.snapshot_times_s.size() > limits.max_snapshots) {
    out.errors.push_back("settings.snapshot_times_s: " + std::to_string(s.snapshot_times_s.size()) +
                         " snapshots, at most " + std::to_string(limits.max_snapshots) + " (this server's max_snapshots)");
  } else {
    const double snapshot_bytes = 32.0 * static_cast<double>(count.kernels) +
                                  24.0 * static_cast<double>(count.straws * count.nodes_per_straw) +
                                  8.0 * static_cast<double>(count.straws + 1) + 16.0;
    const double total = snapshot_bytes * static_cast<double>(s.snapshot_times_s.size());
    if (total > limits.max_snapshot_bytes) {
      out.errors.push_back("settings.snapshot_times_s: " + std::to_string(s.snapshot_times_s.size()) +
                           " snapshots of " + number_text(snapshot_bytes) + " bytes each (" +
                           std::to_string(count.kernels) + " grains, " + std::to_string(count.straws) +
                           " straws) are " + number_text(total) + " bytes, over this server's max_snapshot_bytes = " +
                           number_text(limits.max_snapshot_bytes));
    }
  }
  if (!out.errors.empty()) return out;
  out.experiment = std::move(validation).value();
  return out;
}

}  // namespace winnow::server
