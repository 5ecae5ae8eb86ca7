// SPDX-License-Identifier: MIT
#pragma once
// Two parallel building blocks of the neighbour-list rebuild whose result does not depend on the
// thread count (simulation.hpp, "Determinism"): the input is cut into contiguous blocks, the
// threads work on whole blocks, and the blocks' results are joined in block order, so 1, 2 or n
// threads write the very array the serial loop writes. One code path: one thread runs every block.
//
// - stable_counting_sort: the items 0..count−1 sorted by an integer key, stable (ascending item
//   order within a key), as start/index arrays; a histogram per block, one prefix sum over
//   (key, block) in key-major order, then each block scatters its items (the parallel radix
//   sort's counting pass; e.g. Satish, Harris & Garland 2009, "Designing efficient sorting
//   algorithms for manycore GPUs", IPDPS).
// - build_rows: a row list (start/flat, the layout of the neighbour lists) whose rows are found
//   independently: blocks of rows into per-block buffers (dynamic schedule: a dense block does
//   not hold up the others), then the buffers concatenated in row order.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace winnow::engine {

/// Sorts items 0..count−1 by key_of(i) ∈ [0, keys): afterwards the items of key k are
/// index[start[k] .. start[k+1]), in ascending order. start gets keys + 1 entries. `scratch`
/// (kept by the caller between calls: no allocation once grown) holds the histograms.
template <class KeyOf>
void stable_counting_sort(std::size_t count, std::size_t keys, KeyOf key_of, std::vector<std::uint32_t>& start,
                          std::vector<std::uint32_t>& index, int threads, std::vector<std::uint32_t>& scratch) {
  // Blocks of items (and ranges of keys) per thread; more blocks than items would be empty.
  const std::size_t blocks = std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(threads), count));
  start.resize(keys + 1);
  index.resize(count);
  // Block-major histograms, hist[b · keys + k], then the key ranges' running totals.
  scratch.assign(blocks * keys + blocks + 1, 0);
  std::uint32_t* const hist = scratch.data();
  std::uint32_t* const range_total = hist + blocks * keys;
  const auto nb = static_cast<std::ptrdiff_t>(blocks);
  auto item_begin = [&](std::ptrdiff_t b) { return static_cast<std::size_t>(b) * count / blocks; };
  auto key_begin = [&](std::ptrdiff_t b) { return static_cast<std::size_t>(b) * keys / blocks; };
#pragma omp parallel num_threads(threads)
  {
    // 1. Each block counts its items per key.
#pragma omp for schedule(static)
    for (std::ptrdiff_t b = 0; b < nb; ++b) {
      std::uint32_t* h = hist + static_cast<std::size_t>(b) * keys;
      for (std::size_t i = item_begin(b); i < item_begin(b + 1); ++i) ++h[key_of(i)];
    }
    // 2. The prefix sum over (key, block), key-major: first each key range's total, ...
#pragma omp for schedule(static)
    for (std::ptrdiff_t r = 0; r < nb; ++r) {
      std::uint32_t total = 0;
      for (std::size_t k = key_begin(r); k < key_begin(r + 1); ++k) {
        for (std::size_t b = 0; b < blocks; ++b) total += hist[b * keys + k];
      }
      range_total[r + 1] = total;
    }
#pragma omp single
    for (std::size_t r = 1; r <= blocks; ++r) range_total[r] += range_total[r - 1];
    // ... then, within each range, every (key, block) its first slot.
#pragma omp for schedule(static)
    for (std::ptrdiff_t r = 0; r < nb; ++r) {
      std::uint32_t next = range_total[r];
      for (std::size_t k = key_begin(r); k < key_begin(r + 1); ++k) {
        start[k] = next;
        for (std::size_t b = 0; b < blocks; ++b) {
          const std::uint32_t n = hist[b * keys + k];
          hist[b * keys + k] = next;
          next += n;
        }
      }
    }
    // 3. Each block writes its items, in order, from its first slot of each key.
#pragma omp for schedule(static)
    for (std::ptrdiff_t b = 0; b < nb; ++b) {
      std::uint32_t* h = hist + static_cast<std::size_t>(b) * keys;
      for (std::size_t i = item_begin(b); i < item_begin(b + 1); ++i) index[h[key_of(i)]++] = static_cast<std::uint32_t>(i);
    }
  }
  start[keys] = static_cast<std::uint32_t>(count);
}

/// Per-block buffers of build_rows (kept between rebuilds).
struct RowBlocks {
  /// One block's entries, on a cache line of its own: the threads append to neighbouring
  /// blocks at once, and vectors side by side would share the line of their end pointers.
  struct alignas(64) Block {
    std::vector<std::uint32_t> entries;
  };
  std::vector<Block> blocks;
  std::vector<std::size_t> offset;
  [[nodiscard]] std::size_t memory_bytes() const {
    std::size_t b = offset.capacity() * sizeof(std::size_t) + blocks.capacity() * sizeof(Block);
    for (const Block& e : blocks) b += e.entries.capacity() * sizeof(std::uint32_t);
    return b;
  }
};

/// Rows 0..rows−1: row(i, out) appends row i's entries to out (in the row's own order, and
/// thread-safe: it is called from several threads at once, each with its own out). Afterwards
/// row i is flat[start[i] .. start[i+1]).
template <class Row>
void build_rows(std::size_t rows, Row row, std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& flat,
                int threads, RowBlocks& blocks) {
  // A few blocks per thread, for balance (dense and sparse regions of the bed); how many does
  // not change the result, which is the rows in order.
  constexpr std::size_t blocks_per_thread = 8;
  const std::size_t nb = std::max<std::size_t>(
      1, std::min<std::size_t>(blocks_per_thread * static_cast<std::size_t>(threads), rows));
  start.resize(rows + 1);
  start[0] = 0;
  if (blocks.blocks.size() < nb) blocks.blocks.resize(nb);
  blocks.offset.assign(nb + 1, 0);
  auto row_begin = [&](std::ptrdiff_t b) { return static_cast<std::size_t>(b) * rows / nb; };
  const auto nbi = static_cast<std::ptrdiff_t>(nb);
#pragma omp parallel num_threads(threads)
  {
    // start[i + 1] holds the block's running count first, its final value below.
#pragma omp for schedule(dynamic, 1)
    for (std::ptrdiff_t b = 0; b < nbi; ++b) {
      std::vector<std::uint32_t>& out = blocks.blocks[static_cast<std::size_t>(b)].entries;
      out.clear();
      for (std::size_t i = row_begin(b); i < row_begin(b + 1); ++i) {
        row(i, out);
        start[i + 1] = static_cast<std::uint32_t>(out.size());
      }
    }
#pragma omp single
    {
      for (std::size_t b = 0; b < nb; ++b) blocks.offset[b + 1] = blocks.offset[b] + blocks.blocks[b].entries.size();
      flat.resize(blocks.offset[nb]);
    }
#pragma omp for schedule(static)
    for (std::ptrdiff_t b = 0; b < nbi; ++b) {
      const auto ub = static_cast<std::size_t>(b);
      const std::vector<std::uint32_t>& out = blocks.blocks[ub].entries;
      std::copy(out.begin(), out.end(), flat.begin() + static_cast<std::ptrdiff_t>(blocks.offset[ub]));
      const auto offset = static_cast<std::uint32_t>(blocks.offset[ub]);
      for (std::size_t i = row_begin(b); i < row_begin(b + 1); ++i) start[i + 1] += offset;
    }
  }
}

}  // namespace winnow::engine
