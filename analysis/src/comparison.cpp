// SPDX-License-Identifier: MIT
#include "winnow/analysis/comparison.hpp"

#include "winnow/analysis/curve_fit.hpp"
#include "winnow/analysis/input_error.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace winnow::analysis {
namespace {

// Beyond this many, further line errors are summarised: a wrong file should not flood the user.
constexpr std::size_t max_listed_errors = 20;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return {buf, r.ptr};
}

// A finite number filling the whole field, or empty.
std::optional<double> parse_number(std::string_view field) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec != std::errc() || ptr != field.data() + field.size()) return std::nullopt;
  return v;
}

}  // namespace

namespace {

std::vector<std::string_view> split(std::string_view line, char separator) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = line.find(separator, start);
    fields.push_back(trim(line.substr(start, at == std::string_view::npos ? line.npos : at - start)));
    if (at == std::string_view::npos) break;
    start = at + 1;
  }
  return fields;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The header names a column may have: the time, and the separated fraction.
bool is_time_name(const std::string& n) { return n == "t" || n == "t_s" || n == "t [s]" || n == "time" || n == "time_s"; }
bool is_fraction_name(const std::string& n) {
  return n == "s" || n == "fraction" || n == "separated_fraction" || n == "s [-]" || n == "s [1]";
}

}  // namespace

SampledCurve parse_curve_csv(std::string_view text) {
  SampledCurve curve;
  std::vector<std::string> errors;
  std::size_t suppressed = 0;
  const auto fail = [&](std::string message) {
    if (errors.size() < max_listed_errors) errors.push_back(std::move(message));
    else ++suppressed;
  };
  // The separator: ',' or, as spreadsheets in decimal-comma locales write, ';' (its numbers may
  // then have decimal commas). Chosen by the first line that is not a comment.
  char separator = ',';
  for (std::size_t pos = 0; pos < text.size();) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = trim(text.substr(pos, end - pos));
    pos = end + 1;
    if (line.empty() || line.front() == '#') continue;
    if (line.find(';') != std::string_view::npos) separator = ';';
    break;
  }
  const auto number_of = [&](std::string_view field) {
    if (separator != ';') return parse_number(field);
    std::string dotted(field);
    std::replace(dotted.begin(), dotted.end(), ',', '.');
    return parse_number(dotted);
  };
  // The columns: t and S are the first two, unless a header names them (t / t_s / time and
  // S / fraction / separated_fraction, in any case): then those, wherever they are.
  std::size_t t_column = 0, s_column = 1, columns = 2;
  bool by_header = false;
  std::size_t line_no = 0;
  std::size_t last_row_line = 0;
  bool seen_first = false;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = trim(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const std::string where = "line " + std::to_string(line_no);

    const std::vector<std::string_view> fields = split(line, separator);
    const bool first = !seen_first;
    seen_first = true;
    if (first) {
      bool numeric = true;
      for (const auto f : fields) numeric = numeric && number_of(f).has_value();
      if (!numeric) {  // the header
        std::optional<std::size_t> t_at, s_at;
        for (std::size_t i = 0; i < fields.size(); ++i) {
          const std::string name = lower(fields[i]);
          if (!t_at && is_time_name(name)) t_at = i;
          if (!s_at && is_fraction_name(name)) s_at = i;
        }
        if (t_at && s_at) {
          t_column = *t_at;
          s_column = *s_at;
          columns = fields.size();
          by_header = true;
        } else if (fields.size() != 2) {
          fail(where + ": header '" + std::string(line) +
               "' names no time column (t, t_s, time) and no S column (S, fraction, separated_fraction)");
        }
        continue;
      }
    }
    if (fields.size() != columns) {
      fail(where + ": " + std::to_string(fields.size()) + " field(s) '" + std::string(line) + "'; expected " +
           std::to_string(columns) + (by_header ? " (as the header)" : " (t,S)"));
      continue;
    }
    const auto t = number_of(fields[t_column]);
    const auto s = number_of(fields[s_column]);
    if (!t) {
      fail(where + ": t = '" + std::string(fields[t_column]) + "' is not a number");
      continue;
    }
    if (!s) {
      fail(where + ": S = '" + std::string(fields[s_column]) + "' is not a number");
      continue;
    }
    if (!std::isfinite(*t) || !std::isfinite(*s)) {
      fail(where + ": '" + std::string(line) + "' is not finite; expected finite t and S");
      continue;
    }
    bool ok = true;
    if (*t < 0.0) {
      fail(where + ": t = " + num(*t) + " s; expected t >= 0 (t = 0 is the release)");
      ok = false;
    }
    if (*s < 0.0 || *s > 1.0) {
      fail(where + ": S = " + num(*s) + " outside [0, 1]" +
           (*s > 1.0 && *s <= 100.0 ? " (a percentage? give S as a fraction)" : ""));
      ok = false;
    }
    if (!curve.t_s.empty() && !(*t > curve.t_s.back())) {
      fail(where + ": t = " + num(*t) + " s is not after t = " + num(curve.t_s.back()) +
           " s on line " + std::to_string(last_row_line) + "; expected strictly increasing time");
      ok = false;
    }
    if (!ok) continue;
    curve.t_s.push_back(*t);
    curve.fraction.push_back(*s);
    last_row_line = line_no;
  }
  if (errors.empty() && curve.t_s.size() < 2)
    fail(std::to_string(curve.t_s.size()) + " data row(s) found" +
         (last_row_line ? " (line " + std::to_string(last_row_line) + ")" : std::string()) +
         "; expected at least 2");
  if (suppressed) errors.push_back("and " + std::to_string(suppressed) + " more");
  if (!errors.empty()) throw InputError("measured curve CSV", std::move(errors));
  return curve;
}

