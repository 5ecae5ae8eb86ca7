// SPDX-License-Identifier: MIT
// The decoding paths under mutation (issue 10, "a fuzz harness under ASan/UBSan"), run by ctest
// (label fuzz) and, for its sanitizers, under the asan preset:
//   json     JSON → experiment: config::experiment_from_json of a job or experiment document, and
//            config::crop_from_json of a crop set (winnow-run, the client's job files, the journal);
//   job      JSON → IDL → JSON → experiment: msg::from_json of a job document into a JobRequest
//            (the client), then the server's Admission::check (string checks, msg::to_json,
//            resolve_request, the server's limits) — what winnowd does with a sample;
//   idl      IDL → JSON → experiment: a JobRequest (and a CropParameterSet) with random members
//            present, random values, through Admission as above.
// The inputs start from the real examples (examples/jobs/*.json, examples/experiments/*.json)
// and mutate them: values replaced by extremes (NaN, ±Inf, ±1e308, 0, −0, negatives, integers
// past 2⁶³ and 2⁶⁴), by wrong types, by strings that are not UTF-8; keys removed, duplicated,
// added (some not UTF-8); deep nesting (up to 200 000 levels); arrays of 1001 and 10⁶ elements;
// the text itself cut or given bad bytes. Every input must end in one of two ways:
//   - a clean rejection: ConfigErrors / a rejected verdict (or, for text, nlohmann's parse_error),
//     every message valid UTF-8 and naming a field (it begins with a field path);
//   - a valid experiment, whose journal form (config::to_json) decodes again to the same JSON
//     (a server restart reads it back from the journal).
// Anything else — another exception, a crash, a sanitizer report — fails. Prints a JSON summary.
//   decode_fuzz [INPUTS] [SEED]      (defaults 3000, 1; $WINNOW_FUZZ_INPUTS overrides INPUTS)
#include "admission.hpp"

#include "winnow/config/experiment_json.hpp"
#include "winnow/config/untrusted_text.hpp"
#include "winnow/engine/simulation.hpp"
#include "winnow/experiment/experiment.hpp"
#include "winnow/msg/idl_fields.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/server/server_config.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <sys/resource.h>

using nlohmann::json;
namespace fs = std::filesystem;
namespace msg = winnow::msg;

namespace {

std::mt19937_64 rng;
bool trace = false;  // $WINNOW_FUZZ_TRACE: each input's number and request on stderr

std::size_t pick(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); }
bool chance(double p) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng) < p; }

const std::vector<std::string> bad_utf8 = {"\xe9", "x\x80y", "ab\xe2\x82", "\xc0\xaf", "\xed\xa0\x80",
                                           "\xf4\x90\x80\x80", "\xff", "\xf0\x9f\x98"};

std::string bad_text() { return "v" + bad_utf8[pick(bad_utf8.size())]; }

/// A value of the mutation pool: extremes of every numeric kind, wrong types, bad text.
json extreme() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  switch (pick(30)) {
    case 0: return std::nan("");
    case 1: return inf;
    case 2: return -inf;
    case 3: return 1e308;
    case 4: return -1e308;
    case 5: return 0;
    case 6: return -0.0;
    case 7: return -1;
    case 8: return 5e-324;
    case 9: return 1e-308;
    case 10: return std::numeric_limits<std::int64_t>::max();
    case 11: return std::numeric_limits<std::int64_t>::min();
    case 12: return std::numeric_limits<std::uint64_t>::max();
    case 13: return 1.8446744073709552e19;  // 2⁶⁴ as a double
    case 14: return 9.3e18;                 // past INT64_MAX as a double
    case 15: return 2147483648;             // 2³¹
    case 16: return -2147483649LL;
    case 17: return 0.5;
    case 18: return "";
    case 19: return bad_text();
    case 20: return true;
    case 21: return nullptr;
    case 22: return json::array();
    case 23: return json::object();
    case 24: return json::array({1, 2});
    case 25: return "huge";
    case 26: return std::string(247 + pick(11), 'x');
    case 27: return 1e-12;
    case 28: return 1e9;
    default: return -1e-3;
  }
}

/// Nested arrays or objects, `depth` levels (built without recursion).
json nested(std::size_t depth) {
  json value = 1;
  const bool objects = chance(0.5);
  for (std::size_t i = 0; i < depth; ++i) {
    json outer = objects ? json::object() : json::array();
    if (objects) {
      outer["k"] = std::move(value);
    } else {
      outer.push_back(std::move(value));
    }
    value = std::move(outer);
  }
  return value;
}

