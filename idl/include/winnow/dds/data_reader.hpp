// SPDX-License-Identifier: MIT
#pragma once
// dds::sub::DataReader<T>: take() or read() with loans; the callback sees each sample while the
// loan is held (copy what you keep). Invalid samples (key + instance-state change only) reach
// the callback too, with info.valid_data == false.

#include "winnow/dds/topic.hpp"

#include <array>
#include <cstddef>

namespace winnow::dds {

template <class T>
class DataReader {
 public:
  DataReader(const DomainParticipant& participant, const Topic<T>& topic, const Qos& qos)
      : m_entity(dds_create_reader(participant.handle(), topic.handle(), qos.get(), nullptr),
                 "dds_create_reader") {}

  /// Takes everything available; calls fn(const T&, const dds_sample_info_t&) for each sample.
  /// Returns the number of samples seen.
  template <class Fn>
  std::size_t take(Fn&& fn, std::uint32_t mask = DDS_ANY_STATE) const {
    return drain<true>(fn, mask);
  }
  /// Like take(), but leaves the samples in the reader (marked read).
  template <class Fn>
  std::size_t read(Fn&& fn, std::uint32_t mask = DDS_ANY_STATE) const {
    return drain<false>(fn, mask);
  }
  [[nodiscard]] std::uint32_t matched_writers() const {
    dds_subscription_matched_status_t status{};
    check(dds_get_subscription_matched_status(m_entity.handle(), &status), "subscription_matched");
    return status.current_count;
  }
  [[nodiscard]] dds_entity_t handle() const { return m_entity.handle(); }

 private:
  template <bool Take, class Fn>
  std::size_t drain(Fn& fn, std::uint32_t mask) const {
    constexpr std::size_t batch = 64;
    std::size_t total = 0;
    for (;;) {
      std::array<void*, batch> samples{};
      std::array<dds_sample_info_t, batch> infos{};
      const dds_return_t n =
          Take ? dds_take_mask(m_entity.handle(), samples.data(), infos.data(), batch, batch, mask)
               : dds_read_mask(m_entity.handle(), samples.data(), infos.data(), batch, batch, mask);
      check(n, Take ? "dds_take" : "dds_read");
      if (n == 0) break;
      struct LoanGuard {
        dds_entity_t reader;
        void** samples;
        dds_return_t n;
        ~LoanGuard() { (void)dds_return_loan(reader, samples, n); }
      } guard{m_entity.handle(), samples.data(), n};
      for (dds_return_t i = 0; i < n; ++i) {
        fn(*static_cast<const T*>(samples[static_cast<std::size_t>(i)]),
           infos[static_cast<std::size_t>(i)]);
      }
      total += static_cast<std::size_t>(n);
      if (!Take || static_cast<std::size_t>(n) < batch) break;
    }
    return total;
  }

  Entity m_entity;
};

}  // namespace winnow::dds
