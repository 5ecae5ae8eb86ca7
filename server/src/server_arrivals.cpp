// SPDX-License-Identifier: MIT
// Requests, crop sets and cancels as the main loop takes them (server_impl.hpp): each one is
// handled on its own, and whatever it throws answers it (a request with rejected), never the server.
#include "server_impl.hpp"

namespace winnow::server {

void Server::Impl::handle_request(const msg::JobRequest& request, const std::string& writer) {
  act_on(m_admission.check(request, writer, [&](const std::string& id) {
    if (m_ledger.find(id) || m_sharing.is_candidate(id)) return true;
    if (const auto finisher = m_sharing.finished_by(id)) {
      m_log->info("job {} was finished by server {}; not running it", id, *finisher);
      return true;
    }
    if (m_ledger.retains(id)) return true;  // finished here: its final status stands
    const auto row = journal_row(id);
    // The archive is read (on the archive thread, behind any write there) only when the journal
    // has no row: then a finished <id>.h5 is the one record that the job was done here.
    const bool finished_here = !row && archived(id);
    if (row || finished_here) {
      m_log->debug("job {} already accepted: not run again", id);
      // Finished here before the retention we still keep: say so again on the claim topic while
      // the request lives, or a server that joins later would run it (issue 10, defect 8).
      if (m_config.share_work && (finished_here || (row && is_final(row->state))) && !m_ledger.retains(id)) {
        m_sharing.say_done_again(id);
      }
      return true;
    }
    return false;
  }));
}

std::optional<JournalEntry> Server::Impl::journal_row(const std::string& id) {
  try {
    return m_journal.find(id);
  } catch (const JournalError& e) {
    if (!m_journal.damaged()) throw;  // an I/O error: the request is answered with it
    m_log->error("request {}: {}", id, e.what());
    renew_journal();
    return m_journal.find(id);
  }
}

void Server::Impl::answer_failed_request(const std::string& id, const std::string& error) {
  if (m_ledger.find(id) || m_ledger.retains(id)) return;  // accepted before it threw, or finished: its status stands
  guarded(*m_log, "rejecting request " + shown(id), [&] {
    m_sharing.withdraw(id);
    m_ledger.reject(id, "server error while admitting the request: " + error);
  });
}

void Server::Impl::act_on(Verdict verdict) {
  switch (verdict.kind) {
    case Verdict::Kind::ignore:
      if (!verdict.reason.empty()) m_log->warn("{}", verdict.reason);
      return;
    case Verdict::Kind::wait:
      return;
    case Verdict::Kind::reject:
      // Decided in the election (rejecting_load): another server may find the request valid and
      // run it, and then its verdict is the job's.
      if (m_config.share_work && verdict.keep) return m_sharing.offer_rejection(verdict.id, verdict.reason);
      return m_ledger.reject(verdict.id, verdict.reason, 0, verdict.keep);
    case Verdict::Kind::admit:
      if (m_config.share_work) return m_sharing.offer(verdict.id, verdict.request, *verdict.config, false);
      if (auto full = m_admission.queue_full(m_ledger.queued(), false)) return m_ledger.reject(verdict.id, *full);
      return m_ledger.accept(verdict.id, verdict.request, *verdict.config);
  }
}

void Server::Impl::handle_crop_set(const msg::CropParameterSet& set) {
  std::string problem;
  const auto stored = m_admission.store_crop_set(set, problem);
  if (!stored) {
    m_log->warn("ignored crop set '{}': {}", shown(msg::text(set.set_id)), problem);
    return;
  }
  const auto& [id, value] = *stored;
  try {
    m_journal.put_crop_set(id, value.dump());
  } catch (const std::exception& e) {
    m_log->error("journal: cannot store crop set {}: {}", shown(id), e.what());
  }
  m_log->info("crop set '{}' stored", shown(id));
  for (auto& verdict : m_admission.check_waiting(false)) act_on_guarded(std::move(verdict));
}

void Server::Impl::act_on_guarded(Verdict verdict) {
  const std::string id = verdict.id;
  if (auto error = guarded(*m_log, "request " + shown(id), [&] { act_on(std::move(verdict)); })) {
    answer_failed_request(id, *error);
  }
}

void Server::Impl::handle_cancel(const msg::JobCancel& cancel, const std::string& writer) {
  const std::string_view id_view = msg::text(cancel.job_id);
  if (id_view.size() > m_config.max_string_bytes) return;  // no job has such an id
  if (auto problem = utf8_problem("job_id", id_view)) {
    m_log->warn("ignored a cancel: {}", *problem);  // no job has such an id either
    return;
  }
  const std::string id(id_view);
  const std::string_view reason = msg::text(cancel.reason);
  // The cancel stands whatever its reason says; a reason that is not UTF-8 is kept escaped.
  if (auto problem = utf8_problem("reason", reason)) m_log->warn("cancel of job {}: {}", shown(id), *problem);
  const std::string why = reason.empty() ? "cancelled by client" : "cancelled: " + shown(reason, 200);
  // With DDS Security the writer's identity is vouched for (its partition): only the job's owner
  // cancels it. A job not held here is checked where it is (its row below, or on arrival).
  if (m_config.owner_from_identity) {
    if (writer.empty()) {
      m_log->warn("ignored a cancel of job {}: its writer has no identity (owner_from_identity: a cancel must come "
                  "from a client in its partition {}<name>)", shown(id), msg::owner_partition_prefix);
      return;
    }
    if (const auto job = m_ledger.find(id); job && job->owner != writer) return refuse_cancel(id, writer, job->owner);
  }
  if (m_ledger.cancel(id, why)) return;
  // A job we only stand by for (another server owns it) is cancelled by its owner; the note
  // matters only if we take it over. Not seen yet: noted for its arrival, with who sent it.
  const auto row = m_journal.find(id);
  if (!row || m_sharing.is_candidate(id)) return m_ledger.cancel_on_arrival(id, writer);
  if (m_config.owner_from_identity && row->owner != writer) return refuse_cancel(id, writer, row->owner);
  // Finished here, or another server's now: nothing to do. Ours and unfinished but not held (a
  // drain interrupted it, or its worker requeued it as this cancel came): cancelled now, so it
  // does not run again after a restart.
  if (row->state == JobState::queued || row->state == JobState::running) m_ledger.cancel_row(*row, why);
}

void Server::Impl::refuse_cancel(const std::string& id, const std::string& writer, const std::string& owner) {
  m_log->warn("ignored a cancel of job {} by '{}': the job's owner is '{}' (owner_from_identity)", shown(id),
              shown(writer), shown(owner));
}

}  // namespace winnow::server
