// SPDX-License-Identifier: MIT
#pragma once
// A uniform cell grid for the neighbour search: cells at least `min_cell` wide, so every pair
// closer than that lies in the same or in adjacent cells (27-cell stencil). Items are binned by a
// reference point (sphere centre, segment midpoint) with a stable counting sort in parallel
// whose result does not depend on the thread count (ordered_parallel.hpp): O(N + threads·cells),
// no allocation once the buffers have grown. Axes are either bounded (points outside are clamped
// into the edge cells, which keeps the search correct) or periodic (points wrap; a periodic axis
// with fewer than 3 cells becomes a single cell so no pair is found twice). The number of cells
// is capped near the number of items, widening cells where the bodies are spread thin, so the
// grid's memory stays per body.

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
  /// min_cell wide and at most about max_cells cells in all.
  void setup(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::array<bool, 3> periodic, double min_cell,
             std::size_t max_cells);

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

  /// The (up to 27) distinct cells adjacent to or equal to `cell`, written to out; returns count.
  int neighbour_cells(std::uint32_t cell, std::array<std::uint32_t, 27>& out) const;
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
  std::vector<std::uint32_t> m_cell_start;
  std::vector<std::uint32_t> m_items;
  std::vector<std::uint32_t> m_cells;
  std::vector<std::uint32_t> m_sort_scratch;  ///< the counting sort's histograms
};

}  // namespace winnow::engine
