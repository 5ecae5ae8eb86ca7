// SPDX-License-Identifier: MIT
#pragma once
// A uniform cell grid for the neighbour search: cells at least reach / stencil wide, so every
// pair closer than `reach` lies within `stencil` cells of each other along each axis (a stencil of
// (2·stencil + 1)³ cells: 27 for stencil 1; 125 for stencil 2, whose cells of half the width hold
// 15.6 reach³ of candidates against 27 reach³). Items are binned by a reference point (sphere
// centre, segment midpoint) with a stable counting sort in parallel whose result does not depend
// on the thread count (ordered_parallel.hpp): O(N + threads·cells), no allocation once the
// buffers have grown. Axes are either bounded (points outside are clamped into the edge cells,
// which keeps the search correct) or periodic (points wrap; a periodic axis with fewer than
// 2·stencil + 1 cells becomes a single cell so no pair is found twice). The number of cells is
// capped near the number of items times the stencil's cells per reach³, widening cells where the
// bodies are spread thin, so the grid's memory stays per body.

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace winnow::engine {

class NeighbourGrid {
 public:
  struct Axis {
    double origin = 0.0;
    double inv_width = 1.0;
    double length = 1.0;  ///< period (periodic axes)
    int cells = 1;
    bool periodic = false;

    [[nodiscard]] int cell(double x) const {
      int c = static_cast<int>(std::floor((x - origin) * inv_width));
      if (periodic) {
        c %= cells;
        if (c < 0) c += cells;
      } else {
        c = c < 0 ? 0 : (c >= cells ? cells - 1 : c);
      }
      return c;
    }
  };

  /// Lays the grid over [lo, hi] (periodic axes: over [lo, lo + period)) with cells at least
  /// reach / stencil wide and at most about max_cells · stencil³ cells in all.
  void setup(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::array<bool, 3> periodic, double reach,
             std::size_t max_cells, int stencil = 1);

  /// Bins items by their points with `threads` threads; afterwards the items of each cell are
  /// listed in ascending index order (the same lists for any thread count).
  void bin(const Eigen::Vector3d* points, std::size_t count, int threads);
  /// Bins the cell indices given (from cell_of) — for callers that sort their own storage.
  void bin_cells(const std::uint32_t* cells, std::size_t count, int threads);

  [[nodiscard]] std::uint32_t cell_of(const Eigen::Vector3d& x) const {
    return static_cast<std::uint32_t>(
        (static_cast<std::size_t>(m_axes[2].cell(x.z())) * static_cast<std::size_t>(m_axes[1].cells) +
         static_cast<std::size_t>(m_axes[1].cell(x.y()))) *
            static_cast<std::size_t>(m_axes[0].cells) +
        static_cast<std::size_t>(m_axes[0].cell(x.x())));
  }
  [[nodiscard]] std::size_t cell_count() const { return m_cell_start.empty() ? 0 : m_cell_start.size() - 1; }
  [[nodiscard]] const Axis& axis(int a) const { return m_axes[static_cast<std::size_t>(a)]; }
  /// Items of one cell: [begin, end) into items().
  [[nodiscard]] std::uint32_t begin(std::uint32_t cell) const { return m_cell_start[cell]; }
  [[nodiscard]] std::uint32_t end(std::uint32_t cell) const { return m_cell_start[cell + 1]; }
  [[nodiscard]] const std::vector<std::uint32_t>& items() const { return m_items; }

  /// Calls f(begin, end) for the items of every cell within the stencil of `cell` (each cell
  /// once), as runs [begin, end) into items(): the cells of one (y, z) row of the stencil are
  /// adjacent in items(), so a row is one run, or two where it wraps a periodic side.
  template <class F>
  void for_each_neighbour_run(std::uint32_t cell, F&& f) const {
    const int nx = m_axes[0].cells, ny = m_axes[1].cells, nz = m_axes[2].cells;
    const int c = static_cast<int>(cell);
    const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
    const int k = m_stencil;
    // The x runs of a row: [x0, x1] clipped, or wrapped into at most two pieces.
    int xr[2][2]{};
    int runs = 0;
    if (nx == 1) {
      xr[0][0] = xr[0][1] = 0, runs = 1;
    } else if (!m_axes[0].periodic) {
      xr[0][0] = cx - k < 0 ? 0 : cx - k, xr[0][1] = cx + k >= nx ? nx - 1 : cx + k, runs = 1;
    } else if (cx - k < 0) {
      xr[0][0] = 0, xr[0][1] = cx + k, xr[1][0] = cx - k + nx, xr[1][1] = nx - 1, runs = 2;
    } else if (cx + k >= nx) {
      xr[0][0] = cx - k, xr[0][1] = nx - 1, xr[1][0] = 0, xr[1][1] = cx + k - nx, runs = 2;
    } else {
      xr[0][0] = cx - k, xr[0][1] = cx + k, runs = 1;
    }
    const int kz = nz == 1 ? 0 : k, ky = ny == 1 ? 0 : k;
    // A cell index along a y or z axis: wrapped where it is periodic, −1 outside a walled one.
    auto wrap = [](int i, int n, bool periodic) { return periodic ? (i + n) % n : (i < 0 || i >= n ? -1 : i); };
    for (int dz = -kz; dz <= kz; ++dz) {
      const int z = wrap(cz + dz, nz, m_axes[2].periodic);
      if (z < 0) continue;
      for (int dy = -ky; dy <= ky; ++dy) {
        const int y = wrap(cy + dy, ny, m_axes[1].periodic);
        if (y < 0) continue;
        const int row = (z * ny + y) * nx;
        for (int r = 0; r < runs; ++r) {
          f(m_cell_start[static_cast<std::size_t>(row + xr[r][0])], m_cell_start[static_cast<std::size_t>(row + xr[r][1] + 1)]);
        }
      }
    }
  }
  /// Cells overlapping the box [lo, hi] (clamped or wrapped); calls f(cell) once per cell.
  template <class F>
  void for_cells_in_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, F&& f) const {
    std::array<int, 3> c0{}, n{};
    for (int a = 0; a < 3; ++a) {
      const Axis& ax = m_axes[static_cast<std::size_t>(a)];
      const int raw0 = static_cast<int>(std::floor((lo[a] - ax.origin) * ax.inv_width));
      const int raw1 = static_cast<int>(std::floor((hi[a] - ax.origin) * ax.inv_width));
      if (ax.periodic) {
        int span = raw1 - raw0 + 1;
        if (span > ax.cells) span = ax.cells;
        c0[static_cast<std::size_t>(a)] = ((raw0 % ax.cells) + ax.cells) % ax.cells;
        n[static_cast<std::size_t>(a)] = span;
      } else {
        const int a0 = raw0 < 0 ? 0 : (raw0 >= ax.cells ? ax.cells - 1 : raw0);
        const int a1 = raw1 < 0 ? 0 : (raw1 >= ax.cells ? ax.cells - 1 : raw1);
        c0[static_cast<std::size_t>(a)] = a0;
        n[static_cast<std::size_t>(a)] = a1 - a0 + 1;
      }
    }
    for (int k = 0; k < n[2]; ++k) {
      const int cz = (c0[2] + k) % m_axes[2].cells;
      for (int j = 0; j < n[1]; ++j) {
        const int cy = (c0[1] + j) % m_axes[1].cells;
        for (int i = 0; i < n[0]; ++i) {
          const int cx = (c0[0] + i) % m_axes[0].cells;
          f(static_cast<std::uint32_t>((cz * m_axes[1].cells + cy) * m_axes[0].cells + cx));
        }
      }
    }
  }
  [[nodiscard]] std::size_t memory_bytes() const {
    return (m_cell_start.capacity() + m_items.capacity() + m_cells.capacity() + m_sort_scratch.capacity()) * sizeof(std::uint32_t);
  }

 private:
  std::array<Axis, 3> m_axes{};
  int m_stencil = 1;
  std::vector<std::uint32_t> m_cell_start;
  std::vector<std::uint32_t> m_items;
  std::vector<std::uint32_t> m_cells;
  std::vector<std::uint32_t> m_sort_scratch;  ///< the counting sort's histograms
};

}  // namespace winnow::engine
