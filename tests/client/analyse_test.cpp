// SPDX-License-Identifier: MIT
// `winnow analyse` on a sweep file: runs that lack the response are named, with the reason, never
// dropped silently.
#include "exit_codes.hpp"
#include "study_commands.hpp"

#include "winnow/analysis/curve_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace winnow::client {
namespace {

// Analyse arguments with one option set (designated initializers would leave the rest to
// -Wmissing-field-initializers).
AnalyseArgs at(double t_s) {
  AnalyseArgs a;
  a.at_s = t_s;
  return a;
}
AnalyseArgs allowing_missing() {
  AnalyseArgs a;
  a.allow_missing = true;
  return a;
}
AnalyseArgs main_effects_only() {
  AnalyseArgs a;
  a.main_effects_only = true;
  return a;
}

namespace fs = std::filesystem;
using nlohmann::json;

// A 2³ sweep as `winnow sweep -o` writes it (straw density D, straw length L, grain–straw
// friction mu), each run's curve the exact Weibull S = 1 − exp(−a t²) on 0…4 s every 10 ms with
// a = 0.14 − 0.05 D + 0.01 L + 0.005 mu (coded): t_0.8 = (ln 5 / a)^(1/2) passes 4 s for a below
// ln 5 / 16 = 0.1006, i.e. in the three dense-straw runs with a = 0.075, 0.085, 0.095 — the
// slowest runs, the ones that carry the density effect (issue 12).
class AnalyseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() / ("winnow-analyse-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
    analysis::Design design;
    design.kind = analysis::DesignKind::full_factorial;
    design.factors = {{"settings.straw_area_density_kg_per_m2", 0.2, 0.5},
                      {"straw_length_m", 0.05, 0.08},
                      {"grain_straw_friction", 0.3, 0.7}};
    m_sweep = {{"design", {{"kind", "full_factorial"}}}, {"base", json::object()},
               {"factors", {"settings.straw_area_density_kg_per_m2", "straw_length_m", "grain_straw_friction"}},
               {"runs", json::array()}};
    for (const auto& run : analysis::expand(design)) {
      const double a = 0.14 - 0.05 * run.coded[0] + 0.01 * run.coded[1] + 0.005 * run.coded[2];
      std::vector<double> t, s;
      for (int i = 0; i <= 400; ++i) {
        t.push_back(0.01 * i);
        s.push_back(1.0 - std::exp(-a * t.back() * t.back()));
      }
      const analysis::CurveFit f = analysis::fit_curve(t, s);
      const auto number = [](const std::optional<double>& x) { return x ? json(*x) : json(nullptr); };
      json fit{{"model", "weibull"}, {"a", f.a}, {"b", f.b}, {"r2", f.r2}, {"rmse", f.rmse},
               {"t50_fit_s", number(f.t50_fit_s)}, {"t80_fit_s", number(f.t80_fit_s)},
               {"t90_fit_s", number(f.t90_fit_s)}, {"t80_raw_s", number(f.t80_raw_s)},
               {"converged", f.converged}, {"message", f.message}};
      const std::string id = "sweep-test-" + std::to_string(run.index);
      if (!f.t80_fit_s) m_lacking.push_back(id);
      m_sweep["runs"].push_back({{"index", run.index}, {"coded", run.coded}, {"values", run.values},
                                 {"seed", run.seed}, {"centre", run.centre}, {"job_id", id}, {"state", "done"},
                                 {"fit", fit}, {"curve", {{"t_s", t}, {"S", s}}},
                                 {"reached_stop_fraction", false}});
    }
  }
  void TearDown() override { fs::remove_all(m_dir); }

