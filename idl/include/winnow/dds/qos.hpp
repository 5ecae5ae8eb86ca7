// SPDX-License-Identifier: MIT
#pragma once
// dds::core::policy in one builder: Qos().reliable().transient_local().keep_last(1).

#include "winnow/dds/entity.hpp"

#include <chrono>
#include <cstdint>

namespace winnow::dds {

class Qos {
 public:
  Qos() : m_qos(dds_create_qos()) {}
  Qos(const Qos& other) : m_qos(dds_create_qos()) { dds_copy_qos(m_qos, other.m_qos); }
  Qos& operator=(const Qos& other) {
    if (this != &other) dds_copy_qos(m_qos, other.m_qos);
    return *this;
  }
  ~Qos() { dds_delete_qos(m_qos); }

  Qos& reliable(std::chrono::milliseconds max_blocking = std::chrono::milliseconds(1000)) {
    dds_qset_reliability(m_qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(max_blocking.count()));
    return *this;
  }
  Qos& best_effort() {
    dds_qset_reliability(m_qos, DDS_RELIABILITY_BEST_EFFORT, 0);
    return *this;
  }
  Qos& transient_local() {
    dds_qset_durability(m_qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    return *this;
  }
  Qos& volatile_durability() {
    dds_qset_durability(m_qos, DDS_DURABILITY_VOLATILE);
    return *this;
  }
  Qos& keep_last(std::int32_t depth) {
    dds_qset_history(m_qos, DDS_HISTORY_KEEP_LAST, depth);
    return *this;
  }
  Qos& keep_all() {
    dds_qset_history(m_qos, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    return *this;
  }
  /// Automatic liveliness with this lease: readers see the writer's instances go not-alive
  /// this long after its process died.
  Qos& liveliness_automatic(std::chrono::milliseconds lease) {
    dds_qset_liveliness(m_qos, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(lease.count()));
    return *this;
  }
  Qos& ownership_exclusive(std::int32_t strength) {
    dds_qset_ownership(m_qos, DDS_OWNERSHIP_EXCLUSIVE);
    dds_qset_ownership_strength(m_qos, strength);
    return *this;
  }
  Qos& ownership_exclusive() {
    dds_qset_ownership(m_qos, DDS_OWNERSHIP_EXCLUSIVE);
    return *this;
  }
  /// Whether a writer disposes its instances when it unregisters them (and when it is deleted).
  Qos& autodispose(bool enabled) {
    dds_qset_writer_data_lifecycle(m_qos, enabled);
    return *this;
  }

  /// One partition (a name, or a pattern with * and ? that a reader matches names with).
  Qos& partition(const char* name) {
    dds_qset_partition1(m_qos, name);
    return *this;
  }

  [[nodiscard]] const dds_qos_t* get() const { return m_qos; }

 private:
  dds_qos_t* m_qos;
};

}  // namespace winnow::dds
