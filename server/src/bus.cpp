// SPDX-License-Identifier: MIT
#include "bus.hpp"

#include "server_support.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>

namespace winnow::server {

namespace {

char* mutable_text(const std::string& s) { return const_cast<char*>(s.c_str()); }

/// The JobStatus state of a job state; none for handed_over (another server speaks for the job).
std::optional<msg::JobState> on_the_bus(JobState state) {
  switch (state) {
    case JobState::queued: return winnow_msg_JOB_QUEUED;
    case JobState::running: return winnow_msg_JOB_RUNNING;
    case JobState::done: return winnow_msg_JOB_DONE;
    case JobState::failed: return winnow_msg_JOB_FAILED;
    case JobState::cancelled: return winnow_msg_JOB_CANCELLED;
    case JobState::rejected: return winnow_msg_JOB_REJECTED;
    case JobState::handed_over: return std::nullopt;
  }
  return std::nullopt;
}

winnow_msg_ClaimState on_the_bus(ClaimState state) {
  switch (state) {
    case ClaimState::bid: return winnow_msg_CLAIM_BID;
    case ClaimState::owner: return winnow_msg_CLAIM_OWNER;
    case ClaimState::done: return winnow_msg_CLAIM_DONE;
    case ClaimState::offered: return winnow_msg_CLAIM_OFFERED;
  }
  return winnow_msg_CLAIM_BID;
}

ClaimState from_the_bus(winnow_msg_ClaimState state) {
  return state == winnow_msg_CLAIM_OWNER  ? ClaimState::owner
         : state == winnow_msg_CLAIM_DONE ? ClaimState::done
         : state == winnow_msg_CLAIM_OFFERED ? ClaimState::offered
                                          : ClaimState::bid;
}

/// Writes one sample; a failure is logged ("cannot publish <what> <id>: …"), never thrown.
template <class T>
void write_or_warn(spdlog::logger& log, const dds::DataWriter<T>& writer, const T& sample, std::string_view what,
                   std::string_view id = {}) {
  try {
    writer.write(sample);
  } catch (const std::exception& e) {
    if (id.empty()) {
      log.warn("cannot publish {}: {}", what, e.what());
    } else {
      log.warn("cannot publish {} {}: {}", what, shown(id), e.what());
    }
  }
}

}  // namespace

msg::CurveFitResult fit_sample(const archive::ModelFitRecord& fit, const archive::FitRecord& whole) {
  msg::CurveFitResult out{};
  out.model = mutable_text(fit.model);
  out.a = fit.a;
  out.b = fit.b;
  out.a_stderr = fit.a_stderr;
  out.b_stderr = fit.b_stderr;
  out.r2 = fit.r2;
  out.rmse = fit.rmse;
  out.t50_fit_s = fit.t50_fit_s;
  out.t80_fit_s = fit.t80_fit_s;
  out.t90_fit_s = fit.t90_fit_s;
  out.t50_raw_s = whole.t50_raw_s;
  out.t80_raw_s = whole.t80_raw_s;
  out.t90_raw_s = whole.t90_raw_s;
  out.converged = fit.converged;
  out.message = mutable_text(fit.message);
  return out;
}

Bus::Bus(const ServerConfig& config, spdlog::logger& log)
    : m_config(config),
      m_log(log),
      m_started_ns(unix_ns()),
      m_self{host_name(), static_cast<std::int64_t>(getpid()), m_started_ns, true},
      m_participant(config.domain_id),
      m_topics(m_participant),
      m_crop_set_reader(m_participant, m_topics.crop_set, msg::crop_set_qos().partition(msg::any_partition)),
      m_request_reader(m_participant, m_topics.request, msg::request_qos().partition(msg::any_partition)),
      m_cancel_reader(m_participant, m_topics.cancel, msg::cancel_qos().partition(msg::any_partition)),
      m_info_reader(m_participant, m_topics.info, msg::server_info_qos()),
      m_claim_reader(m_participant, m_topics.claim, msg::claim_qos()),
      m_status_writer(m_participant, m_topics.status, msg::status_qos()),
      m_sample_writer(m_participant, m_topics.sample, msg::sample_qos()),
      m_result_writer(m_participant, m_topics.result, msg::result_qos()),
      m_info_writer(m_participant, m_topics.info, msg::server_info_qos()),
      m_claim_writer(m_participant, m_topics.claim, msg::claim_qos()),
      m_wake(m_participant),
      m_crop_set_ready(m_crop_set_reader),
      m_request_ready(m_request_reader),
      m_cancel_ready(m_cancel_reader),
      m_info_ready(m_info_reader),
      m_claim_ready(m_claim_reader),
      m_waitset(m_participant) {
  m_waitset.attach(m_wake.handle(), 0);
  m_waitset.attach(m_crop_set_ready.handle(), 1);
  m_waitset.attach(m_request_ready.handle(), 2);
  m_waitset.attach(m_cancel_ready.handle(), 3);
  m_waitset.attach(m_info_ready.handle(), 4);
  m_waitset.attach(m_claim_ready.handle(), 5);
}

std::string Bus::writer_identity(dds_entity_t reader, dds_instance_handle_t publication) const {
  // The writer's QoS as discovery brought it; null when the writer is no longer matched (it left
  // between its write and our take): no identity, so nothing it wrote is taken as its owner's.
  dds_builtintopic_endpoint_t* writer = dds_get_matched_publication_data(reader, publication);
  if (writer == nullptr) return {};
  std::string identity;
  std::uint32_t count = 0;
  char** names = nullptr;
  if (writer->qos != nullptr && dds_qget_partition(writer->qos, &count, &names)) {
    // Exactly one partition, `owner.<name>`: a writer in several could be granted one and name another.
    if (count == 1 && names[0] != nullptr) {
      const std::string_view name(names[0]);
      if (name.starts_with(msg::owner_partition_prefix)) identity = name.substr(msg::owner_partition_prefix.size());
    }
    for (std::uint32_t i = 0; i < count; ++i) dds_free(names[i]);
    dds_free(names);
  }
  dds_builtintopic_free_endpoint(writer);
  return identity;
}

void Bus::take_requests_from_now(bool taking) {
  if (taking == m_taking_requests) return;
  if (taking) {
    m_waitset.attach(m_crop_set_ready.handle(), 1);
    m_waitset.attach(m_request_ready.handle(), 2);
  } else {
    m_waitset.detach(m_crop_set_ready.handle());
    m_waitset.detach(m_request_ready.handle());
  }
  m_taking_requests = taking;
}

void Bus::wait(std::chrono::milliseconds timeout) {
  (void)m_waitset.wait(timeout);
  (void)m_wake.take_triggered();
}

ServerProcess Bus::process_of(const msg::ServerInfo& info, const dds_sample_info_t& sample_info) const {
  ServerProcess p;
  p.host = shown(msg::text(info.host), 100);
  p.pid = info.pid;
  p.started_ns = info.started_unix_ns;
  p.fresh = sample_info.source_timestamp >= m_started_ns;
  return p;
}

bool Bus::acceptable_name(std::string_view what, std::string_view field, std::string_view value) const {
  std::optional<std::string> problem;
  if (value.size() > m_config.max_string_bytes) {
    problem = std::string(field) + ": " + std::to_string(value.size()) + " bytes, at most " +
              std::to_string(m_config.max_string_bytes);
  } else {
    problem = utf8_problem(field, value);
  }
  if (problem) m_log.warn("ignored {}: {}", what, *problem);
  return !problem;
}

std::vector<ClaimNews> Bus::take_claims() {
  std::vector<ClaimNews> news;
  m_claim_reader.take([&](const msg::JobClaim& claim, const dds_sample_info_t& info) {
    const std::string_view job_id = msg::text(claim.job_id);
    const std::string_view server_id = msg::text(claim.server_id);
    if (server_id == m_config.server_id || job_id.empty() || !acceptable_name("a claim", "job_id", job_id) ||
        !acceptable_name("a claim", "server_id", server_id)) {
      return;
    }
    ClaimNews item;
    item.job_id = std::string(job_id);
    item.server_id = std::string(server_id);
    if (info.valid_data) {
      Claim c;
      c.server_id = item.server_id;
      c.state = from_the_bus(claim.state);
      c.round = claim.round;
      c.load = claim.load;
      c.seen = Clock::now();
      item.claim = std::move(c);
    }
    item.lapsed = info.instance_state != DDS_IST_ALIVE;
    news.push_back(std::move(item));
  });
  return news;
}

void Bus::publish_status(const std::string& id, const std::string& owner, JobState state, const std::string& reason,
                         const ProgressReport* report, std::int32_t attempt) {
  const auto bus_state = on_the_bus(state);
  if (!bus_state) return;
  const std::string phase = report ? report->phase : std::string(is_final(state) ? "done" : "");
  msg::JobStatus s{};
  s.job_id = mutable_text(id);
  s.state = *bus_state;
  s.reason = mutable_text(reason);
  s.phase = mutable_text(phase);
  s.progress = report ? report->progress : (state == JobState::done ? 1.0 : 0.0);
  s.simulated_s = report ? report->simulated_s : 0.0;
  s.wall_s = report ? report->wall_s : 0.0;
  s.eta_s = report ? report->eta_s : -1.0;
  s.separated_fraction = report ? report->separated_fraction : 0.0;
  s.steps = report ? report->steps : 0;
  s.server_id = mutable_text(m_config.server_id);
  s.attempt = attempt;
  s.updated_unix_ns = unix_ns();
  s.owner = mutable_text(owner);
  write_or_warn(m_log, m_status_writer, s, "status of", id);
}

void Bus::publish_points(const std::string& id, std::uint32_t first_index, std::span<const double> t,
                         std::span<const double> s) {
  msg::SeparationSample sample{};
  sample.job_id = mutable_text(id);
  sample.first_index = first_index;
  msg::borrow(sample.t_s, t.data(), t.size());
  msg::borrow(sample.fraction, s.data(), s.size());
  write_or_warn(m_log, m_sample_writer, sample, "samples of", id);
}

void Bus::publish_result(const std::string& id, JobState state, const std::string& reason,
                         const archive::JobRecord& record, const std::string& archive_path) {
  const auto bus_state = on_the_bus(state);
  if (!bus_state) return;
  msg::JobResult r{};
  r.job_id = mutable_text(id);
  r.state = *bus_state;
  r.reason = mutable_text(reason);
  r.server_id = mutable_text(m_config.server_id);
  msg::borrow(r.t_s, record.t_s.data(), record.t_s.size());
  msg::borrow(r.fraction, record.fraction.data(), record.fraction.size());
  // The curve summary (both fits and the raw crossing times), as the archive keeps it.
  r.fit = fit_sample(record.fit, record.fit);
  r.logistic_fit = fit_sample(record.fit.logistic, record.fit);
  r.archive_path = mutable_text(archive_path);
  r.released_grain_mass_kg = record.released_grain_mass_kg;
  r.straw_mass_kg = record.straw_mass_kg;
  r.grain_count = static_cast<std::uint32_t>(record.grain_count);
  r.straw_count = static_cast<std::uint32_t>(record.straw_count);
  double straw_passed = 0.0;
  for (const auto& p : record.straw_passed) straw_passed += p.mass_kg;
  r.straw_passed_mass_kg = straw_passed;
  const archive::StrawPassCounts passes = record.straw_pass_counts();
  r.straw_passed_count = static_cast<std::uint32_t>(passes.passed);
  r.straw_passed_end_on = static_cast<std::uint32_t>(passes.end_on);
  r.straw_passed_tilted = static_cast<std::uint32_t>(passes.tilted);
  r.straw_end_on_max_tilt_rad = record.straw_end_on_max_tilt_rad;
  r.steps = record.steps;
  r.dt_s = record.dt_s;
  r.wall_s = record.wall_s;
  r.reached_stop_fraction = record.reached_stop_fraction;
  write_or_warn(m_log, m_result_writer, r, "result of", id);
}

void Bus::publish_info(const ServerInfoFacts& facts) {
  const std::string& host = m_self.host;
  const std::string version = winnow_version;
  const std::string lifecycle(to_string(facts.state));
  const std::string archive_dir = std::filesystem::absolute(m_config.archive_dir).string();
  std::vector<char*> names;
  for (const auto& name : facts.crop_sets) names.push_back(mutable_text(name));
  msg::ServerInfo info{};
  info.server_id = mutable_text(m_config.server_id);
  info.host = mutable_text(host);
  info.pid = static_cast<std::int32_t>(m_self.pid);
  info.version = mutable_text(version);
  info.state = mutable_text(lifecycle);
  info.workers = m_config.resolved_workers();
  info.threads_per_job = m_config.threads_per_job;
  info.queue_length = static_cast<std::int32_t>(facts.queue_length);
  info.running = facts.running;
  info.jobs_done = facts.jobs_done;
  info.archive_dir = mutable_text(archive_dir);
  info.started_unix_ns = m_started_ns;
  info.crop_sets._buffer = names.data();
  info.crop_sets._length = info.crop_sets._maximum = static_cast<std::uint32_t>(names.size());
  info.crop_sets._release = false;
  write_or_warn(m_log, m_info_writer, info, "server info");
}

void Bus::write_claim(const std::string& id, ClaimState state, std::uint32_t round, std::int64_t load) {
  msg::JobClaim claim{};
  claim.job_id = mutable_text(id);
  claim.server_id = mutable_text(m_config.server_id);
  claim.state = on_the_bus(state);
  claim.round = round;
  claim.load = load;
  claim.claimed_unix_ns = unix_ns();
  write_or_warn(m_log, m_claim_writer, claim, "claim on", id);
}

void Bus::unregister_status(const std::string& id) {
  msg::JobStatus status{};
  status.job_id = mutable_text(id);
  (void)dds_unregister_instance(m_status_writer.handle(), &status);
}

void Bus::dispose(const std::string& id) {
  msg::JobStatus status{};
  status.job_id = mutable_text(id);
  msg::JobResult result{};
  result.job_id = mutable_text(id);
  msg::SeparationSample sample{};
  sample.job_id = mutable_text(id);
  // Errors here mean "no such instance" (e.g. a rejected job has no result): ignore them.
  (void)dds_dispose(m_status_writer.handle(), &status);
  (void)dds_unregister_instance(m_status_writer.handle(), &status);
  (void)dds_dispose(m_result_writer.handle(), &result);
  (void)dds_unregister_instance(m_result_writer.handle(), &result);
  (void)dds_unregister_instance(m_sample_writer.handle(), &sample);
}

void Bus::retract_claim(const std::string& id) {
  msg::JobClaim claim{};
  claim.job_id = mutable_text(id);
  claim.server_id = mutable_text(m_config.server_id);
  // Disposed first, so every reader hears the claim end (a bid lapses there), then unregistered,
  // so the transient-local writer drops the instance. An error means no such instance: ignored.
  (void)dds_dispose(m_claim_writer.handle(), &claim);
  (void)dds_unregister_instance(m_claim_writer.handle(), &claim);
}

}  // namespace winnow::server