  struct Outcome {
    int rc;
    std::string out, err;
  };
  Outcome run(const std::string& response, bool as_json, AnalyseArgs args = {}) {
    const auto path = m_dir / "sweep.json";
    std::ofstream(path) << m_sweep.dump();
    args.sweep_file = path.string();
    args.response = response;
    args.json = as_json;
    std::ostringstream out, err;
    auto* old_out = std::cout.rdbuf(out.rdbuf());
    auto* old_err = std::cerr.rdbuf(err.rdbuf());
    const int rc = analyse(Options{}, args);
    std::cout.rdbuf(old_out);
    std::cerr.rdbuf(old_err);
    return {rc, out.str(), err.str()};
  }

  fs::path m_dir;
  json m_sweep;
  std::vector<std::string> m_lacking;
};

// t80_fit_s is missing in three of the eight runs: analyse refuses, names each of them and says why.
TEST_F(AnalyseTest, RunsLackingTheResponseAreNamedNotDropped) {
  ASSERT_EQ(m_lacking.size(), 3U);  // the design above: a = 0.075, 0.085, 0.095
  const Outcome o = run("t80_fit_s", false);
  EXPECT_EQ(o.rc, exit_code::job_not_done) << o.out << o.err;
  for (const auto& id : m_lacking) EXPECT_NE(o.err.find(id), std::string::npos) << id << "\n" << o.err;
  EXPECT_NE(o.err.find("3 of 8 runs have no t80_fit_s"), std::string::npos) << o.err;
  // Why: the fit gets there beyond the 4 s of curve, at t_0.8 = (ln 5 / a)^(1/2), e.g. 4.632 s for
  // a = 0.075; and what to do instead.
  EXPECT_NE(o.err.find("its Weibull fit reaches S = 0.8 at 4.632 s, beyond its curve (S = 0.699 at its end, 4 s)"),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("--response t80_weibull_s"), std::string::npos) << o.err;
  EXPECT_EQ(o.out, "");  // no analysis of the other five
  // The same in JSON: the three, with the reason, on stdout; the exit code as above.
  const Outcome j = run("t80_fit_s", true);
  EXPECT_EQ(j.rc, exit_code::job_not_done);
  const json doc = json::parse(j.out);
  ASSERT_EQ(doc["missing"].size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(doc["missing"][i]["job_id"], m_lacking[i]);
    EXPECT_NE(doc["missing"][i]["why"].get<std::string>().find("beyond its curve"), std::string::npos);
  }
}

// --allow-missing analyses the five that have it and still names the three, on stderr and in JSON.
TEST_F(AnalyseTest, AllowMissingAnalysesTheRestAndStillNamesThem) {
  const Outcome o = run("t80_fit_s", true, allowing_missing());
  ASSERT_EQ(o.rc, exit_code::ok) << o.err;
  const json doc = json::parse(o.out);
  EXPECT_EQ(doc["runs"], 5);
  ASSERT_EQ(doc["missing"].size(), 3U);
  for (const auto& id : m_lacking) EXPECT_NE(o.err.find(id), std::string::npos) << id << "\n" << o.err;
}

// A response every run has: the Weibull t_0.8, the three beyond their curves marked extrapolated
// (named, with the value (ln 5 / a)^(1/2)); the density effect is then the true one.
TEST_F(AnalyseTest, WeibullT80UsesEveryRunAndMarksTheExtrapolated) {
  const Outcome o = run("t80_weibull_s", true);
  ASSERT_EQ(o.rc, exit_code::ok) << o.err;
  const json doc = json::parse(o.out);
  EXPECT_EQ(doc["runs"], 8);
  EXPECT_TRUE(doc["missing"].empty());
  ASSERT_EQ(doc["extrapolated"].size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    const json& e = doc["extrapolated"][i];
    EXPECT_EQ(e["job_id"], m_lacking[i]);
    EXPECT_GT(e["value"].get<double>(), 4.0);  // beyond the 4 s curve, by construction
    EXPECT_NE(e["note"].get<std::string>().find("beyond its curve"), std::string::npos);
  }
  EXPECT_NE(o.err.find("3 of 8 runs' t80_weibull_s are extrapolated"), std::string::npos) << o.err;
  EXPECT_EQ(doc["ranking"][0]["factor"], "settings.straw_area_density_kg_per_m2");
  EXPECT_GT(doc["ranking"][0]["effect"].get<double>(), 0.0);  // denser straw, later t_0.8
}

