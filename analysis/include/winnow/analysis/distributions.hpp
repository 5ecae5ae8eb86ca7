// SPDX-License-Identifier: MIT
#pragma once
// Distribution functions the regression needs, from the regularised incomplete beta function
//   I_x(a, b) = B(x; a, b) / B(a, b),
// evaluated by its continued fraction (modified Lentz algorithm; Press et al., Numerical
// Recipes §6.4, and Abramowitz & Stegun 26.5.8), using the symmetry I_x(a, b) = 1 − I_{1−x}(b, a)
// where the fraction converges slowly. ln B(a, b) is formed without differencing large lgamma
// values (Stirling remainders), and the t distribution passes x and 1 − x separately, so the
// two-sided p-value matches closed forms (ν = 1, 2, 3) to 1e-13 and tables (ν = 5 … 30) to
// their 9 digits, and is still ~1e-8 relative at ν = 1e9;
// no normal approximation is used at any ν.

namespace winnow::analysis {

/// I_x(a, b) for 0 ≤ x ≤ 1, a > 0, b > 0. Throws std::invalid_argument otherwise.
[[nodiscard]] double regularized_incomplete_beta(double x, double a, double b);

/// P(T ≤ t) for Student's t with `df` > 0 degrees of freedom:
///   P(|T| ≥ |t|) = I_{df/(df + t²)}(df/2, 1/2).
[[nodiscard]] double student_t_cdf(double t, double df);

/// Two-sided p-value P(|T| ≥ |t|) for Student's t with `df` > 0 degrees of freedom.
[[nodiscard]] double student_t_two_sided_p(double t, double df);

}  // namespace winnow::analysis
