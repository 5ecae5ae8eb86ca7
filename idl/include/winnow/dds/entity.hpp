// SPDX-License-Identifier: MIT
#pragma once
// A thin RAII layer over the Cyclone DDS 0.10 C API, named after the DDS C++ API (ISO/IEC C++
// PSM: dds::domain::DomainParticipant, dds::topic::Topic, dds::pub::DataWriter, …), simplified.
// Every type owns one dds_entity_t and deletes it on destruction; they move, never copy.
// Errors are thrown as dds::Error with the C API's return code and text.

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace winnow::dds {

class Error : public std::runtime_error {
 public:
  Error(const std::string& what, dds_return_t code)
      : std::runtime_error(what + ": " + dds_strretcode(code)), m_code(code) {}
  [[nodiscard]] dds_return_t code() const { return m_code; }

 private:
  dds_return_t m_code;
};

/// Throws Error when `result` is negative (a DDS return code); returns it otherwise.
inline dds_return_t check(dds_return_t result, const char* what) {
  if (result < 0) throw Error(what, result);
  return result;
}

/// An owned entity handle (dds_delete on destruction).
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle, const char* what) : m_handle(check(handle, what)) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : m_handle(std::exchange(other.m_handle, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      m_handle = std::exchange(other.m_handle, 0);
    }
    return *this;
  }
  ~Entity() { reset(); }

  [[nodiscard]] dds_entity_t handle() const { return m_handle; }
  [[nodiscard]] explicit operator bool() const { return m_handle > 0; }

  void reset() {
    // Deleting a child after its participant is gone returns an error: nothing to do then.
    if (m_handle > 0) (void)dds_delete(m_handle);
    m_handle = 0;
  }

 private:
  dds_entity_t m_handle = 0;
};

}  // namespace winnow::dds
