// SPDX-License-Identifier: MIT
#include "winnow/engine/neighbour_grid.hpp"

#include "ordered_parallel.hpp"

#include <algorithm>
#include <cmath>

namespace winnow::engine {

void NeighbourGrid::setup(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::array<bool, 3> periodic,
                          double reach, std::size_t max_cells, int stencil) {
  m_stencil = std::max(1, stencil);
  const double min_cell = reach / m_stencil;
  max_cells *= static_cast<std::size_t>(m_stencil) * static_cast<std::size_t>(m_stencil) * static_cast<std::size_t>(m_stencil);
  std::array<double, 3> extent{};
  std::array<int, 3> cells{};
  for (int a = 0; a < 3; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    extent[ua] = std::max(hi[a] - lo[a], min_cell);
    cells[ua] = std::max(1, static_cast<int>(std::floor(extent[ua] / min_cell)));
  }
  // Cap the cell count: widen the widest-celled-count axes until the grid is small enough.
  auto total = [&] {
    return static_cast<std::size_t>(cells[0]) * static_cast<std::size_t>(cells[1]) * static_cast<std::size_t>(cells[2]);
  };
  while (total() > max_cells) {
    const auto a = static_cast<std::size_t>(std::max_element(cells.begin(), cells.end()) - cells.begin());
    cells[a] = std::max(1, cells[a] / 2);
  }
  for (int a = 0; a < 3; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    Axis& ax = m_axes[ua];
    ax.periodic = periodic[ua];
    if (ax.periodic && cells[ua] < 2 * m_stencil + 1) cells[ua] = 1;
    ax.origin = lo[a];
    ax.length = extent[ua];
    ax.cells = cells[ua];
    ax.inv_width = static_cast<double>(cells[ua]) / extent[ua];
  }
  m_cell_start.assign(total() + 1, 0);
}

void NeighbourGrid::bin(const Eigen::Vector3d* points, std::size_t count, int threads) {
  m_cells.resize(count);
  std::uint32_t* const cells = m_cells.data();
  const auto n = static_cast<std::ptrdiff_t>(count);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::ptrdiff_t i = 0; i < n; ++i) cells[i] = cell_of(points[i]);
  bin_cells(m_cells.data(), count, threads);
}

void NeighbourGrid::bin_cells(const std::uint32_t* cells, std::size_t count, int threads) {
  // Stable: items keep ascending order within a cell.
  stable_counting_sort(count, cell_count(), [cells](std::size_t i) { return cells[i]; }, m_cell_start, m_items, threads,
                       m_sort_scratch);
}

}  // namespace winnow::engine
