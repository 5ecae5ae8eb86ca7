// SPDX-License-Identifier: MIT
// sweep and analyse: a design run as jobs, and the sensitivity analysis of its table.
#include "study_commands.hpp"

#include "exit_codes.hpp"
#include "job_batch.hpp"
#include "job_document.hpp"
#include "text_format.hpp"
#include "winnow/analysis/curve_fit.hpp"
#include "winnow/analysis/design.hpp"
#include "winnow/analysis/regression.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>

namespace winnow::client {

using nlohmann::json;

namespace {

analysis::Design design_from_json(const json& d, std::vector<std::string>& errors) {
  analysis::Design design;
  const std::string kind = d.value("kind", "full_factorial");
  if (kind == "full_factorial") design.kind = analysis::DesignKind::full_factorial;
  else if (kind == "fractional_factorial") design.kind = analysis::DesignKind::fractional_factorial;
  else if (kind == "plackett_burman") design.kind = analysis::DesignKind::plackett_burman;
  else if (kind == "latin_hypercube") design.kind = analysis::DesignKind::latin_hypercube;
  else errors.push_back("design.kind = " + kind + ": expected full_factorial, fractional_factorial, plackett_burman or latin_hypercube");
  for (const auto& f : d.value("factors", json::array())) {
    analysis::Factor factor;
    factor.name = f.value("name", "");
    factor.low = f.value("low", 0.0);
    factor.high = f.value("high", 1.0);
    factor.levels = f.value("levels", 2);
    design.factors.push_back(factor);
  }
  design.generators = d.value("generators", std::vector<std::string>{});
  design.run_count = d.value("run_count", 0);
  design.lhs_centred = d.value("lhs_centred", false);
  design.seed = d.value("seed", std::uint64_t{1});
  design.centre_points = d.value("centre_points", 0);
  design.replicates = d.value("replicates", 1);
  design.base_seed = d.value("base_seed", std::uint64_t{1});
  for (const auto& e : analysis::design_errors(design)) errors.push_back(e);
  return design;
}

constexpr const char* table_responses[] = {"a", "b", "r2", "t80_fit_s", "t80_raw_s"};

}  // namespace

// A run that failed, or a response it lacks (t_0.8 of a curve that never got there), counts as
// missing, not as data (analysis/replicates.hpp).
json replicate_table(const std::vector<analysis::DesignRun>& runs, const std::vector<json>& fits) {
  std::map<std::pair<bool, std::size_t>, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < runs.size(); ++i) groups[{runs[i].centre, runs[i].point}].push_back(i);
  json table = json::array();
  for (const auto& [key, members] : groups) {
    const auto& first = runs[members.front()];
    json row{{"point", first.point}, {"centre", first.centre}, {"values", first.values}, {"seeds", members.size()}};
    for (const char* name : table_responses) {
      std::vector<double> values;
      for (const std::size_t i : members) {
        const json& f = fits[i];
        values.push_back(f.is_object() && f.contains(name) && f[name].is_number() ? f[name].get<double>()
                                                                                  : std::nan(""));
      }
      row[name] = replicate_json(values);
    }
    table.push_back(row);
  }
  return table;
}

