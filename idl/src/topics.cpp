// SPDX-License-Identifier: MIT
#include "winnow/msg/topics.hpp"

#include <array>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace winnow::msg {

namespace {
constexpr std::array<std::pair<JobState, std::string_view>, 6> state_names{{
    {winnow_msg_JOB_QUEUED, "queued"},
    {winnow_msg_JOB_RUNNING, "running"},
    {winnow_msg_JOB_DONE, "done"},
    {winnow_msg_JOB_FAILED, "failed"},
    {winnow_msg_JOB_CANCELLED, "cancelled"},
    {winnow_msg_JOB_REJECTED, "rejected"},
}};
}  // namespace

std::string_view to_string(JobState state) {
  for (const auto& [value, name] : state_names) {
    if (value == state) return name;
  }
  return "unknown";
}

bool parse_state(std::string_view name, JobState& state) {
  for (const auto& [value, text_name] : state_names) {
    if (text_name == name) {
      state = value;
      return true;
    }
  }
  return false;
}

const std::string& loopback_dds_config() {
  // Exactly the configuration checked on this platform (shared/reference/dds-hdf5-notes.md).
  static const std::string xml =
      R"(<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">)"
      R"(<General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>)"
      R"(<AllowMulticast>false</AllowMulticast></General>)"
      R"(<Discovery><ParticipantIndex>auto</ParticipantIndex>)"
      R"(<MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>)"
      R"(<Peers><Peer address="127.0.0.1"/></Peers></Discovery>)"
      R"(</Domain></CycloneDDS>)";
  return xml;
}

void use_loopback_unless_configured(const std::string& fallback) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri != nullptr && *uri != '\0') return;
  setenv("CYCLONEDDS_URI", (fallback.empty() ? loopback_dds_config() : fallback).c_str(), 1);
}

void assign(char*& field, std::string_view value) {
  dds_free(field);
  field = static_cast<char*>(dds_alloc(value.size() + 1));
  std::memcpy(field, value.data(), value.size());
  field[value.size()] = '\0';
}

}  // namespace winnow::msg
