// SPDX-License-Identifier: MIT
// The DDS Security modes of service_probe (README "Security"; test_security_*.sh). Each runs with
// whatever CYCLONEDDS_URI the test gives it: plain loopback (an unauthenticated participant) or
// loopback plus an identity's Security fragment from deploy/security/make-identities.sh.
#include "security_probe.hpp"

#include "bus_fuzz.hpp"

#include "winnow/dds/domain_participant.hpp"
#include "winnow/msg/topics.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstring>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <numeric>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace winnow::probe {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// The partition an identity writes requests in ($WINNOW_IDENTITY, as winnow --identity), else the default one.
dds::Qos in_own_partition(dds::Qos qos) {
  const char* identity = std::getenv("WINNOW_IDENTITY");
  if (identity != nullptr && *identity != '\0') qos.partition(msg::owner_partition(identity).c_str());
  return qos;
}

/// The endpoints of other participants matched with `endpoint` (a writer's readers or a reader's
/// writers): this probe's own claim and info writers match its own readers, which do not count.
std::uint32_t foreign_matches(dds_entity_t endpoint, bool is_writer, const dds_guid_t& self) {
  std::array<dds_instance_handle_t, 64> handles{};
  const dds_return_t n = is_writer ? dds_get_matched_subscriptions(endpoint, handles.data(), handles.size())
                                   : dds_get_matched_publications(endpoint, handles.data(), handles.size());
  std::uint32_t count = 0;
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 64); ++i) {
    dds_builtintopic_endpoint_t* other = is_writer ? dds_get_matched_subscription_data(endpoint, handles[i])
                                                   : dds_get_matched_publication_data(endpoint, handles[i]);
    if (other == nullptr) continue;
    if (std::memcmp(&other->participant_key, &self, sizeof self) != 0) ++count;
    dds_builtintopic_free_endpoint(other);
  }
  return count;
}

}  // namespace