int sweep(const Options& options, const std::string& design_file, const std::string& output, bool as_json) {
  std::vector<std::string> errors;
  auto file = read_json_file(design_file, errors);
  analysis::Design design;
  std::vector<analysis::DesignRun> runs;
  if (file) {
    if (!file->is_object() || !file->contains("design")) errors.push_back(design_file + ": expected {\"design\": {…}, \"base\": {job document}}");
    else design = design_from_json((*file)["design"], errors);
    if (errors.empty()) runs = analysis::expand(design);
  }
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << "winnow sweep: " << e << "\n";
    return exit_code::usage;
  }
  const json base = file->value("base", json::object());
  // With the curves: the sweep file keeps each run's, so `analyse --response S --at-s T` can read
  // S at any time and name how far a run got.
  JobBatch batch(options, true);
  if (!batch.connect()) return exit_code::no_answer;
  const std::string tag = make_uuid().substr(0, 8);
  std::vector<std::string> ids;
  for (const auto& run : runs) {
    json doc = base;
    for (const auto& [name, value] : run.values) {
      if (name.rfind("settings.", 0) == 0) doc["settings"][name.substr(9)] = value;
      else if (name == "straw_segments") doc["crop"][name] = static_cast<int>(std::lround(value));
      else doc["crop"][name.rfind("crop.", 0) == 0 ? name.substr(5) : name] = value;
    }
    doc["settings"]["seed"] = run.seed;
    ids.push_back("sweep-" + tag + "-" + std::to_string(run.index));
    doc["job_id"] = ids.back();
    batch.add(doc);
  }
  std::cerr << "winnow sweep: " << runs.size() << " jobs submitted\n";
  json sweep_doc{{"design", (*file)["design"]}, {"base", base}, {"runs", json::array()}};
  std::vector<std::string> names;
  for (const auto& f : design.factors) names.push_back(f.name);
  sweep_doc["factors"] = names;
  if (!as_json) {
    std::cout << "run";
    for (const auto& n : names) std::cout << "," << n;
    std::cout << ",seed,job_id,state,a,b,r2,t80_fit_s,t80_raw_s\n";
  }
  bool all_done = true;
  std::vector<json> fits(runs.size());
  batch.wait_all([&](std::size_t i) {
    const json& outcome = batch.outcome(i);
    const auto& run = runs[i];
    json row{{"index", run.index}, {"coded", run.coded}, {"values", run.values}, {"seed", run.seed},
             {"centre", run.centre}, {"job_id", ids[i]}};
    if (outcome.contains("error")) {
      row["state"] = "error";
      row["error"] = outcome["error"];
      all_done = false;
    } else {
      row["state"] = outcome["state"];
      row["fit"] = outcome["fit"];
      row["curve"] = outcome["curve"];
      row["reached_stop_fraction"] = outcome["reached_stop_fraction"];
      if (row["state"] == "done") fits[i] = outcome["fit"];
    }
    sweep_doc["runs"].push_back(row);
    if (as_json) {
      std::cout << row.dump(-1, ' ', false, json::error_handler_t::replace) << std::endl;
    } else {
      std::cout << run.index;
      for (const auto& n : names) std::cout << "," << run.values.at(n);
      std::cout << "," << run.seed << "," << ids[i] << "," << row["state"].get<std::string>();
      for (const char* k : table_responses) {
        std::cout << "," << (row.contains("fit") && row["fit"][k].is_number() ? number(row["fit"][k].get<double>(), 6) : "");
      }
      std::cout << std::endl;
    }
  });
  // With seed replicates, each design point's result is a mean and an interval over its seeds.
  if (design.replicates > 1 || design.centre_points > 1) {
    sweep_doc["replicates"] = replicate_table(runs, fits);
    if (as_json) {
      std::cout << json{{"replicates", sweep_doc["replicates"]}}.dump() << std::endl;
    } else {
      std::cerr << "winnow sweep: seed replicates (mean ± 95 % interval over the seeds of each design point):\n";
      for (const auto& row : sweep_doc["replicates"]) {
        std::cerr << "  " << (row["centre"].get<bool>() ? "centre" : "point " + std::to_string(row["point"].get<std::size_t>()));
        for (const auto& n : names) std::cerr << " " << n << "=" << row["values"][n];
        std::cerr << ": t80_raw_s " << replicate_text(row["t80_raw_s"]) << "; a " << replicate_text(row["a"]) << "; b "
                  << replicate_text(row["b"]) << "\n";
      }
    }
  }
  if (!output.empty()) {
    std::ofstream out(output);
    out << sweep_doc.dump(1, ' ', false, json::error_handler_t::replace) << "\n";
    if (!out) {
      std::cerr << "winnow sweep: cannot write " << output << "\n";
      return exit_code::bus_error;
    }
  }
  return all_done ? exit_code::ok : exit_code::job_not_done;
}

