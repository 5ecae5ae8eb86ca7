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
      // A job moved here from an offer is accepted past max_queue: its owner let it go for our
      // bid (we bid only with room; a flood of requests in the same turn may have filled it).
      auto full = job.moved ? std::nullopt : m_admission.queue_full(m_ledger.queued(), true);
      if (full) {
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
      if (const auto taker = m_sharing.offer_taken(id)) {
        // Our offer was taken (work stealing): the job is withheld, so it moves before any start.
        job->round = std::max(job->round, m_sharing.offer_round(id));
        m_sharing.close_offer(id);
        const std::string why = "moved to server " + shown(*taker) + " (it took our offer)";
        m_log->info("job {}: {}", id, why);
        m_sharing.stand_by(*job, *taker);
        m_ledger.hand_over(*job, why);
        return;
      }
      const auto holder = m_sharing.overruled(id, job->round);
      if (!holder) {
        if (const auto rival = m_sharing.answer_rival_owner(id, job->round)) {
          m_log->warn("job {}: server {} owns it too, in a later round; ours (round {}) keeps it: owner claim written again",
                      id, shown(*rival), job->round);
        }
        return;
      }
      const std::string why = "handed over to server " + shown(*holder) + " (it holds the job)";
      m_log->warn("job {}: {}", id, why);
      m_sharing.close_offer(id);
      m_sharing.stand_by(*job, *holder);
      m_ledger.hand_over(*job, why);
    });
  }
}

void Server::Impl::settle_offers() {
  const auto kept = m_sharing.settle_offers([&](const std::string& id) {
    const auto job = m_ledger.find(id);
    return job && job->withheld;
  });
  for (const auto& [id, round] : kept) {
    guarded(*m_log, "job " + shown(id) + " (offer kept)", [&] {
      const auto job = m_ledger.find(id);
      job->round = round;
      m_ledger.put_back(job);
    });
  }
}

void Server::Impl::offer_queued(bool draining) {
  if (!m_sharing.has_peers()) return;
  std::size_t count = 0;
  if (draining) {
    count = m_ledger.waiting();  // none of our workers will start them: all go at once
  } else {
    if (m_sharing.electing()) return;  // after the burst's elections: loads and free workers settle first
    // Jobs that no worker of ours starts now, up to the free workers the others announced.
    const auto free_here = static_cast<std::size_t>(std::max(0, m_config.resolved_workers() - m_ledger.running()));
    const std::size_t waiting = m_ledger.waiting();
    count = std::min(waiting > free_here ? waiting - free_here : 0, m_sharing.offer_capacity());
  }
  if (count == 0) return;
  for (const auto& job : m_ledger.withhold(count)) {
    if (guarded(*m_log, "offering job " + shown(job->id), [&] { m_sharing.open_offer(*job, draining); })) {
      m_sharing.close_offer(job->id);
      m_ledger.put_back(job);  // not offered: ours to run, as before
    }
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
