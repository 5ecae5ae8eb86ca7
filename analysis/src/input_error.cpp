// SPDX-License-Identifier: MIT
#include "winnow/analysis/input_error.hpp"

#include <utility>

namespace winnow::analysis {
namespace {

std::string join(const std::string& context, const std::vector<std::string>& errors) {
  std::string out = context + ": ";
  for (std::size_t i = 0; i < errors.size(); ++i) out += (i ? "; " : "") + errors[i];
  return out;
}

}  // namespace

InputError::InputError(const std::string& context, std::vector<std::string> errors)
    : std::invalid_argument(join(context, errors)), m_errors(std::move(errors)) {}

}  // namespace winnow::analysis