namespace {

// The responses of `winnow analyse` and what each is (README "Client CLI").
const std::map<std::string, const char*> analyse_responses{
    {"t80_raw_s", "t_0.8 read off the raw curve"},
    {"t80_fit_s", "t_0.8 of the Weibull fit, inside the curve"},
    {"t50_fit_s", "t_0.5 of the Weibull fit, inside the curve"},
    {"t90_fit_s", "t_0.9 of the Weibull fit, inside the curve"},
    {"t80_weibull_s", "t_0.8 of the Weibull fit, beyond the curve too (marked extrapolated)"},
    {"S", "S at --at-s seconds after release, read off the curve"},
    {"a", "Weibull a"},
    {"b", "Weibull b"},
    {"r2", "R² of the Weibull fit"},
    {"rmse", "RMSE of the Weibull fit"}};

std::string seconds(double t) { return number(t, 4) + " s"; }

// The curve of a sweep run, when the sweep file kept it (winnow sweep since issue 12).
struct RunCurve {
  std::vector<double> t_s, fraction;
};
std::optional<RunCurve> curve_of(const json& run) {
  if (!run.contains("curve") || !run["curve"].is_object()) return std::nullopt;
  const json& c = run["curve"];
  // "S"; a sweep file written before the names were made one has "fraction".
  const char* s_key = c.contains("S") ? "S" : "fraction";
  if (!c.contains("t_s") || !c.contains(s_key) || !c["t_s"].is_array() || !c[s_key].is_array()) return std::nullopt;
  RunCurve curve;
  for (const auto& x : c["t_s"]) curve.t_s.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  for (const auto& x : c[s_key]) curve.fraction.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  if (curve.t_s.empty() || curve.t_s.size() != curve.fraction.size()) return std::nullopt;
  return curve;
}

// "S = 0.79 at its end (2 s)", or nothing without a curve.
std::string curve_end(const std::optional<RunCurve>& curve) {
  if (!curve) return "";
  return " (S = " + number(curve->fraction.back(), 3) + " at its end, " + seconds(curve->t_s.back()) + ")";
}

std::string run_label(const json& run) {
  std::string label = "run " + (run.contains("index") ? run["index"].dump() : std::string("?")) + " (" +
                      run.value("job_id", std::string("no job id"));
  if (run.contains("values") && run["values"].is_object())
    for (const auto& [name, value] : run["values"].items()) label += ", " + name + " = " + value.dump();
  return label + ")";
}

}  // namespace

RunResponse run_response(const json& run, const AnalyseArgs& args) {
  RunResponse r;
  const std::string& name = args.response;
  const std::string state = run.contains("state") && run["state"].is_string() ? run["state"].get<std::string>() : "";
  if (state != "done") {
    r.why_missing = "the job is " + (state.empty() ? std::string("without a state") : state);
    if (run.contains("error")) r.why_missing += ": " + (run["error"].is_string() ? run["error"].get<std::string>() : run["error"].dump());
    return r;
  }
  const auto curve = curve_of(run);
  const json fit = run.contains("fit") && run["fit"].is_object() ? run["fit"] : json::object();
  const auto fit_number = [&](const char* key) -> std::optional<double> {
    return fit.contains(key) && fit[key].is_number() ? std::optional(fit[key].get<double>()) : std::nullopt;
  };

  if (name == "S") {
    if (!curve) {
      r.why_missing = "the sweep file keeps no curve for it (written before `winnow sweep` kept them; run the sweep again)";
      return r;
    }
    const double at = args.at_s.value_or(0.0);
    if ((r.value = analysis::value_at(curve->t_s, curve->fraction, at))) return r;
    if (at > curve->t_s.back() && run.value("reached_stop_fraction", false)) {
      // The run stopped once S reached its stop fraction; S only grows, so it stays within
      // 1 − S_end of the last value (0.01 at the default stop_fraction 0.99).
      r.value = curve->fraction.back();
      r.extrapolated = true;
      r.note = "the run stopped at S = " + number(curve->fraction.back(), 3) + " (its stop fraction) at " +
               seconds(curve->t_s.back()) + "; S held from there";
      return r;
    }
    r.why_missing = "its curve ends at " + seconds(curve->t_s.back()) + ", before --at-s " + number(at) +
                    " (S = " + number(curve->fraction.back(), 3) + " there)";
    return r;
  }
  if (name == "t80_raw_s") {
    if ((r.value = fit_number("t80_raw_s"))) return r;
    r.why_missing = "its curve never reached S = 0.8" + curve_end(curve);
    return r;
  }
  // Every other response is a figure of the Weibull fit: none when the fit did not converge.
  if (fit.contains("converged") && fit["converged"] == false) {
    r.why_missing = "its Weibull fit did not converge: " + (fit.contains("message") && fit["message"].is_string()
                                                               ? fit["message"].get<std::string>()
                                                               : std::string("(no message)"));
    return r;
  }
  const auto a = fit_number("a"), b = fit_number("b");
  if (name == "t50_fit_s" || name == "t80_fit_s" || name == "t90_fit_s" || name == "t80_weibull_s") {
    const double level = name == "t50_fit_s" ? 0.5 : name == "t90_fit_s" ? 0.9 : 0.8;
    const std::optional<double> model_t =
        a && b ? analysis::model_time(analysis::CurveModel::weibull, *a, *b, level) : std::nullopt;
    const std::string within = name == "t80_weibull_s" ? "t80_fit_s" : name;
    const auto inside = fit_number(within.c_str());
    if (name == "t80_weibull_s") {
      if (!model_t) {
        r.why_missing = "its Weibull fit has no t_0.8 (a = " + (a ? number(*a) : "-") + ", b = " + (b ? number(*b) : "-") + ")";
        return r;
      }
      r.value = model_t;
      if (!inside) {
        r.extrapolated = true;
        r.note = "t_0.8 = " + seconds(*model_t) + " from the Weibull fit, beyond its curve" + curve_end(curve);
      }
      return r;
    }
    if ((r.value = inside)) return r;
    r.why_missing = model_t ? "its Weibull fit reaches S = " + number(level) + " at " + seconds(*model_t) +
                                  ", beyond its curve" + curve_end(curve) +
                                  (level == 0.8 ? "; --response t80_weibull_s takes it, marked extrapolated" : "")
                            : "its Weibull fit never reaches S = " + number(level);
    return r;
  }
  if ((r.value = fit_number(name.c_str()))) return r;
  r.why_missing = "its fit has no " + name;
  return r;
}

