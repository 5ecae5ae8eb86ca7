// SPDX-License-Identifier: MIT
#include "winnow/analysis/distributions.hpp"

#include <cmath>
#include <utility>
#include <limits>
#include <stdexcept>
#include <string>

namespace winnow::analysis {
namespace {

// Continued fraction of I_x(a, b) (A&S 26.5.8), evaluated by the modified Lentz method.
double beta_fraction(double x, double a, double b) {
  constexpr int max_terms = 500;
  constexpr double eps = 1e-15;
  constexpr double tiny = 1e-300;  // keeps the Lentz denominators away from zero
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::abs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= max_terms; ++m) {
    const double m2 = 2.0 * m;
    // Even step: d_{2m} = m (b − m) x / ((a + 2m − 1)(a + 2m)).
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    h *= d * c;
    // Odd step: d_{2m+1} = −(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)).
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < eps) break;
  }
  return h;
}

// Stirling remainder δ(x) = ln Γ(x) − ((x − ½) ln x − x + ½ ln 2π), for x ≥ 10 (error < 1e-15).
double stirling_remainder(double x) {
  const double r = 1.0 / x, r2 = r * r;
  return r * (1.0 / 12.0 - r2 * (1.0 / 360.0 - r2 * (1.0 / 1260.0 - r2 / 1680.0)));
}

// ln Γ(a + b) − ln Γ(a) − ln Γ(b). Differencing std::lgamma loses ~ε·a absolutely for large a
// (a = df/2 of a large-sample t test), so for a ≥ 10 the two large terms are combined in closed
// form: ln Γ(a+b) − ln Γ(a) = (a − ½) log1p(b/a) + b ln(a + b) − b + δ(a + b) − δ(a).
double log_inverse_beta(double a, double b) {
  if (a < b) std::swap(a, b);
  if (a < 10.0) return std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b);
  return (a - 0.5) * std::log1p(b / a) + b * std::log(a + b) - b + stirling_remainder(a + b) -
         stirling_remainder(a) - std::lgamma(b);
}

// I_x(a, b) given both x and y = 1 − x, so that callers who know the small one exactly (the t
// distribution: y = t²/(ν + t²)) do not lose it to cancellation.
double incomplete_beta(double x, double y, double a, double b) {
  if (x <= 0.0) return 0.0;
  if (y <= 0.0) return 1.0;
  const double log_x = x < 0.5 ? std::log(x) : std::log1p(-y);
  const double log_y = y < 0.5 ? std::log(y) : std::log1p(-x);
  const double front = std::exp(log_inverse_beta(a, b) + a * log_x + b * log_y);
  // The fraction converges fast for x < (a + 1)/(a + b + 2); use the symmetry beyond.
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_fraction(x, a, b) / a;
  return 1.0 - front * beta_fraction(y, b, a) / b;
}

}  // namespace

double regularized_incomplete_beta(double x, double a, double b) {
  if (!(x >= 0.0 && x <= 1.0) || !(a > 0.0) || !(b > 0.0))
    throw std::invalid_argument("regularized_incomplete_beta: x = " + std::to_string(x) +
                                ", a = " + std::to_string(a) + ", b = " + std::to_string(b) +
                                "; expected 0 <= x <= 1, a > 0, b > 0");
  return incomplete_beta(x, 1.0 - x, a, b);
}

double student_t_two_sided_p(double t, double df) {
  if (!(df > 0.0))
    throw std::invalid_argument("student_t_two_sided_p: df = " + std::to_string(df) +
                                "; expected df > 0");
  if (std::isnan(t)) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(t)) return 0.0;
  const double t2 = t * t;
  return incomplete_beta(df / (df + t2), t2 / (df + t2), 0.5 * df, 0.5);
}

double student_t_cdf(double t, double df) {
  const double tail = 0.5 * student_t_two_sided_p(t, df);
  return t >= 0.0 ? 1.0 - tail : tail;
}

}  // namespace winnow::analysis
