// SPDX-License-Identifier: MIT
#pragma once
// dds::topic::Topic<T>. T is an idlc-generated C struct; TopicTraits<T> names its descriptor and
// its topic name (see winnow/msg/topics.hpp).

#include "winnow/dds/domain_participant.hpp"
#include "winnow/dds/qos.hpp"

namespace winnow::dds {

template <class T>
struct TopicTraits;  // { static const dds_topic_descriptor_t* descriptor(); static const char* name(); }

template <class T>
class Topic {
 public:
  Topic(const DomainParticipant& participant, const Qos& qos)
      : m_entity(dds_create_topic(participant.handle(), TopicTraits<T>::descriptor(),
                                  TopicTraits<T>::name(), qos.get(), nullptr),
                 "dds_create_topic") {}
  [[nodiscard]] dds_entity_t handle() const { return m_entity.handle(); }

 private:
  Entity m_entity;
};

/// A sample whose strings, sequences and optionals are allocated with dds_alloc and freed with
/// the type's descriptor (dds_sample_free), so a C struct can be filled and written safely.
template <class T>
class Sample {
 public:
  Sample() : m_value{} {}
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  ~Sample() { dds_sample_free(&m_value, TopicTraits<T>::descriptor(), DDS_FREE_CONTENTS); }
  T& operator*() { return m_value; }
  T* operator->() { return &m_value; }
  const T& operator*() const { return m_value; }
  const T* operator->() const { return &m_value; }

 private:
  T m_value;
};

}  // namespace winnow::dds
