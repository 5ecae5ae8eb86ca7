// SPDX-License-Identifier: MIT
// StatusBoard, JobReaders and wait_result: following jobs by their statuses and results.
#include "status_board.hpp"

namespace winnow::client {

using nlohmann::json;

void StatusBoard::take(const dds::DataReader<msg::JobStatus>& reader) {
  reader.take([&](const msg::JobStatus& s, const dds_sample_info_t& info) {
    if (info.valid_data) latest[text_of(s.job_id)] = msg::to_json(s);
  });
}

const json* StatusBoard::find(const std::string& id) const {
  auto it = latest.find(id);
  return it == latest.end() ? nullptr : &it->second;
}

JobReaders::JobReaders(ClientBus& bus)
    : statuses(bus.participant, bus.topics.status, msg::status_qos()),
      results(bus.participant, bus.topics.result, msg::result_qos()) {
  bus.watch(statuses);
  bus.watch(results);
}

bool final_state(const json& status) {
  const std::string s = status.value("state", "");
  return s == "done" || s == "failed" || s == "cancelled" || s == "rejected";
}

bool ended_without_result(const json& status) { return final_state(status) && status.value("state", "") != "done"; }

std::optional<json> wait_result(ClientBus& bus, const JobReaders& readers, StatusBoard& board, const std::string& id,
                                std::chrono::steady_clock::time_point deadline, bool with_curve) {
  std::optional<json> found;
  bus.wait_until(deadline, [&] {
    readers.results.take([&](const msg::JobResult& r, const dds_sample_info_t& info) {
      if (info.valid_data && text_of(r.job_id) == id) found = msg::to_json(r, with_curve);
    });
    board.take(readers.statuses);
    if (found) return true;
    const json* s = board.find(id);
    return s != nullptr && ended_without_result(*s);
  });
  return found;
}

}  // namespace winnow::client
