// SPDX-License-Identifier: MIT
#pragma once
// The client's JSON edge: reading a JSON file, and a job document becoming a JobRequest sample.

#include "winnow/msg/json_mapping.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace winnow::client {

/// The JSON document in `path`; nullopt after appending "cannot open …" or "…: not valid JSON: …".
[[nodiscard]] std::optional<nlohmann::json> read_json_file(const std::string& path, std::vector<std::string>& errors);

/// The owner of a request that names none: $WINNOW_IDENTITY (winnow --identity), else $USER, else
/// the account name of the effective user id (else "uid-<n>"); never empty.
[[nodiscard]] std::string default_owner();
/// Builds the IDL request from a job document (README "Client CLI"); problems are appended.
/// Absent strings become "", the owner defaults to default_owner(), and the submit time is now.
void fill_request(const nlohmann::json& document, msg::JobRequest& request, std::vector<std::string>& errors);

}  // namespace winnow::client
