// SPDX-License-Identifier: MIT
#pragma once
// The client's end of the bus: one participant, the topics, the waitset, and reaching a server
// (wait for a match, or say that no server answered); readers and writers are made by each
// command (readers before writers, so no status of ours is missed).

#include "winnow/dds/data_writer.hpp"
#include "winnow/dds/domain_participant.hpp"
#include "winnow/dds/wait_set.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/msg/topics.hpp"

#include <chrono>
#include <deque>
#include <functional>
#include <optional>
#include <string>

namespace winnow::client {

struct Options {
  std::uint32_t domain_id = 0;
  double timeout_s = 10.0;   ///< discovery and answer timeout
  double settle_s = 0.5;     ///< status/list with no ids: how long the servers' statuses may take after the match
  /// With DDS Security: the client's identity (its certificate's CN). Requests, cancels and crop
  /// sets are written in the partition `owner.<identity>`, the only one its permissions allow,
  /// and a request's owner defaults to it. Empty: the default partition (README "Security").
  std::string identity;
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

  /// Waits up to --timeout until a server matches `endpoint` (a writer: a server's reader; a
  /// reader: a server's writer). On timeout it says on stderr that no winnowd answered and what
  /// to do, and returns false: the command then exits with exit_code::no_answer.
  template <class Endpoint>
  [[nodiscard]] bool reach_server(const Endpoint& endpoint) {
    if (wait_until(deadline(m_options.timeout_s), [&] { return matched(endpoint) > 0; })) return true;
    say_no_server();
    return false;
  }
  /// Opens a writer on `topic` (requests, cancels, crop sets: in the identity's partition, see
  /// Options::identity) and reaches a server with it (reach_server); nullopt when none answered
  /// (already said on stderr).
  template <class T>
  [[nodiscard]] std::optional<dds::DataWriter<T>> open_writer(const dds::Topic<T>& topic, const dds::Qos& qos) {
    dds::Qos writer_qos = qos;
    if (!m_options.identity.empty()) writer_qos.partition(msg::owner_partition(m_options.identity).c_str());
    std::optional<dds::DataWriter<T>> writer(std::in_place, participant, topic, writer_qos);
    if (!reach_server(*writer)) writer.reset();
    return writer;
  }

  [[nodiscard]] std::chrono::steady_clock::time_point deadline(double seconds) const;
  const Options& options() const { return m_options; }

 private:
  template <class Endpoint>
  static std::uint32_t matched(const Endpoint& endpoint) {
    if constexpr (requires { endpoint.matched_readers(); }) {
      return endpoint.matched_readers();
    } else {
      return endpoint.matched_writers();
    }
  }
  void say_no_server() const;

  Options m_options;
  std::deque<dds::ReadCondition> m_conditions;
};

/// A DDS string field as a std::string ("" for null).
[[nodiscard]] inline std::string text_of(const char* s) { return std::string(msg::text(s)); }

/// A UUID version 4 (random), e.g. "3f0c…-4…-a…"; std::random_device seeds std::mt19937_64.
[[nodiscard]] std::string make_uuid();

}  // namespace winnow::client
