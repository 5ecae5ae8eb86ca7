// SPDX-License-Identifier: MIT
// winnowd: parse arguments → load and validate the configuration → Server(config).run().
#include "winnow/server/server.hpp"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  auto command_line = winnow::server::parse_command_line(argc, argv);
  if (!command_line.config) return command_line.exit_code;
  try {
    return winnow::server::Server(std::move(*command_line.config)).run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "winnowd: %s\n", e.what());
    return 4;  // DDS, journal or archive folder: README "Exit codes"
  }
}
