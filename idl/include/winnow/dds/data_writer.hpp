// SPDX-License-Identifier: MIT
#pragma once
// dds::pub::DataWriter<T>. Cyclone serialises on write, so the sample may point into caller
// memory (sequences with _release = false) that lives only for the call.

#include "winnow/dds/topic.hpp"

#include <chrono>

namespace winnow::dds {

template <class T>
class DataWriter {
 public:
  DataWriter(const DomainParticipant& participant, const Topic<T>& topic, const Qos& qos)
      : m_entity(dds_create_writer(participant.handle(), topic.handle(), qos.get(), nullptr),
                 "dds_create_writer") {}

  void write(const T& sample) const { check(dds_write(m_entity.handle(), &sample), "dds_write"); }
  /// Marks the instance of this key as deleted for every reader.
  void dispose(const T& key) const { check(dds_dispose(m_entity.handle(), &key), "dds_dispose"); }
  /// Forgets the instance (its history is released; readers see no-writers or disposed).
  void unregister(const T& key) const {
    check(dds_unregister_instance(m_entity.handle(), &key), "dds_unregister_instance");
  }
  /// Blocks until every matched reliable reader acknowledged everything written; false on timeout.
  bool wait_for_acks(std::chrono::milliseconds timeout) const {
    return dds_wait_for_acks(m_entity.handle(), DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
  }
  [[nodiscard]] std::uint32_t matched_readers() const {
    dds_publication_matched_status_t status{};
    check(dds_get_publication_matched_status(m_entity.handle(), &status), "publication_matched");
    return status.current_count;
  }
  [[nodiscard]] dds_entity_t handle() const { return m_entity.handle(); }

 private:
  Entity m_entity;
};

}  // namespace winnow::dds