// S at a fixed time: every run has it; S(1 s) = 1 − exp(−a) (1 s is a sample), so the density
// effect (mean at D = +1 minus mean at D = −1, which OLS on a 2³ returns exactly) is to first
// order 2 · ∂S/∂D = −2 · 0.05 · e^(−0.14) = −0.08694; the exact means give −0.08698 (second-order
// terms 4e-5), so 1e-4 is the tolerance.
TEST_F(AnalyseTest, SAtAFixedTimeUsesEveryRun) {
  const Outcome o = run("S", true, at(1.0));
  ASSERT_EQ(o.rc, exit_code::ok) << o.err;
  const json doc = json::parse(o.out);
  EXPECT_EQ(doc["runs"], 8);
  EXPECT_TRUE(doc["missing"].empty());
  EXPECT_TRUE(doc["extrapolated"].empty());
  EXPECT_EQ(doc["at_s"], 1.0);
  EXPECT_EQ(doc["ranking"][0]["factor"], "settings.straw_area_density_kg_per_m2");
  EXPECT_NEAR(doc["ranking"][0]["effect"].get<double>(), -2.0 * 0.05 * std::exp(-0.14), 1e-4);  // see above
  // Beyond the curve (4 s) a run that did not stop has no S: all eight named.
  const Outcome late = run("S", false, at(5.0));
  EXPECT_EQ(late.rc, exit_code::job_not_done);
  EXPECT_NE(late.err.find("8 of 8 runs have no S at 5 s"), std::string::npos) << late.err;
  EXPECT_NE(late.err.find("its curve ends at 4 s, before --at-s 5"), std::string::npos) << late.err;
  // S without a time, a time without S: usage errors.
  EXPECT_EQ(run("S", false).rc, exit_code::usage);
  EXPECT_EQ(run("a", false, at(1.0)).rc, exit_code::usage);
  EXPECT_EQ(run("t80", false).rc, exit_code::usage);
}

// A run whose curve did not separate (analysis/curve_fit.hpp "No separation") has no a: named
// with the fit's message, not analysed as a = 2e-16.
TEST_F(AnalyseTest, ARunWithoutSeparationHasNoFitFigures) {
  json& run0 = m_sweep["runs"][0];
  run0["fit"]["converged"] = false;
  run0["fit"]["message"] = "no separation: S stayed at 0 (below 0.1)";
  run0["fit"]["a"] = 2.3e-16;
  const Outcome o = run("a", false);
  EXPECT_EQ(o.rc, exit_code::job_not_done);
  EXPECT_NE(o.err.find("sweep-test-0"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("its Weibull fit did not converge: no separation: S stayed at 0 (below 0.1)"), std::string::npos)
      << o.err;
}

// 8 runs cannot hold the 7 terms of main effects and interactions: analyse says so on stderr and
// in JSON, and no model it prints has fewer than 2 residual degrees of freedom.
TEST_F(AnalyseTest, TheDesignsLimitsAreSaid) {
  const Outcome o = run("a", true);
  ASSERT_EQ(o.rc, exit_code::ok) << o.err;
  EXPECT_NE(o.err.find("8 runs cannot support the 7 terms asked for"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("(--main-effects-only)"), std::string::npos) << o.err;
  const json doc = json::parse(o.out);
  ASSERT_EQ(doc["limits"].size(), 1U);
  for (const auto& m : doc["models"]) EXPECT_GE(m["df_residual"].get<double>(), 2.0) << m.dump();
  // Main effects only: 4 terms on 8 runs, nothing to say.
  const Outcome mains = run("a", true, main_effects_only());
  ASSERT_EQ(mains.rc, exit_code::ok) << mains.err;
  EXPECT_TRUE(json::parse(mains.out)["limits"].empty()) << mains.err;
}

}  // namespace
}  // namespace winnow::client
