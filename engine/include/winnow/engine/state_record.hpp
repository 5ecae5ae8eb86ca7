// SPDX-License-Identifier: MIT
#pragma once
// A state as named arrays of plain numbers: the content of a checkpoint. Each field has a name,
// a column count and its values row after row (a Vec3 array is 3 columns). The engine and the
// experiment fill one (Simulation::state, experiment::run_experiment) and read one back
// (Simulation::restore); the archive layer writes it to a file (archive/checkpoint.hpp) knowing
// nothing of what the fields mean. Reading is strict: a missing field or one of another type or
// shape throws InvalidState naming it, so a damaged or foreign record never reaches a state.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace winnow::engine {

/// A state record that does not fit what reads it; the message names the field, what it holds
/// and what was expected.
class InvalidState : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StateField {
  using Values =
      std::variant<std::vector<double>, std::vector<std::uint64_t>, std::vector<std::uint32_t>, std::vector<std::uint8_t>>;
  std::string name;
  std::size_t columns = 1;
  Values values;
  [[nodiscard]] std::size_t size() const {
    return std::visit([](const auto& v) { return v.size(); }, values);
  }
  [[nodiscard]] std::size_t rows() const { return columns > 0 ? size() / columns : 0; }
};

/// The element type's name in errors.
template <class T>
constexpr const char* state_type_name() {
  if constexpr (std::is_same_v<T, double>) return "float64";
  if constexpr (std::is_same_v<T, std::uint64_t>) return "uint64";
  if constexpr (std::is_same_v<T, std::uint32_t>) return "uint32";
  if constexpr (std::is_same_v<T, std::uint8_t>) return "uint8";
}

class StateRecord {
 public:
  static constexpr std::size_t any_rows = std::numeric_limits<std::size_t>::max();

  std::vector<StateField> fields;

  template <class T>
  void put(std::string name, std::vector<T> values, std::size_t columns = 1) {
    fields.push_back({std::move(name), columns, StateField::Values(std::move(values))});
  }
  template <class T>
  void put_scalar(std::string name, T value) {
    put(std::move(name), std::vector<T>{value});
  }
  [[nodiscard]] const StateField* find(std::string_view name) const {
    for (const StateField& f : fields) {
      if (f.name == name) return &f;
    }
    return nullptr;
  }
  /// Field `name` as T values, `columns` wide and `rows` rows (any_rows: any); throws InvalidState.
  template <class T>
  [[nodiscard]] const std::vector<T>& get(std::string_view name, std::size_t columns, std::size_t rows = any_rows) const {
    const StateField* f = find(name);
    if (f == nullptr) throw InvalidState("state field " + std::string(name) + " is missing");
    const auto* values = std::get_if<std::vector<T>>(&f->values);
    if (values == nullptr) {
      throw InvalidState("state field " + std::string(name) + " does not hold " + state_type_name<T>() + " values");
    }
    if (f->columns != columns || values->size() % columns != 0) {
      throw InvalidState("state field " + std::string(name) + " has " + std::to_string(f->columns) + " columns, expected " +
                         std::to_string(columns));
    }
    if (rows != any_rows && values->size() != rows * columns) {
      throw InvalidState("state field " + std::string(name) + " has " + std::to_string(values->size() / columns) +
                         " rows, expected " + std::to_string(rows));
    }
    return *values;
  }
  template <class T>
  [[nodiscard]] T scalar(std::string_view name) const {
    return get<T>(name, 1, 1)[0];
  }
};

}  // namespace winnow::engine
