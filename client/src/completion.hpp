// SPDX-License-Identifier: MIT
#pragma once
// Shell completion from the command line's own definition (CLI11's subcommands and options), so
// it cannot drift from the program: `winnow completion bash` prints it, the package installs it
// (/usr/share/bash-completion/completions/winnow).

#include <CLI/CLI.hpp>

#include <string>

namespace winnow::client {

/// A bash completion script for `program`: subcommands, then each subcommand's options and the
/// global ones; enumerated values (CLI::IsMember) after their option; file names otherwise.
[[nodiscard]] std::string bash_completion(const CLI::App& app, const std::string& program);

}  // namespace winnow::client