json big_array(std::size_t n) {
  json a = json::array();
  const bool bad = chance(0.3);
  for (std::size_t i = 0; i < n; ++i) a.push_back(bad && i % 7 == 3 ? std::nan("") : static_cast<double>(i) * 1e-3);
  return a;
}

/// Every node of a document (objects and arrays), with the path to it, for a random pick.
void nodes(json& value, std::vector<json*>& out) {
  std::vector<json*> stack{&value};
  while (!stack.empty()) {
    json* v = stack.back();
    stack.pop_back();
    out.push_back(v);
    if (v->is_structured() && out.size() < 4096) {
      for (auto& child : *v) stack.push_back(&child);
    }
  }
}

/// One mutation of the tree.
void mutate(json& doc) {
  std::vector<json*> all;
  nodes(doc, all);
  json& at = *all[pick(all.size())];
  switch (pick(10)) {
    case 0:
    case 1:
    case 2: at = extreme(); break;
    case 3:
      if (at.is_object() && !at.empty()) {
        auto it = at.begin();
        std::advance(it, static_cast<long>(pick(at.size())));
        const std::string key = it.key();
        at.erase(key);
      }
      break;
    case 4:
      if (at.is_object()) at[chance(0.5) ? bad_text() : "no_such_field"] = extreme();
      break;
    case 5: at = nested(chance(0.2) ? 200000 : 1 + pick(64)); break;
    case 6: at = big_array(chance(0.05) ? 1000000 : 1001); break;
    case 7: at = json::array(); break;
    case 8:
      if (at.is_number()) at = at.get<double>() * (chance(0.5) ? (chance(0.5) ? 1e6 : 1e-6) : -1.0);
      break;
    default:
      if (at.is_string()) at = at.get<std::string>() + bad_text();
      break;
  }
}

/// A message is clean when it is UTF-8 and begins with the field it is about: a path (or a key,
/// shown) up to " = " or ": " (resolve_request's crop set errors begin "crop set \"<id>\"").
bool names_a_field(const std::string& message) {
  if (winnow::config::first_invalid_utf8(message)) return false;
  if (message.rfind("crop set \"", 0) == 0) return true;
  const std::size_t end = std::min(message.find(" = "), message.find(": "));
  return end != std::string::npos && end > 0 && message.substr(0, end).find(' ') == std::string::npos;
}

struct Tally {
  std::map<std::string, std::map<std::string, long>> outcomes;  // path → outcome → count
  std::vector<std::string> failures;
  void fail(const std::string& path, const std::string& what) {
    ++outcomes[path]["FAILED"];
    if (failures.size() < 20) failures.push_back(path + ": " + winnow::config::shown(what, 600));
  }
};

/// A valid experiment's journal form must decode to itself (the server's recovery reads it).
void check_round_trip(Tally& tally, const std::string& path, const winnow::experiment::ValidExperiment& valid) {
  const json stored = winnow::config::to_json(valid.config());
  try {
    const json again = winnow::config::to_json(winnow::config::experiment_from_json(json::parse(stored.dump())).config());
    if (again != stored) tally.fail(path, "journal form does not decode to itself: " + stored.dump());
  } catch (const std::exception& e) {
    tally.fail(path, std::string("a valid experiment's journal form is refused: ") + e.what());
  }
}

constexpr std::size_t max_built_bodies = 5000;

/// A valid experiment must be buildable within what its body count costs: its scene, the grain
/// layer released on top of the fill and two steps of the engine. A 1 µm kernel passed every
/// check and then asked 15 GB for the grain layer's lattice (test bus_fuzz, seed 1): under the
/// address-space cap main() sets, such a request ends here as std::bad_alloc.
void check_builds(Tally& tally, const std::string& path, const winnow::experiment::ValidExperiment& valid) {
  // The server's max_bodies here (main): the default experiment laid, built and stepped takes
  // 10 s, and winnow-run's json path (no body limit) lets it through.
  if (winnow::experiment::body_count(valid).bodies() > max_built_bodies) return;
  try {
    winnow::engine::SimulationConfig scene = winnow::experiment::initial_scene(valid);
    const double dt_s = scene.integration.dt_s;
    double top = 0.0;
    for (const auto& straw : scene.straws) {
      for (const auto& node : straw.nodes) top = std::max(top, node.z());
    }
    winnow::engine::Simulation sim(std::move(scene));
    sim.add_spheres(winnow::experiment::grain_release(valid, top));
    sim.step(dt_s);
    sim.step(dt_s);
    ++tally.outcomes[path]["built"];
  } catch (const std::exception& e) {
    tally.fail(path, std::string("a valid experiment does not build: ") + e.what() + ": " +
                         winnow::config::to_json(valid.config()).dump(-1, ' ', false, json::error_handler_t::replace));
  }
}

