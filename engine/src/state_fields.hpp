// SPDX-License-Identifier: MIT
#pragma once
// The engine's arrays in and out of a StateRecord (state_record.hpp): Vec3 arrays as 3 columns,
// and the checks every restored field passes (finite numbers, 0/1 flags), so that no damaged
// value reaches the state.

#include "winnow/engine/config.hpp"
#include "winnow/engine/state_record.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace winnow::engine::state_fields {

inline std::vector<double> flatten(const Vec3* v, std::size_t n) {
  std::vector<double> out(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) out[3 * i + static_cast<std::size_t>(k)] = v[i][k];
  }
  return out;
}
inline std::vector<double> flatten(const std::vector<Vec3>& v) { return flatten(v.data(), v.size()); }

/// Field `name` as `columns` finite float64 per row, `rows` rows.
inline const std::vector<double>& finite(const StateRecord& in, const std::string& name, std::size_t columns,
                                         std::size_t rows) {
  const std::vector<double>& v = in.get<double>(name, columns, rows);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      throw InvalidState("state field " + name + " holds " + number_text(v[i]) + " at value " + std::to_string(i) +
                         ", expected a finite number");
    }
  }
  return v;
}
/// Field `name` as `rows` Vec3 (3 finite columns) into `out[offset..]` (`rows` after it).
inline void read_vec3(const StateRecord& in, const std::string& name, std::size_t rows, Vec3* out) {
  const std::vector<double>& v = finite(in, name, 3, rows);
  for (std::size_t i = 0; i < rows; ++i) out[i] = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
}
inline std::vector<Vec3> vec3_rows(const StateRecord& in, const std::string& name, std::size_t rows) {
  std::vector<Vec3> out(rows);
  read_vec3(in, name, rows, out.data());
  return out;
}
/// Field `name` as `rows` flags, each 0 or 1.
inline const std::vector<std::uint8_t>& flags(const StateRecord& in, const std::string& name, std::size_t rows) {
  const std::vector<std::uint8_t>& v = in.get<std::uint8_t>(name, 1, rows);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] > 1) {
      throw InvalidState("state field " + name + " holds " + std::to_string(v[i]) + " at row " + std::to_string(i) +
                         ", expected 0 or 1");
    }
  }
  return v;
}
/// Field `name` as `rows` indices, each below `bound` (what it indexes: for the error).
inline const std::vector<std::uint32_t>& indices(const StateRecord& in, const std::string& name, std::size_t rows,
                                                 std::size_t bound, const char* what) {
  const std::vector<std::uint32_t>& v = in.get<std::uint32_t>(name, 1, rows);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] >= bound) {
      throw InvalidState("state field " + name + " holds " + std::to_string(v[i]) + " at row " + std::to_string(i) +
                         ", expected an index below " + std::to_string(bound) + " (" + what + ")");
    }
  }
  return v;
}
/// Field `name` as row starts of `row_count` rows over `entries` entries: row_count + 1 values,
/// from 0, never decreasing, the last = entries.
inline const std::vector<std::uint32_t>& row_starts(const StateRecord& in, const std::string& name,
                                                    std::size_t row_count, std::size_t entries) {
  const std::vector<std::uint32_t>& v = in.get<std::uint32_t>(name, 1, row_count + 1);
  bool ok = v.front() == 0 && v.back() == entries;
  for (std::size_t i = 1; ok && i < v.size(); ++i) ok = v[i] >= v[i - 1];
  if (!ok) {
    throw InvalidState("state field " + name + " is not a row index (expected " + std::to_string(row_count + 1) +
                       " starts from 0 to " + std::to_string(entries) + ", never decreasing)");
  }
  return v;
}

}  // namespace winnow::engine::state_fields
