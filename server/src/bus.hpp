// SPDX-License-Identifier: MIT
#pragma once
// The bus: the server's DDS entities (participant, topics, readers, writers, the waitset and the
// guard condition that wakes it) and every publish — JobStatus, SeparationSample, JobResult,
// ServerInfo and JobClaim. A new topic's writer and its publish go here; nothing else in the
// server builds an IDL sample. Publishing never throws (a failed write is logged); the writers are
// thread-safe, so workers publish from their own threads.

#include "winnow/archive/archive.hpp"
#include "winnow/dds/domain_participant.hpp"
#include "winnow/dds/wait_set.hpp"
#include "winnow/msg/topics.hpp"
#include "winnow/server/claim_book.hpp"
#include "winnow/server/job_runner.hpp"
#include "winnow/server/job_state.hpp"
#include "winnow/server/server.hpp"
#include "winnow/server/server_config.hpp"

#include <spdlog/logger.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace winnow::server {

/// One fit of a JobResult: `fit` (the Weibull-type fit or its logistic companion) with the raw
/// crossing times of the whole summary. Borrows fit's strings: valid while `fit` lives.
[[nodiscard]] msg::CurveFitResult fit_sample(const archive::ModelFitRecord& fit, const archive::FitRecord& whole);

/// What ServerInfo says about this server beyond its configuration.
struct ServerInfoFacts {
  LifecycleState state = LifecycleState::configuring;
  std::size_t queue_length = 0;
  int running = 0;
  std::uint64_t jobs_done = 0;
  std::vector<std::string> crop_sets;
};

/// The process behind a ServerInfo sample: two samples with one server id but another process
/// are two servers with the same id. `fresh`: written after this server started.
struct ServerProcess {
  std::string host;  ///< as shown() prints it
  std::int64_t pid = 0;
  std::int64_t started_ns = 0;
  bool fresh = false;
};

/// One JobClaim sample of another server, in plain values.
/// What another server's ServerInfo says of its load (work stealing).
struct PeerLoad {
  int free_workers = 0;         ///< workers − running − queue length of an active server, else 0
  std::uint64_t jobs_done = 0;  ///< a new value is a new word even when free_workers reads the same
  bool active = false;          ///< its state is "active": it bids for every request it reads
};

struct ClaimNews {
  std::string job_id;
  std::string server_id;
  std::optional<Claim> claim;  ///< the claim a valid sample carries
  bool lapsed = false;         ///< the claim lost liveliness or was disposed
};

class Bus {
 public:
  Bus(const ServerConfig& config, spdlog::logger& log);
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  /// Waits until a reader has data, wake() was called or the timeout passed; clears the wake.
  void wait(std::chrono::milliseconds timeout);
  /// Whether requests and crop sets wake wait() (true from the start). A reader's read condition
  /// stays triggered while it holds samples, so one whose samples are left untaken (requests
  /// while draining) must not stay attached, or wait() returns at once, for ever.
  void take_requests_from_now(bool taking);
  /// Wakes wait() (thread-safe: the signal thread and the workers call it).
  void wake() const { m_wake.trigger(); }

  // --- what arrives (each calls fn for every valid sample taken)
  template <class Fn>
  void take_crop_sets(Fn&& fn) { take_valid(m_crop_set_reader, fn); }
  /// fn(request, writer) for each valid request (writer: its writer's identity, see
  /// writer_identity); gone(job id) for each request that is no longer alive (its client disposed
  /// it or went away; the ids that fit max_string_bytes).
  template <class Fn, class Gone>
  void take_requests(Fn&& fn, Gone&& gone) {
    m_request_reader.take([&](const msg::JobRequest& request, const dds_sample_info_t& info) {
      if (info.valid_data) fn(request, identity_of(m_request_reader, info));
      const std::string_view id = msg::text(request.job_id);
      if (info.instance_state != DDS_IST_ALIVE && !id.empty() && id.size() <= m_config.max_string_bytes) {
        gone(std::string(id));
      }
    });
  }
  /// fn(cancel, writer) for each valid cancel (writer: as for take_requests).
  template <class Fn>
  void take_cancels(Fn&& fn) {
    m_cancel_reader.take([&](const msg::JobCancel& cancel, const dds_sample_info_t& info) {
      if (info.valid_data) fn(cancel, identity_of(m_cancel_reader, info));
    });
  }
  /// fn(server id, alive, PeerLoad) for each other server that appeared or spoke (alive) or went
  /// away (work stealing offers queued jobs to servers with free workers). A server id
  /// that is oversized or not UTF-8 is passed over (logged). namesake(process) for each sample
  /// of our own server id written by another process (ServerProcess says which; README
  /// "duplicate server ids").
  template <class Fn, class Namesake>
  void take_peers(Fn&& fn, Namesake&& namesake) {
    m_info_reader.take([&](const msg::ServerInfo& info, const dds_sample_info_t& sample_info) {
      const std::string_view id_view = msg::text(info.server_id);
      if (id_view == m_config.server_id) {
        if (sample_info.valid_data) {
          const bool ours = msg::text(info.host) == m_self.host && info.pid == m_self.pid &&
                            info.started_unix_ns == m_self.started_ns;
          if (!ours) namesake(process_of(info, sample_info));
        }
        return;
      }
      if (!acceptable_name("server info", "server_id", id_view)) return;
      const std::string id(id_view);
      if (sample_info.instance_state == DDS_IST_ALIVE && sample_info.valid_data) {
        const bool active = msg::text(info.state) == "active";
        const std::int64_t free = std::int64_t{info.workers} - info.running - info.queue_length;
        fn(id, true,
           PeerLoad{.free_workers = active ? static_cast<int>(std::clamp<std::int64_t>(free, 0, 1 << 20)) : 0,
                    .jobs_done = info.jobs_done,
                    .active = active});
      } else if (sample_info.instance_state != DDS_IST_ALIVE) {
        fn(id, false, PeerLoad{});
      }
    });
  }
  /// This process, as its ServerInfo names it.
  [[nodiscard]] const ServerProcess& self() const { return m_self; }
  /// The other servers' claims since the last call (ids that are empty, over max_string_bytes or
  /// not UTF-8 are passed over, logged).
  [[nodiscard]] std::vector<ClaimNews> take_claims();

