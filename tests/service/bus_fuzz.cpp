// SPDX-License-Identifier: MIT
// service_probe fuzz DOMAIN SAMPLES SEED: the bus fuzzer (issue 10). Writes SAMPLES raw samples,
// seeded, on every topic of the bus — those a client writes (JobRequest, CropParameterSet,
// JobCancel) and, with security off, those only servers write (ServerInfo and JobClaim, forged,
// and JobStatus, JobResult and SeparationSample, which no server reads) — then waits for the
// answers. Values: strings not UTF-8, of 0, 247–257 and 10⁶ bytes; NaN, ±Inf, ±1e308, 0 and
// negatives in every numeric member; sequences of 0, 1001 and 10⁶ elements; unknown presets and
// crop sets; claims and server infos under the real servers' ids. Every request has its own job
// id (the bad ids too: not UTF-8, 247–257 bytes, 10⁶ bytes, bad characters; one empty), so each
// must end in exactly one final state: the summary counts the ids with a final state, those with
// two different final states, and those run to the end by two servers. Forged claims name job
// ids that no request uses: a forged owner or done claim on a live request's id would, by design
// without DDS Security, stop it (README "Several servers on one domain").
// Prints a JSON summary; exit 0 when every request has exactly one final state and none ran twice.
#include "bus_fuzz.hpp"

#include "winnow/config/untrusted_text.hpp"
#include "winnow/dds/domain_participant.hpp"
#include "winnow/dds/wait_set.hpp"
#include "winnow/msg/idl_fields.hpp"
#include "winnow/msg/json_mapping.hpp"
#include "winnow/msg/topics.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace winnow::probe {

namespace {

using nlohmann::json;
namespace msg = winnow::msg;

class Fuzz {
 public:
  explicit Fuzz(std::uint64_t seed) : m_rng(seed) {}

  std::size_t pick(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(m_rng); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0.0, 1.0)(m_rng) < p; }
  std::uint64_t bits() { return m_rng(); }

  /// Not UTF-8 (RFC 3629): Latin-1 é, a lone continuation, a cut sequence, an overlong '/', a
  /// surrogate, U+110000, FF.
  std::string bad_utf8() {
    static const char* bad[] = {"\xe9", "x\x80y", "ab\xe2\x82", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xff"};
    return bad[pick(std::size(bad))];
  }
  /// A string of the issue's kinds: empty, not UTF-8, 247–257 bytes, 10⁶ bytes (rarely), or `usual`.
  std::string text(const std::string& usual, double p_odd = 0.25) {
    if (!chance(p_odd)) return usual;
    switch (pick(8)) {
      case 0: return "";
      case 1:
      case 2: return usual + bad_utf8();
      case 3:
      case 4: return std::string(247 + pick(11), 't');
      case 5: return chance(0.1) ? std::string(1000000, 'm') : usual + "-unknown";
      default: return "unknown-" + std::to_string(pick(1000));
    }
  }
  /// A double: `usual`, or NaN, ±Inf, ±1e308, 0, −0, a negative, a tiny or huge scale of it.
  double number(double usual, double p_odd = 0.3) {
    if (!chance(p_odd)) return usual;
    constexpr double inf = std::numeric_limits<double>::infinity();
    const double pool[] = {std::nan(""), inf, -inf, 1e308, -1e308, 0.0, -0.0, -1.0, -usual, usual * 1e-6, usual * 1e6, 5e-324};
    return pool[pick(std::size(pool))];
  }
  template <class V>
  V integer(V usual, double p_odd = 0.3) {
    if (!chance(p_odd)) return usual;
    const V pool[] = {0, static_cast<V>(-1), std::numeric_limits<V>::max(), std::numeric_limits<V>::min(),
                      static_cast<V>(usual + 1), 65};
    return pool[pick(std::size(pool))];
  }
  /// A sequence length of the issue's kinds: 0, 1, 1001, 10⁶ (rarely).
  std::size_t length() {
    const std::size_t lengths[] = {0, 1, 1001, 3};
    return chance(0.004) ? 1000000 : lengths[pick(std::size(lengths))];
  }

 private:
  std::mt19937_64 m_rng;
};

char* dds_string(const std::string& s) {
  char* out = nullptr;
  msg::assign(out, s);
  return out;
}


/// Mutates the @optional members of crop properties or settings in place: each present member
/// changed with probability p, an absent one added with probability p/4.
template <class S>
void mutate_members(Fuzz& fuzz, S& s, double p) {
  msg::visit_fields(s, [&](const char*, auto*& member) {
    using V = std::remove_cvref_t<decltype(*member)>;
    const bool present = member != nullptr;
    if (!fuzz.chance(present ? p : p / 4)) return;
    if constexpr (std::is_same_v<V, char>) {
      const std::string usual = present ? std::string(member) : "walls";
      dds_free(member);
      member = dds_string(fuzz.text(usual, 0.8));
    } else if constexpr (std::is_same_v<V, dds_sequence_double>) {
      if (present) {
        if (member->_release) dds_free(member->_buffer);
        dds_free(member);
      }
      const std::size_t n = fuzz.length();
      member = static_cast<dds_sequence_double*>(dds_alloc(sizeof(dds_sequence_double)));
      member->_buffer = static_cast<double*>(dds_alloc(sizeof(double) * std::max<std::size_t>(n, 1)));
      member->_length = member->_maximum = static_cast<std::uint32_t>(n);
      member->_release = true;
      for (std::size_t i = 0; i < n; ++i) member->_buffer[i] = fuzz.number(0.001 * static_cast<double>(i % 30), 0.2);
    } else {
      if (!present) member = static_cast<V*>(dds_alloc(sizeof(V)));
      if constexpr (std::is_floating_point_v<V>) {
        *member = fuzz.number(present ? *member : 1.0, 1.0);
      } else {
        *member = fuzz.integer<V>(present ? *member : 1, 1.0);
      }
    }
  });
}

std::string now_id(const std::string& prefix, std::size_t i) { return prefix + std::to_string(i); }

}  // namespace

