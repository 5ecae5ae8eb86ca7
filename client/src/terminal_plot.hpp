// SPDX-License-Identifier: MIT
#pragma once
// A separation curve S(t) as text: a character grid with axes, and a progress bar. (Debian has
// no small plotting library for C++ terminals; gnuplot's dumb terminal would be a process per
// frame.)

#include <span>
#include <string>
#include <vector>

namespace winnow::client {

/// Lines of a width × height plot of S ∈ [0, 1] over t ∈ [0, t_max]; `fit` (if non-empty, same
/// length as t) is drawn with '.', the samples with '*'.
[[nodiscard]] std::vector<std::string> plot_curve(std::span<const double> t, std::span<const double> s,
                                                  std::span<const double> fit, double t_max, int width = 60,
                                                  int height = 14);

/// "[#######.............]  35%"
[[nodiscard]] std::string progress_bar(double fraction, int width = 30);

}  // namespace winnow::client
