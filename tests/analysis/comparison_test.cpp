// SPDX-License-Identifier: MIT
#include "winnow/analysis/comparison.hpp"
#include "winnow/analysis/input_error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace wa = winnow::analysis;

namespace {

// All messages of the InputError that parsing `text` throws, joined; "no exception" otherwise.
std::string parse_errors(std::string_view text) {
  try {
    (void)wa::parse_curve_csv(text);
  } catch (const wa::InputError& e) {
    return e.what();
  }
  return "no exception";
}

}  // namespace

TEST(Comparison, ParsesCsvWithAndWithoutHeader) {
  const auto with = wa::parse_curve_csv("t,S\r\n0,0\r\n0.5, 0.25\r\n1.0,0.75\r\n\r\n");
  EXPECT_EQ(with.t_s, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(with.fraction, (std::vector<double>{0.0, 0.25, 0.75}));
  const auto without = wa::parse_curve_csv("# lab run 3\n0,0\n1,0.5\n2,1");
  EXPECT_EQ(without.t_s.size(), 3U);
  EXPECT_EQ(without.fraction.back(), 1.0);
  EXPECT_EQ(wa::parse_curve_csv("time_s , separated\n0,0\n1e-1,2.5e-1").t_s[1], 0.1);
}

TEST(Comparison, HeaderSelectsTheColumnsWhereverTheyAre) {
  // A lab export with more columns: S and t found by name, in any case and position.
  const auto c = wa::parse_curve_csv("sample,Fraction,T_S,mass_g\n1,0,0,0\n2,0.4,0.5,3.1\n3,0.9,1.0,6.5\n");
  EXPECT_EQ(c.t_s, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(c.fraction, (std::vector<double>{0.0, 0.4, 0.9}));
  // winnow's own export header.
  EXPECT_EQ(wa::parse_curve_csv("t_s,S\n0,0\n1,0.5").fraction[1], 0.5);
  // A row short of the header's columns is named.
  EXPECT_NE(parse_errors("run,t,S\n1,0,0\n2,0.5\n").find("line 3: 2 field(s) '2,0.5'; expected 3 (as the header)"),
            std::string::npos)
      << parse_errors("run,t,S\n1,0,0\n2,0.5\n");
  // Three columns and no t or S among them: said, not guessed.
  EXPECT_NE(parse_errors("a,b,c\n0,0,0\n1,1,1\n").find("names no time column"), std::string::npos);
}

TEST(Comparison, SemicolonSeparatedWithDecimalCommas) {
  // As a spreadsheet in a decimal-comma locale writes it.
  const auto c = wa::parse_curve_csv("t;S\n0;0\n0,5;0,25\n1,0;0,75\n");
  EXPECT_EQ(c.t_s, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(c.fraction, (std::vector<double>{0.0, 0.25, 0.75}));
  EXPECT_EQ(wa::parse_curve_csv("0;0\n1.5;0.5\n").t_s[1], 1.5);  // decimal points stay points
}

TEST(Comparison, BadCsvIsRejectedNamingTheLine) {
  EXPECT_NE(parse_errors("t,S\n0,0\n0.5,0.3\n0.4,0.5\n").find(
                "line 4: t = 0.4 s is not after t = 0.5 s on line 3; expected strictly increasing"),
            std::string::npos)
      << parse_errors("t,S\n0,0\n0.5,0.3\n0.4,0.5\n");
  EXPECT_NE(parse_errors("t,S\n0,0\n1,1.2\n").find("line 3: S = 1.2 outside [0, 1]"),
            std::string::npos);
  EXPECT_NE(parse_errors("t,S\n0,0\n1,-0.1\n").find("line 3: S = -0.1 outside [0, 1]"),
            std::string::npos);
  EXPECT_NE(parse_errors("0,0\n1,45\n").find("a percentage?"), std::string::npos);
  EXPECT_NE(parse_errors("t,S\n0,0\n1,abc\n").find("line 3: S = 'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(parse_errors("t,S\n0,0\nx1,0.5\n").find("line 3: t = 'x1' is not a number"),
            std::string::npos);
  EXPECT_NE(parse_errors("t,S\n0,0,1\n").find("line 2: 3 field(s)"), std::string::npos);
  EXPECT_NE(parse_errors("t,S\n0,0\n1,nan\n").find("line 3: '1,nan' is not finite"),
            std::string::npos);
  EXPECT_NE(parse_errors("t,S\n0.5,0.1\n").find("1 data row(s) found (line 2); expected at least 2"),
            std::string::npos);
  EXPECT_NE(parse_errors("").find("0 data row(s) found; expected at least 2"), std::string::npos);
  EXPECT_NE(parse_errors("t,S\n-1,0\n1,1\n").find("line 2: t = -1 s; expected t >= 0"),
            std::string::npos);
  // Several problems at once.
  try {
    (void)wa::parse_curve_csv("t,S\n0,0\n1,2\n1.5,abc\n");
    FAIL();
  } catch (const wa::InputError& e) {
    EXPECT_EQ(e.errors().size(), 2U);
  }
  EXPECT_THROW((void)wa::parse_curve_csv("0,0\n0,1\n"), std::invalid_argument);
}

// Measured S = t/2 on t = 0, 0.5, 1, 1.5, 2 against a simulated curve offset by +0.1 on a finer
// grid: linear interpolation of a linear curve is exact, so RMSE = max deviation = 0.1 to
// rounding, and the t_0.8 difference is exactly the time shift 0.1 / slope 0.5 = 0.2 s.
TEST(Comparison, RmseMaxDeviationAndT80Difference) {
  wa::SampledCurve measured{{0.0, 0.5, 1.0, 1.5, 2.0}, {0.0, 0.25, 0.5, 0.75, 1.0}};
  wa::SampledCurve simulated;
  for (int i = 0; i <= 18; ++i) {
    const double t = 0.1 * i;  // 0 … 1.8 s: the last measured point lies beyond the span
    simulated.t_s.push_back(t);
    simulated.fraction.push_back(std::min(1.0, 0.5 * t + 0.1));
  }
  const wa::CurveComparison c = wa::compare_curves(measured, simulated);
  EXPECT_EQ(c.points, 5U);
  EXPECT_EQ(c.points_outside_simulated_span, 1U);  // t = 2 s, held at S_sim(1.8) = 1.0
  // Deviations 0.1, 0.1, 0.1, 0.1, 0 (held value 1.0 at t = 2): RMSE = sqrt(4·0.01/5).
  EXPECT_NEAR(c.rmse, std::sqrt(0.04 / 5.0), 1e-12);  // rounding of the interpolation only
  EXPECT_NEAR(c.max_abs_deviation, 0.1, 1e-12);        // as above
  ASSERT_TRUE(c.t80_difference_s.has_value());
  EXPECT_NEAR(*c.t80_measured_s, 1.6, 1e-12);    // 0.75 + (0.8 − 0.75)/0.5 … = 1.6 s
  EXPECT_NEAR(*c.t80_simulated_s, 1.4, 1e-12);   // 0.5 t + 0.1 = 0.8 at t = 1.4 s
  EXPECT_NEAR(*c.t80_difference_s, -0.2, 1e-12);  // simulated − measured

  // A simulated curve that never reaches 0.8 gives no difference, not a number.
  wa::SampledCurve slow{{0.0, 1.0, 2.0}, {0.0, 0.3, 0.6}};
  const auto c2 = wa::compare_curves(measured, slow);
  EXPECT_FALSE(c2.t80_simulated_s.has_value());
  EXPECT_FALSE(c2.t80_difference_s.has_value());
}

TEST(Comparison, EnvelopeOfSimulatedCurves) {
  const std::vector<double> t{0.0, 1.0, 2.0, 3.0};
  const std::vector<wa::SampledCurve> sims{
      {t, {0.0, 0.3, 0.6, 0.9}}, {t, {0.0, 0.5, 0.8, 1.0}}, {t, {0.0, 0.4, 0.7, 0.95}}};
  // Inside everywhere (the measured points sit between the lowest and highest curve).
  const wa::SampledCurve in{{0.0, 0.5, 1.5, 2.5}, {0.0, 0.2, 0.55, 0.85}};
  const auto e = wa::envelope_check(in, sims);
  EXPECT_TRUE(e.inside);
  EXPECT_EQ(e.points_inside, 4U);
  EXPECT_DOUBLE_EQ(e.fraction_inside, 1.0);
  EXPECT_NEAR(e.lower[1], 0.15, 1e-12);  // min of the three at t = 0.5 s, interpolated
  EXPECT_NEAR(e.upper[1], 0.25, 1e-12);  // max of the three at t = 0.5 s, interpolated
  // One point of four above the envelope.
  const wa::SampledCurve out{{0.0, 1.0, 2.0, 3.0}, {0.0, 0.45, 0.9, 0.95}};
  const auto f = wa::envelope_check(out, sims);
  EXPECT_FALSE(f.inside);
  EXPECT_EQ(f.points_inside, 3U);
  EXPECT_DOUBLE_EQ(f.fraction_inside, 0.75);
  ASSERT_TRUE(f.first_outside.has_value());
  EXPECT_EQ(*f.first_outside, 2U);
  EXPECT_TRUE(wa::envelope_check(out, sims, 0.1).inside);  // 0.9 ≤ 0.8 + 0.1
  EXPECT_THROW((void)wa::envelope_check(out, std::vector<wa::SampledCurve>{}), wa::InputError);
  const std::vector<wa::SampledCurve> bad{{{0.0, 0.0}, {0.0, 1.0}}};
  try {
    (void)wa::envelope_check(out, bad);
    FAIL();
  } catch (const wa::InputError& err) {
    EXPECT_NE(std::string(err.what()).find("simulated[0]: t_s[1] = 0 s is not after"),
              std::string::npos)
        << err.what();
  }
}
