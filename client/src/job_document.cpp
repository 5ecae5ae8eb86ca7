// SPDX-License-Identifier: MIT
// Reading JSON files and turning job documents into JobRequest samples.
#include "job_document.hpp"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>

#include <pwd.h>
#include <unistd.h>

namespace winnow::client {

using nlohmann::json;

std::optional<json> read_json_file(const std::string& path, std::vector<std::string>& errors) {
  std::ifstream in(path);
  if (!in) {
    errors.push_back("cannot open " + path);
    return std::nullopt;
  }
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    errors.push_back(path + ": not valid JSON: " + e.what());
    return std::nullopt;
  }
}

std::string default_owner() {
  // With an identity (winnow --identity, WINNOW_IDENTITY) the server takes the owner from it.
  if (const char* identity = std::getenv("WINNOW_IDENTITY"); identity && *identity) return identity;
  if (const char* user = std::getenv("USER"); user && *user) return user;
  // No $USER (a systemd unit, a container, cron): the account of the effective user id.
  const uid_t uid = ::geteuid();
  if (const passwd* account = ::getpwuid(uid); account && account->pw_name && *account->pw_name) return account->pw_name;
  return "uid-" + std::to_string(uid);
}

void fill_request(const json& document, msg::JobRequest& request, std::vector<std::string>& errors) {
  std::vector<msg::FieldProblem> problems;
  msg::from_json(document, request, problems);
  for (const auto& p : problems) errors.push_back(p.message());
  if (request.job_id == nullptr) msg::assign(request.job_id, "");
  if (request.preset == nullptr) msg::assign(request.preset, "");
  if (request.crop_set_id == nullptr) msg::assign(request.crop_set_id, "");
  if (request.owner == nullptr) msg::assign(request.owner, default_owner());
  request.submitted_unix_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace winnow::client
