// SPDX-License-Identifier: MIT
// The identity check (server_impl.hpp): no two live servers on one domain serve under one server id.
#include "server_impl.hpp"

namespace winnow::server {

void Server::Impl::handle_namesake(const ServerProcess& other) {
  // JobClaim instances are keyed by (job, server id), so two servers with one id read each other's
  // claims as their own and both run every job. A sample of another process with our id is a
  // live namesake when it was written after we started (or is the second we see from it: clocks
  // of two hosts may disagree); the one sample a dead earlier run of this server may have left
  // is neither. Of two namesakes the one that started later steps back (the earlier one holds
  // the jobs and claims already), as a second daemon on a port in use fails to start; both log
  // the conflict, naming the id, so the operator sees it on each host.
  const auto key = std::make_tuple(other.started_ns, other.host, other.pid);
  const int seen = ++m_namesakes[key];
  if (!other.fresh && seen < 2) return;
  const ServerProcess& self = m_bus.self();
  const bool other_is_older = key < std::make_tuple(self.started_ns, self.host, self.pid);
  if (other_is_older && m_serving) {
    // Once active, a sample is not enough to stop: without DDS Security any participant can write
    // a ServerInfo under our id and an early start time (the bus fuzzer did, and took the server
    // down). A real duplicate that missed the identity check is told in the log, once.
    if (m_reported.insert(key).second) {
      m_log->error("a server info names this server's id '{}' on domain {} (host {}, pid {}, started before this "
                   "one): not stopping, an active server is not taken down by a sample (forged, or a namesake "
                   "that missed the identity check); give each server its own server_id",
                   m_config.server_id, m_config.domain_id, other.host, other.pid);
    }
    return;
  }
  if (other_is_older) {
    if (!m_must_step_back) {
      m_log->error("another server with id '{}' is on domain {} (host {}, pid {}), started before this one "
                   "(host {}, pid {}): this one refuses to serve; give each server its own server_id",
                   m_config.server_id, m_config.domain_id, other.host, other.pid, self.host, self.pid);
    }
    m_must_step_back = true;
    return;
  }
  if (m_reported.insert(key).second) {
    m_log->error("another server with id '{}' is on domain {} (host {}, pid {}), started after this one: it must "
                 "refuse to serve, this one goes on; give each server its own server_id",
                 m_config.server_id, m_config.domain_id, other.host, other.pid);
    publish_info();  // a fresh sample at once tells the newcomer that we are alive
  }
}

void Server::Impl::take_peers() {
  m_bus.take_peers(
      [&](const std::string& id, bool alive, const PeerLoad& load) {
        guarded(*m_log, "server info of " + shown(id), [&] {
          if (!m_sharing.note_peer(id, alive, load) || !m_config.share_work) return;
          // New, or back after its view of us lapsed (a stall of either side): our owner claims
          // again, so that it does not take over or keep running a job we hold (README
          // "Several servers on one domain", rule 6).
          for (const auto& job : m_ledger.held()) {
            if (job->round > 0) m_sharing.say_owner_again(job->id, job->round);
          }
        });
      },
      [&](const ServerProcess& other) {
        guarded(*m_log, "server info of " + shown(m_config.server_id), [&] { handle_namesake(other); });
      });
}

bool Server::Impl::id_is_ours() {
  publish_info();  // configuring: an older namesake answers it with a fresh sample
  const auto until = Clock::now() + identity_check;
  while (Clock::now() < until && !m_must_step_back) {
    // Polled, not waited on: the other readers' conditions (requests already here) would wake it.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    take_peers();
  }
  return !m_must_step_back;
}

}  // namespace winnow::server