int unauthenticated(std::uint32_t domain, double seconds) {
  msg::use_loopback_unless_configured();
  dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  // Every endpoint a client or a server has, each in the partitions the real ones use: a match of
  // any of them with the service (its readers of requests, cancels, crop sets; its writers of
  // status, samples, results, server info and claims; its claim and info readers) is counted.
  const dds::DataWriter<msg::JobRequest> request(participant, topics.request, msg::request_qos());
  const dds::DataWriter<msg::JobCancel> cancel(participant, topics.cancel, msg::cancel_qos());
  const dds::DataWriter<msg::CropParameterSet> crop_set(participant, topics.crop_set, msg::crop_set_qos());
  const dds::DataWriter<msg::JobClaim> claim_writer(participant, topics.claim, msg::claim_qos());
  const dds::DataWriter<msg::ServerInfo> info_writer(participant, topics.info, msg::server_info_qos());
  const dds::DataReader<msg::JobStatus> status(participant, topics.status, msg::status_qos());
  const dds::DataReader<msg::SeparationSample> sample(participant, topics.sample, msg::sample_qos());
  const dds::DataReader<msg::JobResult> result(participant, topics.result, msg::result_qos());
  const dds::DataReader<msg::ServerInfo> info(participant, topics.info, msg::server_info_qos());
  const dds::DataReader<msg::JobClaim> claim(participant, topics.claim, msg::claim_qos());
  dds_guid_t self{};
  (void)dds_get_guid(participant.handle(), &self);
  json matched = json::object();  // the most each endpoint matched at one moment of the window
  std::uint32_t any = 0;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    const json now = json{{"JobRequest writer", foreign_matches(request.handle(), true, self)},
                   {"JobCancel writer", foreign_matches(cancel.handle(), true, self)},
                   {"CropParameterSet writer", foreign_matches(crop_set.handle(), true, self)},
                   {"JobClaim writer", foreign_matches(claim_writer.handle(), true, self)},
                   {"ServerInfo writer", foreign_matches(info_writer.handle(), true, self)},
                   {"JobStatus reader", foreign_matches(status.handle(), false, self)},
                   {"SeparationSample reader", foreign_matches(sample.handle(), false, self)},
                   {"JobResult reader", foreign_matches(result.handle(), false, self)},
                   {"ServerInfo reader", foreign_matches(info.handle(), false, self)},
                   {"JobClaim reader", foreign_matches(claim.handle(), false, self)}};
    for (const auto& [name, n] : now.items()) {
      const std::uint32_t most = std::max(n.get<std::uint32_t>(), matched.value(name, 0U));
      matched[name] = most;
      any = std::max(any, most);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::cout << json{{"matched", matched}}.dump() << "\n";
  return any == 0 ? 0 : 1;
}

int forge(std::uint32_t domain, const std::string& job_id, const std::string& server_id) {
  msg::use_loopback_unless_configured();
  dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  json report;
  int written = 0;
  // Creates the writer (a client identity's permissions refuse it: "Not Allowed By Security"), and
  // if it exists, writes the forgery once a reader matched and waits for its acknowledgement.
  auto attempt = [&]<class T>(const char* what, const dds::Topic<T>& topic, const dds::Qos& qos, auto&& fill) {
    std::optional<dds::DataWriter<T>> writer;
    try {
      writer.emplace(participant, topic, qos);
    } catch (const dds::Error& e) {
      report[what] = std::string("refused: ") + e.what();
      return;
    }
    const auto deadline = Clock::now() + scaled(std::chrono::seconds(3));
    while (writer->matched_readers() == 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    dds::Sample<T> sample;
    fill(*sample);
    try {
      writer->write(*sample);
      (void)writer->wait_for_acks(std::chrono::milliseconds(2000));
      report[what] = "written (" + std::to_string(writer->matched_readers()) + " reader(s) matched)";
      ++written;
    } catch (const dds::Error& e) {
      report[what] = std::string("write refused: ") + e.what();
    }
    // Transient-local: the forgery stays offered while the writer lives; keep it a moment so a
    // server's reader surely has it.
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  };
  const auto now_ns = unix_now_ns();
  // A done claim by a server that does not exist: the real owner would stop (claims: a done claim is final).
  attempt("JobClaim", topics.claim, msg::claim_qos(), [&](msg::JobClaim& c) {
    msg::assign(c.job_id, job_id);
    msg::assign(c.server_id, "forger");
    c.state = winnow_msg_CLAIM_DONE;
    c.round = 1000;
    c.load = -1;
    c.claimed_unix_ns = now_ns;
  });
  // A cancelled status in the owner's name.
  attempt("JobStatus", topics.status, msg::status_qos(), [&](msg::JobStatus& s) {
    msg::assign(s.job_id, job_id);
    s.state = winnow_msg_JOB_CANCELLED;
    msg::assign(s.reason, "forged");
    msg::assign(s.phase, "forged");
    msg::assign(s.server_id, server_id);
    msg::assign(s.owner, "forger");
    s.updated_unix_ns = now_ns;
  });
  // A failed result in the owner's name.
  attempt("JobResult", topics.result, msg::result_qos(), [&](msg::JobResult& r) {
    msg::assign(r.job_id, job_id);
    r.state = winnow_msg_JOB_FAILED;
    msg::assign(r.reason, "forged");
    msg::assign(r.server_id, server_id);
    msg::assign(r.archive_path, "");
    msg::assign(r.fit.model, "");
    msg::assign(r.fit.message, "");
    msg::assign(r.logistic_fit.model, "");
    msg::assign(r.logistic_fit.message, "");
  });
  // A namesake of the server that started long ago (README "duplicate server ids").
  attempt("ServerInfo", topics.info, msg::server_info_qos(), [&](msg::ServerInfo& i) {
    msg::assign(i.server_id, server_id);
    msg::assign(i.host, "forger");
    i.pid = 1;
    msg::assign(i.version, "forged");
    msg::assign(i.state, "active");
    msg::assign(i.archive_dir, "");
    i.started_unix_ns = 1;
  });
  std::cout << json{{"forgeries", report}, {"written", written}}.dump() << "\n";
  return written == 0 ? 0 : 1;
}

int round_trip(std::uint32_t domain, int count) {
  const auto t0 = Clock::now();
  msg::use_loopback_unless_configured();
  dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  const dds::DataReader<msg::JobStatus> statuses(participant, topics.status, msg::status_qos());
  const dds::DataWriter<msg::JobRequest> writer(participant, topics.request, in_own_partition(msg::request_qos()));
  // Discovery: from before the participant until the server's request reader and status writer
  // both matched (what a client waits for before its first answer can come).
  while (writer.matched_readers() == 0 || statuses.matched_writers() == 0) {
    if (seconds_since(t0) > std::chrono::duration<double>(scaled(std::chrono::seconds(20))).count()) {
      std::cerr << "no server\n";
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const double discovery_s = seconds_since(t0);
  const char* identity = std::getenv("WINNOW_IDENTITY");
  std::vector<double> rtt_ms;
  for (int i = 0; i < count; ++i) {
    // A request for a preset no server has: rejected at admission, no journal, no engine. The
    // round trip is the bus both ways plus the server's admission.
    dds::Sample<msg::JobRequest> r;
    const std::string id = "rtt-" + std::to_string(unix_now_ns()) + "-" + std::to_string(i);
    msg::assign(r->job_id, id);
    msg::assign(r->preset, "no-such-preset");
    msg::assign(r->crop_set_id, "");
    msg::assign(r->owner, identity ? identity : "");
    const auto sent = Clock::now();
    writer.write(*r);
    bool answered = false;
    while (!answered) {
      statuses.take([&](const msg::JobStatus& s, const dds_sample_info_t& info) {
        if (info.valid_data && msg::text(s.job_id) == id && s.state == winnow_msg_JOB_REJECTED) answered = true;
      });
      if (!answered) {
        if (seconds_since(sent) > 10) {
          std::cerr << "no answer to " << id << "\n";
          return 3;
        }
        std::this_thread::sleep_for(std::chrono::microseconds(50));
      }
    }
    rtt_ms.push_back(seconds_since(sent) * 1e3);
  }
  const double mean = std::accumulate(rtt_ms.begin(), rtt_ms.end(), 0.0) / static_cast<double>(rtt_ms.size());
  double ss = 0;
  for (double x : rtt_ms) ss += (x - mean) * (x - mean);
  std::sort(rtt_ms.begin(), rtt_ms.end());
  std::cout << json{{"discovery_s", discovery_s},
                    {"rtt_ms_mean", mean},
                    {"rtt_ms_sd", rtt_ms.size() > 1 ? std::sqrt(ss / static_cast<double>(rtt_ms.size() - 1)) : 0.0},
                    {"rtt_ms_median", rtt_ms[rtt_ms.size() / 2]},
                    {"rtt_ms_min", rtt_ms.front()},
                    {"rtt_ms_max", rtt_ms.back()},
                    {"count", rtt_ms.size()}}
                   .dump()
            << "\n";
  return 0;
}

}  // namespace winnow::probe
