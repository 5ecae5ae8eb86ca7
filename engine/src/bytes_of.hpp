// SPDX-License-Identifier: MIT
#pragma once
// Memory accounting of the engine's arrays (Simulation::memory_bytes).

#include <cstddef>
#include <vector>

namespace winnow::engine {

/// Bytes held by a vector (its capacity, not its size).
template <class T>
std::size_t bytes_of(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

}  // namespace winnow::engine
