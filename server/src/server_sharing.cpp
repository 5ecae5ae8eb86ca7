// SPDX-License-Identifier: MIT
// The other servers' claims and the elections (server_impl.hpp; the rules: claim_book.hpp), and
// the end of a finished job's retention.
#include "server_impl.hpp"

namespace winnow::server {

void Server::Impl::elect() {
  Election election = m_sharing.elect();
  for (const auto& [id, reason] : election.handed_over) m_ledger.set_row_state(id, JobState::handed_over, reason);
  for (auto& job : election.won) {
    const auto error = guarded(*m_log, "job " + shown(job.id) + " (won)", [&] {
      if (job.rejection) return m_ledger.reject(job.id, *job.rejection, job.round);
      if (auto full = m_admission.queue_full(m_ledger.queued(), true)) {
        m_ledger.reject(job.id, *full, job.round);  // elected, so the verdict is ours to give
        return;
      }
      m_sharing.own(job);
      m_ledger.accept(job.id, job.request, *job.config, job.round, job.note);
    });
    if (error && !m_ledger.find(job.id)) {
      guarded(*m_log, "rejecting job " + shown(job.id), [&] {
        m_ledger.reject(job.id, "server error while accepting the job: " + *error, job.round);
      });
    }
  }
}

void Server::Impl::take_claims() {
  for (const auto& id : m_sharing.take_claims()) {
    guarded(*m_log, "claims on job " + shown(id), [&] {
      const auto job = m_ledger.find(id);
      if (!job) return;
      const auto holder = m_sharing.overruled(id, job->round);
      if (!holder) return;
      const std::string why = "handed over to server " + shown(*holder) + " (it holds the job)";
      m_log->warn("job {}: {}", id, why);
      m_sharing.stand_by(*job, *holder);
      m_ledger.hand_over(*job, why);
    });
  }
}

void Server::Impl::dispose_expired() {
  const auto limit = Clock::now() - from_seconds(m_config.retention_s);
  for (const auto& id : m_ledger.expired(limit)) {
    m_bus.dispose(id);
    if (m_config.share_work) m_sharing.retention_over(id);
    m_log->debug("disposed instances of finished job {}", shown(id));
  }
  m_sharing.purge(limit);
}

}  // namespace winnow::server