void json_path(Tally& tally, const json& doc) {
  const std::string path = "json";
  try {
    const auto valid = winnow::config::experiment_from_json(doc);
    ++tally.outcomes[path]["valid"];
    check_round_trip(tally, path, valid);
    check_builds(tally, path, valid);
  } catch (const winnow::config::ConfigErrors& e) {
    for (const auto& error : e.errors()) {
      if (error.field.empty() || !names_a_field(error.message())) return tally.fail(path, "unclean error: " + error.message());
    }
    ++tally.outcomes[path]["rejected"];
  } catch (const std::exception& e) {
    tally.fail(path, std::string("not a clean rejection: ") + e.what());
  }
  // The same object as a crop set's crop (the crop_set command's file).
  if (doc.is_object() && doc.contains("crop")) {
    std::vector<winnow::engine::ConfigError> errors;
    try {
      const auto base = *winnow::experiment::preset("small");
      (void)winnow::config::crop_from_json(doc["crop"], &base.crop, "crop", errors);
      for (const auto& error : errors) {
        if (!names_a_field(error.message())) return tally.fail("crop set", "unclean error: " + error.message());
      }
      ++tally.outcomes["crop set"][errors.empty() ? "parsed" : "rejected"];
    } catch (const std::exception& e) {
      tally.fail("crop set", std::string("not a clean rejection: ") + e.what());
    }
  }
}

/// The server's admission of one request (the verdict of winnowd's main loop for the sample).
void admit(Tally& tally, const std::string& path, winnow::server::Admission& admission, const msg::JobRequest& request) {
  if (trace) std::cerr << msg::to_json(request).dump(-1, ' ', false, json::error_handler_t::replace).substr(0, 3000) << "\n";
  try {
    auto verdict = admission.check(request, "", [](const std::string&) { return false; });
    if (verdict.kind == winnow::server::Verdict::Kind::wait) {
      auto later = admission.check_waiting(true);  // crop_set_wait_s = 0: the wait is over
      if (later.size() != 1) return tally.fail(path, "a waiting request came back " + std::to_string(later.size()) + " times");
      verdict = std::move(later.front());
    }
    switch (verdict.kind) {
      case winnow::server::Verdict::Kind::reject:
        if (!names_a_field(verdict.reason)) return tally.fail(path, "unclean rejection: " + verdict.reason);
        // The reason travels in a JobStatus and is printed by the client's --json.
        (void)json(verdict.reason).dump();
        ++tally.outcomes[path]["rejected"];
        return;
      case winnow::server::Verdict::Kind::admit:
        if (!verdict.config) return tally.fail(path, "admitted without a config");
        (void)verdict.request.dump();  // journalled as text
        ++tally.outcomes[path]["valid"];
        check_round_trip(tally, path, *verdict.config);
        return check_builds(tally, path, *verdict.config);
      default: return tally.fail(path, "neither rejected nor admitted");
    }
  } catch (const std::exception& e) {
    tally.fail(path, std::string("not a clean rejection: ") + e.what());
  }
}

void job_path(Tally& tally, winnow::server::Admission& admission, const json& doc, std::size_t n) {
  winnow::dds::Sample<msg::JobRequest> request;
  std::vector<msg::FieldProblem> problems;
  try {
    msg::from_json(doc, *request, problems);
  } catch (const std::exception& e) {
    return tally.fail("job", std::string("msg::from_json threw: ") + e.what());
  }
  if (!problems.empty()) {
    // The client refuses the file (it prints the problems): each must name its field.
    for (const auto& p : problems) {
      if (!names_a_field(p.message())) return tally.fail("job", "unclean problem: " + p.message());
    }
    ++tally.outcomes["job"]["rejected by the client"];
    return;
  }
  msg::assign(request->job_id, "fuzz-" + std::to_string(n));
  if (request->owner == nullptr) msg::assign(request->owner, "fuzz");
  if (request->preset == nullptr) msg::assign(request->preset, "");
  if (request->crop_set_id == nullptr) msg::assign(request->crop_set_id, "");
  admit(tally, "job", admission, *request);
}

// ------------------------------------------------------------------------- random IDL samples

