// SPDX-License-Identifier: MIT
#include "winnow/engine/neighbour_grid.hpp"

#include "ordered_parallel.hpp"

#include <algorithm>
#include <cmath>

namespace winnow::engine {

void NeighbourGrid::setup(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::array<bool, 3> periodic,
                          double min_cell, std::size_t max_cells) {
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
    if (ax.periodic && cells[ua] < 3) cells[ua] = 1;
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

int NeighbourGrid::neighbour_cells(std::uint32_t cell, std::array<std::uint32_t, 27>& out) const {
  const int nx = m_axes[0].cells, ny = m_axes[1].cells, nz = m_axes[2].cells;
  const int c = static_cast<int>(cell);
  const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
  int count = 0;
  for (int dz = -1; dz <= 1; ++dz) {
    int z = cz + dz;
    if (m_axes[2].periodic) {
      if (nz == 1 && dz != 0) continue;
      z = (z + nz) % nz;
    } else if (z < 0 || z >= nz) {
      continue;
    }
    for (int dy = -1; dy <= 1; ++dy) {
      int y = cy + dy;
      if (m_axes[1].periodic) {
        if (ny == 1 && dy != 0) continue;
        y = (y + ny) % ny;
      } else if (y < 0 || y >= ny) {
        continue;
      }
      for (int dx = -1; dx <= 1; ++dx) {
        int x = cx + dx;
        if (m_axes[0].periodic) {
          if (nx == 1 && dx != 0) continue;
          x = (x + nx) % nx;
        } else if (x < 0 || x >= nx) {
          continue;
        }
        out[static_cast<std::size_t>(count++)] = static_cast<std::uint32_t>((z * ny + y) * nx + x);
      }
    }
  }
  return count;
}

}  // namespace winnow::engine