void check_curve(const SampledCurve& c, std::string_view name) {
  std::vector<std::string> errors;
  const std::string n(name);
  if (c.t_s.size() != c.fraction.size())
    errors.push_back(n + ": " + std::to_string(c.t_s.size()) + " times but " +
                     std::to_string(c.fraction.size()) + " fractions; expected equal lengths");
  else if (c.t_s.size() < 2)
    errors.push_back(n + ": " + std::to_string(c.t_s.size()) + " point(s); expected at least 2");
  else
    for (std::size_t i = 0; i < c.t_s.size(); ++i) {
      if (!std::isfinite(c.t_s[i]) || !std::isfinite(c.fraction[i])) {
        errors.push_back(n + ": point " + std::to_string(i) + " is not finite");
        break;
      }
      if (i > 0 && !(c.t_s[i] > c.t_s[i - 1])) {
        errors.push_back(n + ": t_s[" + std::to_string(i) + "] = " + num(c.t_s[i]) +
                         " s is not after t_s[" + std::to_string(i - 1) + "] = " +
                         num(c.t_s[i - 1]) + " s; expected strictly increasing time");
        break;
      }
    }
  if (!errors.empty()) throw InputError("curve", std::move(errors));
}

double interpolate(const SampledCurve& c, double t) {
  if (t <= c.t_s.front()) return c.fraction.front();
  if (t >= c.t_s.back()) return c.fraction.back();
  const auto hi = static_cast<std::size_t>(
      std::upper_bound(c.t_s.begin(), c.t_s.end(), t) - c.t_s.begin());
  const std::size_t lo = hi - 1;
  const double w = (t - c.t_s[lo]) / (c.t_s[hi] - c.t_s[lo]);
  return c.fraction[lo] + w * (c.fraction[hi] - c.fraction[lo]);
}

CurveComparison compare_curves(const SampledCurve& measured, const SampledCurve& simulated) {
  check_curve(measured, "measured");
  check_curve(simulated, "simulated");
  CurveComparison c;
  c.points = measured.t_s.size();
  double sum2 = 0.0;
  for (std::size_t i = 0; i < c.points; ++i) {
    const double t = measured.t_s[i];
    if (t < simulated.t_s.front() || t > simulated.t_s.back()) ++c.points_outside_simulated_span;
    const double dev = std::abs(measured.fraction[i] - interpolate(simulated, t));
    sum2 += dev * dev;
    if (dev > c.max_abs_deviation) {
      c.max_abs_deviation = dev;
      c.t_at_max_deviation_s = t;
    }
  }
  c.rmse = std::sqrt(sum2 / static_cast<double>(c.points));
  c.t80_measured_s = crossing_time(measured.t_s, measured.fraction, 0.8);
  c.t80_simulated_s = crossing_time(simulated.t_s, simulated.fraction, 0.8);
  if (c.t80_measured_s && c.t80_simulated_s)
    c.t80_difference_s = *c.t80_simulated_s - *c.t80_measured_s;
  return c;
}

EnvelopeCheck envelope_check(const SampledCurve& measured, std::span<const SampledCurve> simulated,
                             double tolerance) {
  std::vector<std::string> errors;
  if (simulated.empty()) errors.push_back("simulated: no curves; expected at least one");
  if (!(tolerance >= 0.0))
    errors.push_back("tolerance: " + num(tolerance) + "; expected >= 0");
  if (!errors.empty()) throw InputError("envelope_check", std::move(errors));
  check_curve(measured, "measured");
  for (std::size_t k = 0; k < simulated.size(); ++k)
    check_curve(simulated[k], "simulated[" + std::to_string(k) + "]");

  EnvelopeCheck e;
  e.points = measured.t_s.size();
  for (std::size_t i = 0; i < e.points; ++i) {
    double lo = interpolate(simulated[0], measured.t_s[i]), hi = lo;
    for (std::size_t k = 1; k < simulated.size(); ++k) {
      const double v = interpolate(simulated[k], measured.t_s[i]);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    e.lower.push_back(lo);
    e.upper.push_back(hi);
    const double s = measured.fraction[i];
    if (s >= lo - tolerance && s <= hi + tolerance) ++e.points_inside;
    else if (!e.first_outside) e.first_outside = i;
  }
  e.inside = e.points_inside == e.points;
  e.fraction_inside = static_cast<double>(e.points_inside) / static_cast<double>(e.points);
  return e;
}

}  // namespace winnow::analysis
