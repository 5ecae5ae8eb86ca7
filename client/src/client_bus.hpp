// SPDX-License-Identifier: MIT
#pragma once
// The client's end of the bus: one participant and the topics; readers and writers are made by
// each command (readers before writers, so no status of ours is missed).

#include "winnow/dds/domain_participant.hpp"
#include "winnow/dds/wait_set.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/msg/topics.hpp"

#include <chrono>
#include <deque>
#include <functional>

namespace winnow::client {

struct Options {
  std::uint32_t domain_id = 0;
  double timeout_s = 10.0;   ///< discovery and answer timeout
};

class ClientBus {
 public:
  explicit ClientBus(const Options& options);

  dds::DomainParticipant participant;
  msg::Topics topics;
  dds::GuardCondition wake;
  dds::WaitSet waitset;

  /// Attaches a reader's data-available condition to the waitset.
  template <class T>
  void watch(const dds::DataReader<T>& reader) {
    m_conditions.emplace_back(reader);
    waitset.attach(m_conditions.back().handle(), static_cast<dds_attach_t>(m_conditions.size()));
  }
  /// Calls `poll` after every wake-up until it returns true or the deadline passes; false on timeout.
  bool wait_until(std::chrono::steady_clock::time_point deadline, const std::function<bool()>& poll);
  /// Waits until a writer has a matching reader (a server); false on timeout.
  template <class T>
  bool wait_for_reader(const dds::DataWriter<T>& writer, std::chrono::steady_clock::time_point deadline) {
    return wait_until(deadline, [&] { return writer.matched_readers() > 0; });
  }

  [[nodiscard]] std::chrono::steady_clock::time_point deadline(double seconds) const;
  const Options& options() const { return m_options; }

 private:
  Options m_options;
  std::deque<dds::ReadCondition> m_conditions;
};

/// A UUID version 4 (random), e.g. "3f0c…-4…-a…"; std::random_device seeds std::mt19937_64.
[[nodiscard]] std::string make_uuid();

}  // namespace winnow::client