json good_document() {
  return json::parse(R"({"preset": "small",
    "crop": {"grain_youngs_modulus_pa": 2e6, "straw_youngs_modulus_pa": 2e6, "steel_youngs_modulus_pa": 2e6,
             "straw_tensile_modulus_pa": 1e7, "straw_bending_modulus_pa": 5e8},
    "settings": {"settle_s": 0.01, "agitation_s": 0.01, "agitation_ramp_periods": 0, "fill_method": "layers", "duration_s": 0.03,
                 "straw_area_density_kg_per_m2": 0.2, "grain_area_density_kg_per_m2": 0.1}})");
}

int bus_fuzz(std::uint32_t domain, long samples, std::uint64_t seed) {
  msg::use_loopback_unless_configured();
  dds::DomainParticipant participant(domain);
  const msg::Topics topics(participant);
  dds::DataWriter<msg::JobRequest> requests(participant, topics.request, msg::request_qos());
  dds::DataWriter<msg::CropParameterSet> sets(participant, topics.crop_set, msg::crop_set_qos());
  dds::DataWriter<msg::JobCancel> cancels(participant, topics.cancel, msg::cancel_qos());
  dds::DataWriter<msg::ServerInfo> infos(participant, topics.info, msg::server_info_qos());
  dds::DataWriter<msg::JobClaim> claims(participant, topics.claim, msg::claim_qos());
  dds::DataWriter<msg::JobStatus> forged_statuses(participant, topics.status, msg::status_qos());
  dds::DataWriter<msg::JobResult> forged_results(participant, topics.result, msg::result_qos());
  dds::DataWriter<msg::SeparationSample> forged_samples(participant, topics.sample, msg::sample_qos());
  dds::DataReader<msg::JobStatus> statuses(participant, topics.status, msg::status_qos());
  dds::WaitSet waitset(participant);
  dds::ReadCondition ready(statuses);
  waitset.attach(ready.handle(), 1);
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed_s = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  // The servers the test started ($WINNOW_FUZZ_SERVERS, default 1): every one must be matched.
  const char* servers_env = std::getenv("WINNOW_FUZZ_SERVERS");
  const std::size_t servers = servers_env && std::atoi(servers_env) > 0 ? static_cast<std::size_t>(std::atoi(servers_env)) : 1;
  while (requests.matched_readers() < servers || sets.matched_readers() < servers || cancels.matched_readers() < servers) {
    if (elapsed_s() > 20) {
      std::cerr << "fewer than " << servers << " server(s) on domain " << domain << "\n";
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  Fuzz fuzz(seed);
  const std::string prefix = "fz" + std::to_string(seed) + "-";
  std::map<std::string, long> sent;       // topic → samples written
  std::map<std::string, long> write_errors;  // topic → dds_write refused (e.g. an enum out of range)
  std::set<std::string> request_ids;      // every id a request was written under
  std::map<std::string, json> request_docs;  // id → the request as JSON, for the summary of a missing one
  std::map<std::string, std::set<std::string>> finals;  // id → final states seen
  std::map<std::string, std::set<std::string>> finishers;  // id → servers that said done or failed
  long statuses_taken = 0;
  dds_instance_handle_t forged_handle = 0;
  (void)dds_get_instance_handle(forged_statuses.handle(), &forged_handle);
  std::map<std::string, std::set<std::string>> said_by;  // id → "state by server" of its final statuses
  const auto take = [&](std::chrono::milliseconds wait) {
    if (wait.count() > 0) (void)waitset.wait(wait);
    statuses.take([&](const msg::JobStatus& st, const dds_sample_info_t& info) {
      // Our own forged statuses (their ids may be a request's: the empty one) are not answers.
      if (!info.valid_data || info.publication_handle == forged_handle) return;
      ++statuses_taken;
      if (!msg::is_final(st.state)) return;
      const std::string id(msg::text(st.job_id));
      finals[id].insert(std::string(msg::to_string(st.state)));
      said_by[id].insert(std::string(msg::to_string(st.state)) + " by " + std::string(msg::text(st.server_id)));
      if (st.state == winnow_msg_JOB_DONE || st.state == winnow_msg_JOB_FAILED) {
        finishers[id].insert(std::string(msg::text(st.server_id)));
      }
    });
  };
  const auto write = [&](const std::string& topic, auto& writer, const auto& sample) {
    ++sent[topic];
    try {
      writer.write(sample);
    } catch (const std::exception&) {
      ++write_errors[topic];
    }
  };
  const std::string set_ids[] = {"fz-set-0", "fz-set-1", "fz-set-2", "fz-set-3"};
  const std::string server_ids[] = {"s1", "s2", "fz-rogue", ""};
  const json good = good_document();
  bool empty_id_sent = false;

  for (long i = 0; i < samples; ++i) {
    const std::size_t topic = fuzz.pick(100);
    if (topic < 55) {  // ------------------------------------------------------ JobRequest
      dds::Sample<msg::JobRequest> r;
      std::vector<msg::FieldProblem> problems;
      msg::from_json(good, *r, problems);
      std::string id = now_id(prefix, static_cast<std::size_t>(i));
      switch (fuzz.chance(0.15) ? fuzz.pick(6) : 9) {
        case 0: id += fuzz.bad_utf8(); break;
        case 1: id += std::string(247 + fuzz.pick(11) - std::min<std::size_t>(id.size(), 247), 'i'); break;
        case 2: id = id + "-" + std::string(fuzz.chance(0.1) ? 1000000 : 300, 'I'); break;
        case 3: id += "/.."; break;
        case 4: id = "." + id; break;
        case 5:
          if (!empty_id_sent) id.clear();
          empty_id_sent = true;
          break;
        default: break;
      }
      msg::assign(r->job_id, id);
      msg::assign(r->preset, fuzz.text("small", 0.1));
      msg::assign(r->crop_set_id, fuzz.chance(0.15) ? fuzz.text(set_ids[fuzz.pick(4)], 0.3) : "");
      msg::assign(r->owner, fuzz.text("fuzz", 0.1));
      r->priority = fuzz.integer<std::int32_t>(0);
      r->submitted_unix_ns = fuzz.integer<std::int64_t>(1);
      mutate_members(fuzz, r->crop, 0.08);
      mutate_members(fuzz, r->settings, 0.08);
      write("JobRequest", requests, *r);
      request_ids.insert(id);
      request_docs[id] = msg::to_json(*r);
    } else if (topic < 65) {  // ----------------------------------------------- CropParameterSet
      dds::Sample<msg::CropParameterSet> set;
      msg::assign(set->set_id, fuzz.text(set_ids[fuzz.pick(4)], 0.2));
      msg::assign(set->preset, fuzz.text("small", 0.2));
      msg::assign(set->description, fuzz.text("a fuzzed set", 0.3));
      std::vector<msg::FieldProblem> problems;
      msg::from_json(good["crop"], set->crop, "crop", problems);
      mutate_members(fuzz, set->crop, 0.1);
      write("CropParameterSet", sets, *set);
    } else if (topic < 75) {  // ----------------------------------------------- JobCancel
      dds::Sample<msg::JobCancel> c;
      const std::size_t earlier = fuzz.pick(static_cast<std::size_t>(i + 1));
      msg::assign(c->job_id, fuzz.chance(0.8) ? now_id(prefix, earlier) : fuzz.text(now_id(prefix, earlier), 1.0));
      msg::assign(c->reason, fuzz.text("fuzzed cancel", 0.5));
      write("JobCancel", cancels, *c);
    } else if (topic < 82) {  // ----------------------------------------------- ServerInfo (forged)
      dds::Sample<msg::ServerInfo> info;
      msg::assign(info->server_id, fuzz.text(server_ids[fuzz.pick(4)], 0.3));
      msg::assign(info->host, fuzz.text("host", 0.3));
      msg::assign(info->version, fuzz.text("0.1.0", 0.3));
      msg::assign(info->state, fuzz.text("active", 0.5));
      msg::assign(info->archive_dir, fuzz.text("/nowhere", 0.3));
      info->pid = fuzz.integer<std::int32_t>(1, 0.5);
      info->workers = fuzz.integer<std::int32_t>(1, 0.5);
      info->threads_per_job = fuzz.integer<std::int32_t>(1, 0.5);
      info->queue_length = fuzz.integer<std::int32_t>(0, 0.5);
      info->running = fuzz.integer<std::int32_t>(0, 0.5);
      info->jobs_done = fuzz.integer<std::uint64_t>(0, 0.5);
      info->started_unix_ns = fuzz.integer<std::int64_t>(0, 0.5);
      const std::size_t n = fuzz.chance(0.002) ? 1000000 : fuzz.length() % 1002;
      info->crop_sets._buffer = static_cast<char**>(dds_alloc(sizeof(char*) * std::max<std::size_t>(n, 1)));
      info->crop_sets._length = info->crop_sets._maximum = static_cast<std::uint32_t>(n);
      info->crop_sets._release = true;
      for (std::size_t k = 0; k < n; ++k) info->crop_sets._buffer[k] = dds_string(k % 97 == 5 ? fuzz.bad_utf8() : "set");
      write("ServerInfo", infos, *info);
    } else if (topic < 92) {  // ----------------------------------------------- JobClaim (forged)
      dds::Sample<msg::JobClaim> claim;
      msg::assign(claim->job_id, fuzz.text("fz-claimed-" + std::to_string(fuzz.pick(50)), 0.3));
      msg::assign(claim->server_id, fuzz.text(server_ids[fuzz.pick(4)], 0.3));
      claim->state = static_cast<winnow_msg_ClaimState>(fuzz.chance(0.1) ? 7 : fuzz.pick(3));
      claim->round = fuzz.integer<std::uint32_t>(1, 0.5);
      claim->load = fuzz.integer<std::int64_t>(0, 0.5);
      claim->claimed_unix_ns = fuzz.integer<std::int64_t>(0, 0.5);
      write("JobClaim", claims, *claim);
    } else if (topic < 96) {  // ----------------------------------------------- JobStatus (forged)
      dds::Sample<msg::JobStatus> st;
      msg::assign(st->job_id, fuzz.text("fz-forged-" + std::to_string(fuzz.pick(50)), 0.3));
      st->state = static_cast<msg::JobState>(fuzz.pick(6));
      msg::assign(st->reason, fuzz.text("forged", 0.5));
      msg::assign(st->phase, fuzz.text("done", 0.5));
      msg::assign(st->server_id, fuzz.text("fz-rogue", 0.5));
      st->progress = fuzz.number(0.5);
      st->eta_s = fuzz.number(1.0);
      write("JobStatus", forged_statuses, *st);
    } else if (topic < 98) {  // ----------------------------------------------- JobResult (forged)
      dds::Sample<msg::JobResult> res;
      msg::assign(res->job_id, fuzz.text("fz-forged-" + std::to_string(fuzz.pick(50)), 0.3));
      res->state = winnow_msg_JOB_DONE;
      msg::assign(res->reason, "");
      msg::assign(res->server_id, "fz-rogue");
      msg::assign(res->archive_path, fuzz.text("/nowhere.h5", 0.5));
      msg::assign(res->fit.model, "weibull");
      msg::assign(res->fit.message, "");
      msg::assign(res->logistic_fit.model, "");
      msg::assign(res->logistic_fit.message, "");
      res->fit.a = fuzz.number(1.0, 1.0);
      write("JobResult", forged_results, *res);
    } else {  // --------------------------------------------------------------- SeparationSample (forged)
      dds::Sample<msg::SeparationSample> s;
      msg::assign(s->job_id, fuzz.text("fz-forged-" + std::to_string(fuzz.pick(50)), 0.3));
      s->first_index = fuzz.integer<std::uint32_t>(0, 0.5);
      const std::size_t n = fuzz.length();
      for (auto* seq : {&s->t_s, &s->fraction}) {
        seq->_buffer = static_cast<double*>(dds_alloc(sizeof(double) * std::max<std::size_t>(n, 1)));
        seq->_length = seq->_maximum = static_cast<std::uint32_t>(n);
        seq->_release = true;
        for (std::size_t k = 0; k < n; ++k) seq->_buffer[k] = fuzz.number(0.5, 0.1);
      }
      write("SeparationSample", forged_samples, *s);
    }
    if (i % 64 == 0) take(std::chrono::milliseconds(0));
  }
  const double write_s = elapsed_s();

  // Every request must reach one final state: wait for all of them (answers are fast: bad
  // requests are rejected at once, valid ones are tiny and the queues short).
  const auto answered = [&] {
    for (const auto& id : request_ids) {
      if (!finals.contains(id)) return false;
    }
    return true;
  };
  const auto deadline = std::chrono::steady_clock::now() + scaled(std::chrono::seconds(120));
  while (!answered() && std::chrono::steady_clock::now() < deadline) take(std::chrono::milliseconds(200));
  // A moment more: a second final state (a conflict) would arrive now.
  for (int k = 0; k < 5; ++k) take(std::chrono::milliseconds(200));

  long with_final = 0, conflicting = 0, ran_twice = 0, answered_twice = 0, answered_by_each = 0;
  json answered_twice_ids = json::array();
  // An id a server can hold a status and a claim under (non-empty, UTF-8, at most the default
  // max_string_bytes, 256) is answered by the one server its election chose. Any other is rejected
  // at once by every server that reads it: no claim can be keyed by it (README "Several servers").
  const auto electable = [](const std::string& id) {
    return !id.empty() && id.size() <= 256 && !winnow::config::utf8_problem("job_id", id);
  };
  std::map<std::string, long> final_states;
  json missing = json::array(), missing_requests = json::array(), conflicts = json::array();
  const auto show = [](const std::string& id) {
    return json(id.size() > 80 ? id.substr(0, 80) + "…(" + std::to_string(id.size()) + " bytes)" : id)
        .dump(-1, ' ', true, json::error_handler_t::replace);
  };
  for (const auto& id : request_ids) {
    const auto it = finals.find(id);
    if (it == finals.end()) {
      if (missing.size() < 20) {
        missing.push_back(show(id));
        // What was asked, so that a missing answer can be replayed (winnow-run on its crop and settings).
        missing_requests.push_back(request_docs[id]);
      }
      continue;
    }
    ++with_final;
    for (const auto& state : it->second) ++final_states[state];
    std::string said;
    for (const auto& s : said_by[id]) said += (said.empty() ? "" : ", ") + s;
    if (it->second.size() > 1) {
      ++conflicting;
      if (conflicts.size() < 20) conflicts.push_back(show(id) + ": " + said);
    }
    std::set<std::string> answerers;
    for (const auto& s : said_by[id]) answerers.insert(s.substr(s.find(" by ") + 4));
    if (answerers.size() > 1 && !electable(id)) {
      ++answered_by_each;
    } else if (answerers.size() > 1) {  // one final state, but said by two servers: two verdicts
      ++answered_twice;
      if (answered_twice_ids.size() < 20) answered_twice_ids.push_back(show(id) + " (" + std::to_string(id.size()) + " bytes): " + said);
    }
    if (finishers[id].size() > 1) {
      ++ran_twice;
      if (conflicts.size() < 20) conflicts.push_back(show(id) + " finished twice: " + said);
    }
  }
  const long requests_sent = sent["JobRequest"];
  const json summary{{"seed", seed},
                     {"samples", samples},
                     {"sent", sent},
                     {"write_errors", write_errors},
                     {"requests", requests_sent},
                     {"request_ids", request_ids.size()},
                     {"ids_with_final_status", with_final},
                     {"ids_with_two_final_states", conflicting},
                     {"ids_finished_by_two_servers", ran_twice},
                     {"ids_answered_by_two_servers", answered_twice},
                     {"answered_by_two", answered_twice_ids},
                     {"unelectable_ids_answered_by_each_server", answered_by_each},
                     {"final_states", final_states},
                     {"statuses_taken", statuses_taken},
                     {"missing", missing},
                     {"missing_requests", missing_requests},
                     {"conflicts", conflicts},
                     {"write_s", write_s},
                     {"total_s", elapsed_s()}};
  std::cout << summary.dump(1, ' ', true, json::error_handler_t::replace) << "\n";
  const bool ok = with_final == static_cast<long>(request_ids.size()) && conflicting == 0 && ran_twice == 0 &&
                  answered_twice == 0 &&
                  request_ids.size() == static_cast<std::size_t>(requests_sent);
  return ok ? 0 : 1;
}

std::chrono::milliseconds scaled(std::chrono::milliseconds base) {
  const char* text = std::getenv("WINNOW_TEST_TIME_SCALE");
  const double scale = text != nullptr ? std::atof(text) : 1.0;
  return scale > 1.0 ? std::chrono::milliseconds(static_cast<long>(static_cast<double>(base.count()) * scale)) : base;
}

}  // namespace winnow::probe