int analyse(const Options& /*options*/, const AnalyseArgs& args) {
  std::vector<std::string> errors;
  auto doc = read_json_file(args.sweep_file, errors);
  if (!doc || !doc->is_object() || !doc->contains("runs") || !doc->contains("factors") || !(*doc)["runs"].is_array()) {
    std::cerr << "winnow analyse: "
              << (errors.empty() ? args.sweep_file + ": not a sweep file (write one with `winnow sweep -o`)" : errors.front())
              << "\n";
    return exit_code::usage;
  }
  const std::string& response = args.response;
  if (!analyse_responses.contains(response)) {
    std::cerr << "winnow analyse: --response " << response << ": expected one of";
    for (const auto& [name, what] : analyse_responses) std::cerr << "\n  " << name << "  " << what;
    std::cerr << "\n";
    return exit_code::usage;
  }
  if (response == "S" && !(args.at_s && std::isfinite(*args.at_s) && *args.at_s >= 0.0)) {
    std::cerr << "winnow analyse: --response S needs --at-s SECONDS (≥ 0): the time after release at which S is read\n";
    return exit_code::usage;
  }
  if (response != "S" && args.at_s) {
    std::cerr << "winnow analyse: --at-s is for --response S (got --response " << response << ")\n";
    return exit_code::usage;
  }
  const std::string label = response == "S" ? "S at " + seconds(*args.at_s) : response;
  const auto names = (*doc)["factors"].get<std::vector<std::string>>();

  std::vector<std::vector<double>> rows;
  std::vector<double> y;
  json missing = json::array(), extrapolated = json::array();
  const std::size_t total = (*doc)["runs"].size();
  for (const auto& run : (*doc)["runs"]) {
    const RunResponse r = run_response(run, args);
    const json id{{"run", run.value("index", json())}, {"job_id", run.value("job_id", json())},
                  {"values", run.value("values", json::object())}};
    if (!r.value) {
      json m = id;
      m["why"] = r.why_missing;
      missing.push_back(m);
      continue;
    }
    if (r.extrapolated) {
      json e = id;
      e["value"] = *r.value;
      e["note"] = r.note;
      extrapolated.push_back(e);
    }
    rows.push_back(run["coded"].get<std::vector<double>>());
    y.push_back(*r.value);
  }
  const auto name_runs = [&](const json& list, const char* key) {
    for (const auto& m : list) {
      json run{{"index", m["run"]}, {"job_id", m["job_id"]}, {"values", m["values"]}};
      std::cerr << "  " << run_label(run) << ": " << m[key].get<std::string>() << "\n";
    }
  };
  if (!extrapolated.empty()) {
    std::cerr << "winnow analyse: " << extrapolated.size() << " of " << total << " runs' " << label
              << (extrapolated.size() == 1 ? " is" : " are") << " extrapolated beyond their curves:\n";
    name_runs(extrapolated, "note");
  }
  if (!missing.empty()) {
    std::cerr << "winnow analyse: " << missing.size() << " of " << total << " runs " << (missing.size() == 1 ? "has" : "have")
              << " no " << label << ":\n";
    name_runs(missing, "why");
    if (!args.allow_missing) {
      std::cerr << "winnow analyse: not analysing the other " << rows.size()
                << " runs: the runs left out may be the ones that carry the effect. Analyse a response every run "
                   "has (--response S --at-s T: S at a fixed time; --response t80_weibull_s: the Weibull t_0.8, "
                   "marked extrapolated beyond a curve), or pass --allow-missing to analyse the "
                << rows.size() << " that have it\n";
      if (args.json) {
        std::cout << json{{"response", response}, {"error", "runs lack the response"}, {"runs", rows.size()},
                          {"missing", missing}, {"extrapolated", extrapolated}}
                         .dump(1)
                  << "\n";
      }
      return exit_code::job_not_done;
    }
  }
  if (rows.size() < names.size() + 2) {
    std::cerr << "winnow analyse: only " << rows.size() << " of " << total << " runs have a " << label
              << "; need at least " << names.size() + 2 << " for " << names.size()
              << " factors (main effects and one residual degree of freedom)\n";
    return exit_code::job_not_done;
  }
  Eigen::MatrixXd coded(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(names.size()));
  Eigen::VectorXd response_values(static_cast<Eigen::Index>(y.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < names.size(); ++j) coded(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
    response_values(static_cast<Eigen::Index>(i)) = y[i];
  }
  const auto report = analysis::sensitivity_analysis(coded, names, response_values,
                                                     {.two_factor_interactions = !args.main_effects_only});
  for (const auto& limit : report.limits) {
    std::cerr << "winnow analyse: " << limit;
    if (!args.main_effects_only && limit.find("two-factor interactions") != std::string::npos) std::cerr << " (--main-effects-only)";
    std::cerr << "\n";
  }
  json out{{"response", response}, {"runs", rows.size()},        {"missing", missing}, {"extrapolated", extrapolated},
           {"limits", report.limits}, {"ranking", json::array()}, {"models", json::array()}};
  if (args.at_s) out["at_s"] = *args.at_s;
  for (const auto& e : report.ranking) {
    out["ranking"].push_back({{"factor", e.factor}, {"coefficient", e.coefficient}, {"effect", e.effect},
                              {"std_error", e.std_error}, {"t", e.t_value}, {"p", e.p_value}});
  }
  for (const auto& m : report.selected) {
    json terms = json::array();
    for (std::size_t i = 0; i < m.fit.terms.size(); ++i) {
      terms.push_back({{"term", m.fit.terms[i]}, {"coefficient", m.fit.coefficients(static_cast<Eigen::Index>(i))},
                       {"std_error", m.fit.std_errors(static_cast<Eigen::Index>(i))}});
    }
    out["models"].push_back({{"criterion", analysis::criterion_name(m.criterion)}, {"method", m.method},
                             {"value", m.value}, {"r2", m.fit.r2}, {"df_residual", m.fit.df_residual}, {"terms", terms}});
  }
  if (args.json) {
    std::cout << out.dump(1) << "\n";
    return exit_code::ok;
  }
  std::cout << "sensitivity of " << label << " over " << rows.size() << " of " << total << " runs";
  if (!missing.empty()) std::cout << " (" << missing.size() << " without it, named on stderr)";
  if (!extrapolated.empty()) std::cout << " (" << extrapolated.size() << " extrapolated, named on stderr)";
  std::cout << "\nranking (effect = change from low to high):\n";
  for (const auto& e : report.ranking) {
    std::cout << "  " << std::left << std::setw(28) << e.factor << std::right << " effect " << std::setw(12) << number(e.effect)
              << "  ± " << std::setw(10) << number(2 * e.std_error) << "  p " << number(e.p_value, 3) << "\n";
  }
  for (const auto& m : out["models"]) {
    std::cout << m["criterion"].get<std::string>() << " (" << m["method"].get<std::string>() << "): ";
    for (const auto& t : m["terms"]) std::cout << t["term"].get<std::string>() << "=" << number(t["coefficient"].get<double>()) << " ";
    std::cout << " R²=" << number(m["r2"].get<double>(), 3) << " on " << number(m["df_residual"].get<double>())
              << " residual df\n";
  }
  if (report.selected.empty()) std::cout << "no model selected (see above)\n";
  return exit_code::ok;
}

}  // namespace winnow::client
