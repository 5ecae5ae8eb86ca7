// SPDX-License-Identifier: MIT
#include "job_ledger.hpp"

#include "winnow/config/experiment_json.hpp"
#include "winnow/server/job_runner.hpp"
#include "winnow/server/request_mapping.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <spdlog/spdlog.h>

namespace winnow::server {

void JobLedger::accept(const std::string& id, const nlohmann::json& request,
                       const experiment::ValidExperiment& experiment_config, std::uint32_t round,
                       const std::string& note) {
  auto job = std::make_shared<Job>();
  job->id = id;
  job->priority = request.value("priority", 0);
  job->owner = request.value("owner", std::string());
  job->config = experiment_config;
  job->request_json = request.dump();
  job->config_json = config::to_json(experiment_config).dump();
  job->accepted_utc = utc_now();
  job->round = round;
  JournalEntry entry;
  entry.job_id = id;
  entry.priority = job->priority;
  entry.owner = job->owner;
  entry.request_json = job->request_json;
  entry.config_json = job->config_json;
  try {
    if (!m_journal.accept(entry)) {
      // Accepted before. Alone, a re-delivery: never twice. Sharing, an election won for a job
      // our journal holds unfinished (a restart) or handed over: it is ours again.
      auto existing = m_journal.find(id);
      const bool resumable = existing && may_follow(existing->state, JobState::queued);
      if (!m_config.share_work || !resumable) return;
      m_journal.set_state(id, JobState::queued, note);
      job->priority = existing->priority;
      job->attempt = existing->attempt;
      entry = *existing;
    }
  } catch (const std::exception& e) {
    m_log.error("journal: cannot accept {}: {}", id, e.what());
    return reject(id, std::string("server cannot record the job: ") + e.what(), m_config.share_work ? round : 0);
  }
  job->sequence = entry.sequence;
  if (entry.crashes >= m_config.max_attempts) return finish(*job, JobState::failed, attempts_spent(entry));
  // Accepted: the row is committed. Only now say so.
  bool cancelled_early = false;
  {
    std::lock_guard lock(m_mutex);
    if (const auto early = m_early_cancels.find(id); early != m_early_cancels.end()) {
      cancelled_early = !m_config.owner_from_identity || early->second == job->owner;
      if (!cancelled_early) {
        m_log.warn("ignored a cancel of job {} by '{}': the job's owner is '{}' (owner_from_identity)", id,
                   shown(early->second), shown(job->owner));
      }
      m_early_cancels.erase(early);
    }
  }
  if (cancelled_early) return finish(*job, JobState::cancelled, "cancelled before it was accepted");
  const JobPlan plan = job_plan(*job->config);
  job->elements = plan.elements();
  job->plan = plan_note(request, plan);
  enqueue(job, note.empty() ? job->plan : note + "; " + job->plan);
  m_log.info("accepted job {} (priority {}, owner '{}'{}{}): {}", id, job->priority, shown(job->owner),
             round > 0 ? ", election round " + std::to_string(round) : std::string(), note.empty() ? "" : "; " + note,
             job->plan);
}

namespace {

std::string duration_text(double s) {
  char buffer[64];
  if (!std::isfinite(s)) return "?";
  if (s < 90.0) {
    std::snprintf(buffer, sizeof buffer, "%.0f s", std::max(1.0, s));
  } else if (s < 5400.0) {
    std::snprintf(buffer, sizeof buffer, "%.0f min", s / 60.0);
  } else {
    std::snprintf(buffer, sizeof buffer, "%.0f h %02.0f min", std::floor(s / 3600.0), std::fmod(s, 3600.0) / 60.0);
  }
  return buffer;
}

}  // namespace

std::string JobLedger::plan_note(const nlohmann::json& request, const JobPlan& plan) const {
  const std::string preset = request.value("preset", std::string());
  std::uint64_t rated = 0;
  double r = default_rate;
  {
    std::lock_guard lock(m_rate_mutex);
    rated = m_rated_jobs;
    if (rated > 0) r = m_rate;
  }
  char numbers[256];
  std::snprintf(numbers, sizeof numbers, "%zu kernels and %zu straws (%zu segments), %.3g s simulated in %.3g steps of %.3g µs",
                plan.kernels, plan.straws, plan.segments, plan.simulated_s, plan.steps, plan.dt_s * 1e6);
  char speed[128];
  std::snprintf(speed, sizeof speed, "%.3g M element-steps/s", r / 1e6);
  return (preset.empty() ? std::string("no preset (every field given)") : "preset " + preset) + ", " + numbers +
         ": about " + duration_text(plan.steps * plan.elements() / r) + " here (" + speed +
         (rated > 0 ? ", this server's last " + std::to_string(std::min<std::uint64_t>(rated, 10)) + " job(s))"
                    : ", the default before a job has finished here)");
}

void JobLedger::restore(const JournalEntry& entry, const experiment::ValidExperiment& experiment_config) {
  auto job = std::make_shared<Job>();
  job->id = entry.job_id;
  job->priority = entry.priority;
  job->sequence = entry.sequence;
  job->owner = entry.owner;
  job->config = experiment_config;
  job->request_json = entry.request_json;
  job->config_json = entry.config_json;
  job->attempt = entry.attempt;
  job->accepted_utc = utc_now();
  if (entry.crashes >= m_config.max_attempts) return finish(*job, JobState::failed, attempts_spent(entry));
  const JobPlan plan = job_plan(experiment_config);
  job->elements = plan.elements();
  try {
    job->plan = plan_note(nlohmann::json::parse(entry.request_json), plan);
  } catch (const nlohmann::json::exception&) {
    job->plan = plan_note(nlohmann::json::object(), plan);  // the journal's request is not JSON: no preset to tell
  }
  enqueue(job, entry.attempt > 0 ? "resumed after a server restart; " + job->plan : job->plan);
}

std::string JobLedger::attempts_spent(const JournalEntry& entry) const {
  return "failed: this server died during " + std::to_string(entry.crashes) + " of the job's " +
         std::to_string(entry.attempt) + " run(s) (killed, out of memory or a crash: too large for this host?); "
         "not run again (max_attempts = " + std::to_string(m_config.max_attempts) + ")";
}

void JobLedger::enqueue(const std::shared_ptr<Job>& job, const std::string& note) {
  {
    std::lock_guard lock(m_mutex);
    m_jobs[job->id] = job;
  }
  m_bus.publish_status(job->id, job->owner, JobState::queued, note, nullptr, job->attempt);
  m_queue.push(job->priority, job->sequence, job);
}

void JobLedger::reject(const std::string& id, const std::string& reason, std::uint32_t won_round, bool keep) {
  if (won_round > 0) m_bus.write_claim(id, ClaimState::done, won_round, 0);
  m_log.warn("rejected job '{}': {}", shown(id), shown(reason, 500));
  m_bus.publish_status(id, "", JobState::rejected, reason);  // its owner may be why
  if (!keep) return m_bus.unregister_status(id);  // delivered to the readers there are, then let go
  forget(id);
}

void JobLedger::start(Job& job) {
  try {
    job.attempt = m_journal.start_attempt(job.id);
  } catch (const std::exception& e) {
    // A journal that cannot be written (a full disk, EIO) does not stop the run: its result is
    // archived as usual, and recovery finds it by its archive. Only the attempt count is missed.
    ++job.attempt;
    m_log.error("journal: cannot record the start of job {} ({}); running it all the same (this run is not "
                "counted toward max_attempts)", job.id, e.what());
  }
  job.state = JobState::running;
  ProgressReport first;
  first.phase = "filling";
  m_bus.publish_status(job.id, job.owner, JobState::running, job.plan, &first, job.attempt);
}

StopReason JobLedger::end_stopped(Job& job) {
  StopReason settled = StopReason::none;
  job.settle([&](StopReason reason, const std::string& note) {
    settled = reason;
    switch (reason) {
      case StopReason::cancel:
        return finish(job, JobState::cancelled, note);
      case StopReason::handover:
        // Another server holds the job (README "conflicts"): it publishes; we say nothing more.
        return finish(job, JobState::handed_over, note);
      case StopReason::shutdown:
      case StopReason::none:  // never asked without a reason; kept, not lost
        return requeue(job, m_config.share_work ? "interrupted by server shutdown; another server takes it over, or " +
                                                      m_config.server_id + " when it restarts"
                                                : "interrupted by server shutdown; runs again when " +
                                                      m_config.server_id + " restarts");
    }
  });
  return settled;
}

void JobLedger::stopped(Job&) { --m_running; }

void JobLedger::finish(Job& job, JobState state, const std::string& reason, const archive::JobRecord* record,
                       const std::string& archive_path) {
  const JobState from = job.state.load();
  if (!may_follow(from, state) || !(is_final(state) || state == JobState::handed_over)) {
    m_log.error("job {}: {} cannot follow {}; not recorded", job.id, to_string(state), to_string(from));
    return;
  }
  job.state = state;
  set_row_state(job.id, state, reason, archive_path);
  if (state == JobState::handed_over) {
    m_bus.unregister_status(job.id);  // another server speaks for the job now
  } else {
    if (m_config.share_work) m_bus.write_claim(job.id, ClaimState::done, job.round, 0);
    publish_end(job, state, reason, record, archive_path);
  }
  forget(job.id);
}

void JobLedger::publish_end(const Job& job, JobState state, const std::string& reason,
                            const archive::JobRecord* record, const std::string& archive_path) {
  if (state == JobState::done && record != nullptr) {
    if (job.elements > 0.0 && record->wall_s > 0.0 && record->steps > 0) {
      // The rate of this job, into a running mean that weighs the last ~10 jobs most.
      const double measured = job.elements * static_cast<double>(record->steps) / record->wall_s;
      std::lock_guard lock(m_rate_mutex);
      const double weight = m_rated_jobs == 0 ? 1.0 : std::max(0.1, 1.0 / static_cast<double>(m_rated_jobs + 1));
      m_rate = (1.0 - weight) * m_rate + weight * measured;
      ++m_rated_jobs;
    }
    m_bus.publish_result(job.id, state, reason, *record, archive_path);
    ProgressReport last;
    last.phase = "done";
    last.progress = 1.0;
    last.simulated_s = record->t_s.empty() ? 0.0 : record->t_s.back();
    last.separated_fraction = record->fraction.empty() ? 0.0 : record->fraction.back();
    last.steps = record->steps;
    last.wall_s = record->wall_s;
    last.eta_s = 0.0;
    m_bus.publish_status(job.id, job.owner, state, reason, &last, job.attempt);
    ++m_done;
    return;
  }
  if (state == JobState::failed) {
    archive::JobRecord empty;
    empty.fit = fit_record({}, {});
    m_bus.publish_result(job.id, state, reason, empty, "");
  }
  m_bus.publish_status(job.id, job.owner, state, reason, nullptr, job.attempt);
}

void JobLedger::requeue(Job& job, const std::string& reason) {
  if (!may_follow(job.state.load(), JobState::queued)) {
    m_log.error("job {}: queued cannot follow {}; not recorded", job.id, to_string(job.state.load()));
    return;
  }
  job.state = JobState::queued;
  set_row_state(job.id, JobState::queued, reason);
  m_bus.publish_status(job.id, job.owner, JobState::queued, reason, nullptr, job.attempt);
  forget(job.id);
}

bool JobLedger::cancel(const std::string& id, const std::string& reason) {
  const auto job = find(id);
  if (!job) return false;
  // Out of the queue first: then no worker can take it in between, and it ends here and now.
  // Not in the queue: a worker has it, and ends it as cancelled (JobLedger::end_stopped) unless
  // its run was done first; if the worker has settled already, the journal says how it ended.
  if (take_out(*job)) {
    finish(*job, JobState::cancelled, reason);
    m_log.info("cancelled queued job {}", id);
    return true;
  }
  if (!job->ask_stop(StopReason::cancel, reason)) return false;
  m_log.info("cancelling running job {}", id);
  return true;
}

void JobLedger::cancel_row(const JournalEntry& entry, const std::string& reason) {
  set_row_state(entry.job_id, JobState::cancelled, reason);
  if (m_config.share_work) m_bus.write_claim(entry.job_id, ClaimState::done, 0, 0);
  m_bus.publish_status(entry.job_id, entry.owner, JobState::cancelled, reason, nullptr, entry.attempt);
  m_log.info("cancelled job {} (queued in the journal, not held here)", entry.job_id);
  forget(entry.job_id);
}

void JobLedger::cancel_on_arrival(const std::string& id, const std::string& writer) {
  std::lock_guard lock(m_mutex);
  if (m_early_cancels.size() < 10000) m_early_cancels.emplace(id, writer);
}

bool JobLedger::take_out(Job& job) {
  if (job.withheld) {  // offered: in no queue, and no worker has it
    job.withheld = false;
    --m_withheld;
    return true;
  }
  return m_queue.remove(job.id);
}

std::vector<std::shared_ptr<Job>> JobLedger::withhold(std::size_t count) {
  auto jobs = m_queue.take_back(count);
  for (const auto& job : jobs) {
    job->withheld = true;
    ++m_withheld;
  }
  return jobs;
}

void JobLedger::put_back(const std::shared_ptr<Job>& job) {
  if (!job->withheld) return;
  job->withheld = false;
  m_queue.push(job->priority, job->sequence, job);
  --m_withheld;  // after the push: queued() never counts it out in between
}

void JobLedger::hand_over(Job& job, const std::string& reason) {
  if (take_out(job)) return finish(job, JobState::handed_over, reason);
  (void)job.ask_stop(StopReason::handover, reason);  // the worker journals it and publishes nothing
  m_bus.unregister_status(job.id);
}

void JobLedger::interrupt_running() {
  std::vector<std::shared_ptr<Job>> held;
  {
    std::lock_guard lock(m_mutex);  // not held while asking: a settling worker takes it in finish()
    for (const auto& [id, job] : m_jobs) held.push_back(job);
  }
  // Every job held, queued ones too: the workers take no more (they were asked to stop), and one
  // taken just before that but not started yet must not run a whole job after the drain.
  for (const auto& job : held) (void)job->ask_stop(StopReason::shutdown, "");
}

void JobLedger::set_row_state(const std::string& id, JobState state, const std::string& reason,
                              const std::string& archive_path) {
  try {
    m_journal.set_state(id, state, reason, archive_path);
  } catch (const std::exception& e) {
    m_log.error("journal: cannot record job {} as {}: {}", id, to_string(state), e.what());
  }
}

void JobLedger::republish(const JournalEntry& entry, const archive::JobRecord* record,
                          Clock::time_point finished_at) {
  if (m_config.share_work) m_bus.write_claim(entry.job_id, ClaimState::done, 0, 0);
  if (entry.state == JobState::done && record != nullptr) {
    m_bus.publish_result(entry.job_id, entry.state, "", *record, entry.archive_path);
  }
  ProgressReport last;
  last.phase = "done";
  last.progress = entry.state == JobState::done ? 1.0 : 0.0;
  m_bus.publish_status(entry.job_id, entry.owner, entry.state, entry.reason, &last, entry.attempt);
  forget(entry.job_id, finished_at);
}

std::size_t JobLedger::restore_journal() {
  std::vector<std::shared_ptr<Job>> held;
  {
    std::lock_guard lock(m_mutex);
    for (const auto& [id, job] : m_jobs) held.push_back(job);
  }
  std::size_t written = 0;
  for (const auto& job : held) {
    JournalEntry entry;
    entry.job_id = job->id;
    entry.state = job->state == JobState::running ? JobState::running : JobState::queued;
    entry.priority = job->priority;
    entry.owner = job->owner;
    entry.request_json = job->request_json;
    entry.config_json = job->config_json;
    entry.reason = "written again after the journal was found damaged";
    entry.attempt = job->attempt;
    written += m_journal.restore(entry) ? 1 : 0;
  }
  return written;
}

std::shared_ptr<Job> JobLedger::find(const std::string& id) const {
  std::lock_guard lock(m_mutex);
  const auto it = m_jobs.find(id);
  return it == m_jobs.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Job>> JobLedger::held() const {
  std::lock_guard lock(m_mutex);
  std::vector<std::shared_ptr<Job>> jobs;
  jobs.reserve(m_jobs.size());
  for (const auto& [id, job] : m_jobs) jobs.push_back(job);
  return jobs;
}

std::vector<std::string> JobLedger::expired(Clock::time_point limit) {
  std::vector<std::string> ids;
  std::lock_guard lock(m_mutex);
  while (!m_finished.empty() && m_finished.front().first <= limit) {
    m_retained.erase(m_retained.find(m_finished.front().second));
    ids.push_back(std::move(m_finished.front().second));
    m_finished.pop_front();
  }
  return ids;
}

bool JobLedger::retains(const std::string& id) const {
  std::lock_guard lock(m_mutex);
  return m_retained.contains(id);
}

void JobLedger::forget(const std::string& id, Clock::time_point finished_at) {
  std::lock_guard lock(m_mutex);
  m_jobs.erase(id);
  m_finished.emplace_back(finished_at, id);
  m_retained.insert(id);
}

}  // namespace winnow::server
