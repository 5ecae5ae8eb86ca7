// SPDX-License-Identifier: MIT
#include "client_bus.hpp"

#include <cstdio>
#include <iostream>
#include <random>

namespace winnow::client {

ClientBus::ClientBus(const Options& options)
    : participant([&] {
        msg::use_loopback_unless_configured();
        return options.domain_id;
      }()),
      topics(participant),
      wake(participant),
      waitset(participant),
      m_options(options) {
  waitset.attach(wake.handle(), 0);
}

std::chrono::steady_clock::time_point ClientBus::deadline(double seconds) const {
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
}

bool ClientBus::wait_until(std::chrono::steady_clock::time_point deadline, const std::function<bool()>& poll) {
  for (;;) {
    if (poll()) return true;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
    (void)waitset.wait(std::min(left, std::chrono::milliseconds(50)) + std::chrono::milliseconds(1));
  }
}

void ClientBus::say_no_server() const {
  std::cerr << "winnow: no winnowd answered on DDS domain " << m_options.domain_id << " within " << m_options.timeout_s
            << " s. Start one (`winnowd --domain " << m_options.domain_id
            << "`), pass --domain, or point CYCLONEDDS_URI at the server's network (README \"Deployment\").\n";
}

std::string make_uuid() {
  std::random_device device;
  std::mt19937_64 random((static_cast<std::uint64_t>(device()) << 32) ^ device());
  const std::uint64_t high = (random() & 0xFFFFFFFFFFFF0FFFULL) | 0x0000000000004000ULL;  // version 4
  const std::uint64_t low = (random() & 0x3FFFFFFFFFFFFFFFULL) | 0x8000000000000000ULL;   // variant 10
  char text[37];
  std::snprintf(text, sizeof text, "%08x-%04x-%04x-%04x-%012llx", static_cast<unsigned>(high >> 32),
                static_cast<unsigned>((high >> 16) & 0xFFFF), static_cast<unsigned>(high & 0xFFFF),
                static_cast<unsigned>(low >> 48), static_cast<unsigned long long>(low & 0xFFFFFFFFFFFFULL));
  return text;
}

}  // namespace winnow::client