  // --- what the server says
  /// JobStatus; `report` null = none (progress 1 for done, else 0). handed_over is never published.
  /// `owner` is the request's (status and list filter on it); a rejection has none to trust.
  void publish_status(const std::string& id, const std::string& owner, JobState state, const std::string& reason,
                      const ProgressReport* report = nullptr, std::int32_t attempt = 0);
  /// SeparationSample: curve points numbered from first_index.
  void publish_points(const std::string& id, std::uint32_t first_index, std::span<const double> t,
                      std::span<const double> s);
  /// JobResult (done or failed).
  void publish_result(const std::string& id, JobState state, const std::string& reason,
                      const archive::JobRecord& record, const std::string& archive_path);
  void publish_info(const ServerInfoFacts& facts);
  void write_claim(const std::string& id, ClaimState state, std::uint32_t round, std::int64_t load);
  /// Takes a job out of our transient-local status history (late readers must not get our stale
  /// status next to the owner's).
  void unregister_status(const std::string& id);
  /// Disposes and unregisters a finished job's status, result and samples (the retention).
  void dispose(const std::string& id);
  /// Disposes and unregisters this server's claim on a job: a losing or finished bid, or a done
  /// claim nobody needs any more (README "bounded claims").
  void retract_claim(const std::string& id);

 private:
  /// Whether a name from a sample (`what`: "server info") fits max_string_bytes and is UTF-8; if
  /// not, says so in one log line naming the field.
  bool acceptable_name(std::string_view what, std::string_view field, std::string_view value) const;

  template <class T, class Fn>
  static void take_valid(const dds::DataReader<T>& reader, Fn& fn) {
    reader.take([&](const T& sample, const dds_sample_info_t& info) {
      if (info.valid_data) fn(sample);
    });
  }

  /// The identity DDS Security vouches for behind a sample: `<name>` of its writer's only
  /// partition `owner.<name>` (the permissions grant a client publish rights only there). Empty
  /// when the writer is in the default partition (no security), in several, or no longer known.
  [[nodiscard]] std::string writer_identity(dds_entity_t reader, dds_instance_handle_t publication) const;
  /// writer_identity of a sample's writer when owner_from_identity asks for it (a lookup per sample), else "".
  template <class T>
  [[nodiscard]] std::string identity_of(const dds::DataReader<T>& reader, const dds_sample_info_t& info) const {
    return m_config.owner_from_identity ? writer_identity(reader.handle(), info.publication_handle) : std::string();
  }

  [[nodiscard]] ServerProcess process_of(const msg::ServerInfo& info, const dds_sample_info_t& sample_info) const;

  const ServerConfig& m_config;
  spdlog::logger& m_log;
  std::int64_t m_started_ns;
  ServerProcess m_self;
  // The participant first: everything else belongs to it.
  dds::DomainParticipant m_participant;
  msg::Topics m_topics;
  dds::DataReader<msg::CropParameterSet> m_crop_set_reader;
  dds::DataReader<msg::JobRequest> m_request_reader;
  dds::DataReader<msg::JobCancel> m_cancel_reader;
  dds::DataReader<msg::ServerInfo> m_info_reader;
  dds::DataReader<msg::JobClaim> m_claim_reader;
  dds::DataWriter<msg::JobStatus> m_status_writer;
  dds::DataWriter<msg::SeparationSample> m_sample_writer;
  dds::DataWriter<msg::JobResult> m_result_writer;
  dds::DataWriter<msg::ServerInfo> m_info_writer;
  dds::DataWriter<msg::JobClaim> m_claim_writer;
  dds::GuardCondition m_wake;
  dds::ReadCondition m_crop_set_ready, m_request_ready, m_cancel_ready, m_info_ready, m_claim_ready;
  dds::WaitSet m_waitset;
  bool m_taking_requests = true;
};

}  // namespace winnow::server