/// A value near the small preset's (`typical`), or from the extremes.
double number_like(double typical) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double pool[] = {std::nan(""), inf, -inf, 1e308, -1e308, 0.0, -0.0, -1.0, 5e-324, 1e-12, 1e9};
  if (chance(0.75)) return typical * (chance(0.8) ? 1.0 : std::exp(std::uniform_real_distribution<double>(-3, 3)(rng)));
  return pool[pick(std::size(pool))];
}

char* dds_string(const std::string& s) {
  char* out = nullptr;
  msg::assign(out, s);
  return out;
}

std::string enum_text() {
  const char* names[] = {"none", "uniform", "normal", "walls", "periodic", "hertz", "linear",
                         "restitution", "local", "layers", "tapped", "", "sideways"};
  if (chance(0.15)) return bad_text();
  return names[pick(std::size(names))];
}

/// Fills a zeroed CropProperties or ExperimentSettings: each @optional member present with
/// probability `p`, its value typical (the small preset's) or extreme.
template <class S>
void random_members(S& s, const json& typical, double p) {
  msg::visit_fields(s, [&](const char* name, auto*& member) {
    using V = std::remove_cvref_t<decltype(*member)>;
    if (!chance(p)) return;
    const json t = typical.contains(name) ? typical[name] : json();
    if constexpr (std::is_same_v<V, char>) {
      member = dds_string(t.is_string() && chance(0.6) ? t.get<std::string>() : enum_text());
    } else if constexpr (std::is_same_v<V, dds_sequence_double>) {
      const std::size_t sizes[] = {0, 1, 3, 1001, 1000000};
      const std::size_t n = sizes[pick(chance(0.99) ? 4 : 5)];
      member = static_cast<dds_sequence_double*>(dds_alloc(sizeof(dds_sequence_double)));
      member->_buffer = static_cast<double*>(dds_alloc(sizeof(double) * std::max<std::size_t>(n, 1)));
      member->_length = member->_maximum = static_cast<std::uint32_t>(n);
      member->_release = true;
      for (std::size_t i = 0; i < n; ++i) member->_buffer[i] = number_like(0.01 * static_cast<double>(i % 5));
    } else {
      member = static_cast<V*>(dds_alloc(sizeof(V)));
      if constexpr (std::is_floating_point_v<V>) {
        *member = number_like(t.is_number() ? t.get<double>() : 1.0);
      } else {
        const V pool[] = {0, 1, 2, 3, 8, 64, 65, std::numeric_limits<V>::max(), std::numeric_limits<V>::min(),
                          static_cast<V>(t.is_number_integer() ? t.get<long long>() : 1)};
        *member = pool[pick(std::size(pool))];
      }
    }
  });
}

