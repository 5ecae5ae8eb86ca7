// SPDX-License-Identifier: MIT
#include "terminal_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace winnow::client {

std::vector<std::string> plot_curve(std::span<const double> t, std::span<const double> s, std::span<const double> fit,
                                    double t_max, int width, int height) {
  if (!(t_max > 0)) t_max = 1.0;
  std::vector<std::string> grid(static_cast<std::size_t>(height), std::string(static_cast<std::size_t>(width), ' '));
  auto put = [&](double x, double y, char c) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    const int col = std::clamp(static_cast<int>(std::lround(x / t_max * (width - 1))), 0, width - 1);
    const int row = std::clamp(static_cast<int>(std::lround((1.0 - std::clamp(y, 0.0, 1.0)) * (height - 1))), 0, height - 1);
    char& cell = grid[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)];
    if (c == '*' || cell == ' ') cell = c;
  };
  for (std::size_t i = 0; i < fit.size() && i < t.size(); ++i) put(t[i], fit[i], '.');
  for (std::size_t i = 0; i < t.size() && i < s.size(); ++i) put(t[i], s[i], '*');
  std::vector<std::string> lines;
  for (int r = 0; r < height; ++r) {
    char label[16];
    const double y = 1.0 - static_cast<double>(r) / (height - 1);
    if (r == 0 || r == height - 1 || r == (height - 1) / 2) {
      std::snprintf(label, sizeof label, "%4.2f |", y);
    } else {
      std::snprintf(label, sizeof label, "     |");
    }
    lines.push_back(std::string(r == 0 ? "S " : "  ") + label + grid[static_cast<std::size_t>(r)]);
  }
  lines.push_back("       +" + std::string(static_cast<std::size_t>(width), '-'));
  char axis[128];
  std::snprintf(axis, sizeof axis, "       0%*s%.2f s", width - 6, "", t_max);
  lines.emplace_back(axis);
  return lines;
}

std::string progress_bar(double fraction, int width) {
  fraction = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
  const int filled = static_cast<int>(std::lround(fraction * width));
  char percent[8];
  std::snprintf(percent, sizeof percent, "%4.0f%%", fraction * 100);
  return "[" + std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(width - filled), '.') +
         "] " + percent;
}

}  // namespace winnow::client
