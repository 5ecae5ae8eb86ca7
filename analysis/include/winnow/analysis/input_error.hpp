// SPDX-License-Identifier: MIT
#pragma once
// The one error type of winnow::analysis for bad input: a std::invalid_argument that carries
// every problem found, each naming the field, the value and what was expected, so a caller can
// show all of them at once. what() is "<context>: <error 1>; <error 2>; …".

#include <stdexcept>
#include <string>
#include <vector>

namespace winnow::analysis {

class InputError : public std::invalid_argument {
 public:
  InputError(const std::string& context, std::vector<std::string> errors);
  [[nodiscard]] const std::vector<std::string>& errors() const noexcept { return m_errors; }

 private:
  std::vector<std::string> m_errors;
};

}  // namespace winnow::analysis