void idl_path(Tally& tally, winnow::server::Admission& admission, const json& small, std::size_t n) {
  // A crop set first (as handle_crop_set stores it), which the request may name.
  {
    winnow::dds::Sample<msg::CropParameterSet> set;
    set->set_id = dds_string(chance(0.9) ? "fuzz-set" : bad_text());
    set->preset = dds_string(chance(0.7) ? "small" : (chance(0.5) ? "huge" : bad_text()));
    set->description = dds_string(chance(0.9) ? "a set" : std::string(1000000, 'd'));
    random_members(set->crop, small["crop"], 0.1);
    std::string problem;
    try {
      if (!admission.store_crop_set(*set, problem) && !names_a_field(problem)) {
        tally.fail("idl crop set", "unclean problem: " + problem);
      }
    } catch (const std::exception& e) {
      tally.fail("idl crop set", std::string("store_crop_set threw: ") + e.what());
    }
  }
  winnow::dds::Sample<msg::JobRequest> request;
  const std::string ids[] = {"fuzz-idl-" + std::to_string(n), "", "." + std::to_string(n), "a/" + std::to_string(n),
                             std::string(240 + pick(20), 'i') + std::to_string(n), "fuzz-" + bad_text()};
  request->job_id = dds_string(chance(0.8) ? ids[0] : ids[pick(std::size(ids))]);
  const std::string presets[] = {"small", "", "default", "huge", bad_text(), std::string(300, 'p')};
  request->preset = dds_string(chance(0.8) ? "small" : presets[pick(std::size(presets))]);
  const std::string sets[] = {"", "fuzz-set", "no-such-set", bad_text()};
  request->crop_set_id = dds_string(sets[chance(0.7) ? 0 : pick(std::size(sets))]);
  request->owner = dds_string(chance(0.9) ? "fuzz" : (chance(0.5) ? bad_text() : std::string(1000000, 'o')));
  request->priority = static_cast<std::int32_t>(chance(0.5) ? 0 : static_cast<std::int32_t>(rng()));
  request->submitted_unix_ns = static_cast<std::int64_t>(rng());
  random_members(request->crop, small["crop"], 0.08);
  random_members(request->settings, small["settings"], 0.08);
  admit(tally, "idl", admission, *request);
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  return json::parse(in);
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t inputs = argc > 1 ? std::stoul(argv[1]) : 3000;
  if (const char* env = std::getenv("WINNOW_FUZZ_INPUTS"); env && *env) inputs = std::stoul(env);
  const std::uint64_t seed = argc > 2 ? std::stoull(argv[2]) : 1;
  rng.seed(seed);
  const fs::path source = WINNOW_SOURCE_DIR;
  std::vector<json> seeds;
  for (const char* folder : {"examples/jobs", "examples/experiments"}) {
    for (const auto& entry : fs::directory_iterator(source / folder)) {
      if (entry.path().extension() == ".json") seeds.push_back(read_json(entry.path()));
    }
  }
  const json small = read_json(source / "examples/experiments/small.json");

  // The server's default limits, but for max_bodies: 5000 (both presets' bodies are below it)
  // keeps the straw fill that validate() lays for each valid input to milliseconds. A crop set
  // arrives at once or never (crop_set_wait_s = 0).
  winnow::server::ServerConfig limits;
  limits.archive_dir = fs::temp_directory_path();
  limits.crop_set_wait_s = 0.0;
  limits.max_bodies = max_built_bodies;
  winnow::server::Admission admission(limits);

#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  // A request that passes every check but asks for gigabytes fails check_builds as bad_alloc,
  // here as on a server, instead of swapping the host (the sanitizers reserve terabytes of address
  // space for their shadow: no cap there). 4 GiB is 50 times this run's peak (80 MB, 3 000 inputs).
  const rlimit cap{4ULL << 30, 4ULL << 30};
  (void)setrlimit(RLIMIT_AS, &cap);
#endif
  Tally tally;
  const auto start = std::chrono::steady_clock::now();
  trace = std::getenv("WINNOW_FUZZ_TRACE") != nullptr;
  double slowest_s = 0.0;
  std::size_t slowest = 0;
  for (std::size_t n = 0; n < inputs; ++n) {
    const auto input_start = std::chrono::steady_clock::now();
    if (trace) std::cerr << "input " << n << "\n";
    switch (n % 4) {
      case 0:
      case 1: {  // a mutated example, through both JSON paths
        json doc = seeds[pick(seeds.size())];
        const std::size_t mutations = 1 + pick(4);
        for (std::size_t m = 0; m < mutations; ++m) mutate(doc);
        json_path(tally, doc);
        job_path(tally, admission, doc, n);
        break;
      }
      case 2: {  // the text itself: a duplicated key, a cut, a bad byte
        std::string text = seeds[pick(seeds.size())].dump();
        const std::size_t at = 1 + pick(text.size() - 1);
        switch (pick(3)) {
          case 0: text.insert(1, "\"preset\": \"huge\", "); break;  // the later duplicate wins in nlohmann
          case 1: text.resize(at); break;
          default: text.insert(at, bad_utf8[pick(bad_utf8.size())]); break;
        }
        json doc;
        try {
          doc = json::parse(text);
        } catch (const json::parse_error&) {
          ++tally.outcomes["text"]["rejected by the parser"];
          break;
        } catch (const std::exception& e) {
          tally.fail("text", std::string("json::parse threw: ") + e.what());
          break;
        }
        ++tally.outcomes["text"]["parsed"];
        json_path(tally, doc);
        job_path(tally, admission, doc, n);
        break;
      }
      default: idl_path(tally, admission, small, n);
    }
    const double input_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - input_start).count();
    if (input_s > slowest_s) {
      slowest_s = input_s;
      slowest = n;
    }
    if (input_s > 1.0) std::cerr << "input " << n << " took " << input_s << " s\n";
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const json summary{{"inputs", inputs}, {"seed", seed}, {"seconds", seconds},
                     {"slowest_input", {{"index", slowest}, {"seconds", slowest_s}}}, {"outcomes", tally.outcomes},
                     {"failures", tally.failures}};
  std::cout << summary.dump(1) << "\n";
  return tally.failures.empty() ? 0 : 1;
}
