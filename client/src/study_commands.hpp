// SPDX-License-Identifier: MIT
#pragma once
// The study commands of `winnow`: sweep (a design expanded into jobs, run, tabulated) and analyse
// (the sensitivity of a finished sweep, offline). Each returns an exit code (exit_codes.hpp).

#include "client_bus.hpp"

#include <string>

namespace winnow::client {

int sweep(const Options& options, const std::string& design_file, const std::string& output, bool json);
int analyse(const Options& options, const std::string& sweep_file, const std::string& response, bool json);

}  // namespace winnow::client
