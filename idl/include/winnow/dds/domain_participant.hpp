// SPDX-License-Identifier: MIT
#pragma once
// dds::domain::DomainParticipant. The domain's network configuration comes from CYCLONEDDS_URI.

#include "winnow/dds/entity.hpp"

#include <cstdint>

namespace winnow::dds {

class DomainParticipant {
 public:
  explicit DomainParticipant(std::uint32_t domain_id)
      : m_entity(dds_create_participant(domain_id, nullptr, nullptr), "dds_create_participant"),
        m_domain_id(domain_id) {}
  [[nodiscard]] dds_entity_t handle() const { return m_entity.handle(); }
  [[nodiscard]] std::uint32_t domain_id() const { return m_domain_id; }

 private:
  Entity m_entity;
  std::uint32_t m_domain_id;
};

}  // namespace winnow::dds
