// SPDX-License-Identifier: MIT
#include "work_sharing.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <tuple>

namespace winnow::server {

namespace {
/// A newly started server decides no election before this: the other servers' transient-local
/// claims arrive within it on loopback and on a LAN.
constexpr std::chrono::milliseconds discovery_grace{1000};
/// A peer's unchanged ServerInfo counts its free workers afresh this long after it last did (work
/// stealing): a peer that did not take our last offer is offered again at most this often.
constexpr std::chrono::milliseconds recount_after{3000};
/// How much longer than claim_settle_s an election waits for an active peer's bid (word_wait()).
constexpr std::chrono::milliseconds peer_word_grace{10000};
}  // namespace

Clock::duration WorkSharing::word_wait() const {
  // claim_settle_s, then long enough for a lost bid to be resent: a reader whose NACK is lost
  // asks again after Cyclone's AutoReschedNackDelay (3 s), so 10 s covers three losses in a row
  // (test lossy_election, 30 % of the packets lost: a stall of 3.3 s seen). A peer silent that
  // long did not read the request (it joined after the client's writer left, say).
  return from_seconds(m_config.claim_settle_s) + peer_word_grace;
}

std::optional<std::string> WorkSharing::unheard_peer(const std::string& id, std::uint32_t round) const {
  for (const auto& [server, peer] : m_peers) {
    if (peer.load.active && !m_claims.heard_from(id, server, round)) return server;
  }
  return std::nullopt;
}

WorkSharing::WorkSharing(const ServerConfig& config, Bus& bus, const JobLedger& ledger, spdlog::logger& log)
    : m_config(config), m_bus(bus), m_ledger(ledger), m_log(log) {}

std::int64_t WorkSharing::load_milli() const {
  std::int64_t bidding = 0;
  for (const auto& [id, candidate] : m_candidates) bidding += candidate.bidding && !candidate.rejection ? 1 : 0;
  const auto busy = static_cast<std::int64_t>(m_ledger.queued()) + m_ledger.running() + bidding;
  return busy * 1000 / std::max(1, m_config.resolved_workers());
}

void WorkSharing::offer(const std::string& id, const nlohmann::json& request,
                        const experiment::ValidExperiment& experiment_config, bool in_journal) {
  Candidate candidate;
  candidate.request = request;
  candidate.config = experiment_config;
  candidate.in_journal = in_journal;
  auto& c = m_candidates[id] = std::move(candidate);
  // elect() settles it: finished → dropped, owned → stand by, offered → a bid if we are less loaded
  if (m_claims.holder(id) != nullptr || m_claims.offer(id) != nullptr) return;
  bid(id, c, std::max<std::uint32_t>(1, m_claims.max_round(id)));
}

void WorkSharing::offer_rejection(const std::string& id, std::string reason) {
  Candidate candidate;
  candidate.rejection = std::move(reason);
  auto& c = m_candidates[id] = std::move(candidate);
  if (m_claims.holder(id) != nullptr) return;  // elect() drops it: the holder's verdict is the job's
  bid(id, c, std::max<std::uint32_t>(1, m_claims.max_round(id)));
}

void WorkSharing::stand_by(const Job& job, const std::string& holder) {
  m_bus.write_claim(job.id, ClaimState::bid, job.round, 0);
  Candidate c;
  try {
    c.request = nlohmann::json::parse(job.request_json);
  } catch (const std::exception&) {
    c.request = nlohmann::json::object();
  }
  c.config = job.config;
  c.in_journal = true;
  c.round = job.round;
  c.last_owner = holder;
  m_candidates[job.id] = std::move(c);
}

void WorkSharing::own(const WonJob& job) { m_bus.write_claim(job.id, ClaimState::owner, job.round, job.load); }

void WorkSharing::bid(const std::string& id, Candidate& c, std::uint32_t round) {
  c.bidding = true;
  c.round = round;
  c.load = c.rejection ? rejecting_load : load_milli();
  m_bus.write_claim(id, ClaimState::bid, round, c.load);
  const auto now = Clock::now();
  c.bid_at = now;
  // Alone on the domain (no other ServerInfo) a bid needs no settling; a new server waits for
  // discovery first either way.
  c.decide_at = std::max(m_peers.empty() ? now : now + from_seconds(m_config.claim_settle_s),
                         m_started_at + discovery_grace);
  m_log.debug("bid for job {} (round {}, load {})", id, round, c.load);
}

Election WorkSharing::elect() {
  const auto now = Clock::now();
  Election election;
  std::vector<std::string> won, dropped;
  for (auto& [id, c] : m_candidates) {
    if (const Claim* holder = m_claims.holder(id)) {
      if (c.rejection) {
        m_log.warn("job {}: not rejected here ({}): server {} holds it, its verdict is the job's", id, *c.rejection,
                   holder->server_id);
        dropped.push_back(id);
        continue;
      }
      if (holder->state == ClaimState::done) {
        if (c.in_journal) election.handed_over.emplace_back(id, "finished by server " + holder->server_id);
        m_log.info("job {} was finished by server {}; not running it", id, holder->server_id);
        dropped.push_back(id);
        continue;
      }
      if (c.bidding || c.last_owner != holder->server_id) {
        m_log.info("job {} is owned by server {} (round {}); standing by", id, holder->server_id, holder->round);
        if (c.in_journal) election.handed_over.emplace_back(id, "taken over by server " + holder->server_id);
      }
      c.bidding = false;
      c.last_owner = holder->server_id;
      c.round = std::max(c.round, holder->round);  // its claim is forgotten once it lapses
      continue;
    }
    if (const Claim* offer = m_claims.offer(id)) {
      // Its owner offers it (work stealing): we bid in the offer's round if the job would wait
      // less here (ClaimBook: only a strictly lower load counts against the offer), else stay by.
      if (c.rejection) {
        m_log.info("job {}: not rejected here ({}): server {} accepted it", id, *c.rejection, offer->server_id);
        dropped.push_back(id);
        continue;
      }
      if (!c.bidding || c.round < offer->round) {
        if (c.declined == offer->round) continue;
        const auto workers = std::max(1, m_config.resolved_workers());
        const std::int64_t with_it = load_milli() + 1000 / workers;
        const bool room = m_ledger.queued() + 1 < m_config.max_queue;
        c.last_owner = offer->server_id;
        if (room && with_it < offer->load) {
          m_log.info("job {}: server {} offers it (round {}, load {}); bidding with load {}", id, offer->server_id,
                     offer->round, offer->load, with_it);
          c.moved = true;
          bid(id, c, offer->round);
        } else {
          c.declined = offer->round;
          c.bidding = false;
          c.round = offer->round;
        }
        continue;
      }
      // bidding in the offer's round: decided below, the offer counting in winner()
    }
    if (!c.bidding) {  // the owner is gone before the job was done: the next round
      m_log.info("job {}: the claim of server {} lapsed; bidding to take it over", id, c.last_owner);
      c.moved = false;
      bid(id, c, std::max(m_claims.max_round(id), c.round) + 1);
      continue;
    }
    if (now < c.decide_at) continue;
    if (const auto top = m_claims.max_bid_round(id); top > c.round) {
      bid(id, c, top);  // others already moved on to a later round: join it
      continue;
    }
    // Every active peer reads every request and bids for it (to run it or to reject it): the
    // election waits for each one's word, so that two servers whose bids cross late (a loaded
    // host, a lossy network) do not each decide alone and both answer (test lossy_election). Not
    // for an offer's round: a peer that would not wait less there does not bid. A peer silent for
    // word_wait() has not read the request: decided without it.
    const auto silent = m_claims.offer(id) != nullptr ? std::nullopt : unheard_peer(id, c.round);
    if (silent && now < c.bid_at + word_wait()) continue;
    Claim mine;
    mine.server_id = m_config.server_id;
    mine.round = c.round;
    mine.load = c.load;
    if (m_claims.winner(id, mine) == m_config.server_id) {
      if (silent) {
        m_log.info("job {}: no bid from server {} within {:.1f} s; elected without it", id, shown(*silent),
                   std::chrono::duration<double>(word_wait()).count());
      }
      won.push_back(id);
    } else {
      c.decide_at = now + from_seconds(m_config.claim_settle_s);  // the winner claims ownership (or its bid lapses) meanwhile
    }
  }
  for (const auto& id : dropped) {
    // Finished or held elsewhere: our bid (or stand-by claim) is of no use to anyone. Retracted,
    // so the claim topic holds no losing bids (issue 10, defect 8).
    m_candidates.erase(id);
    m_bus.retract_claim(id);
  }
  for (const auto& id : won) {
    auto node = m_candidates.extract(id);
    Candidate& c = node.mapped();
    WonJob job;
    job.id = id;
    job.request = std::move(c.request);
    job.config = std::move(c.config);
    job.rejection = std::move(c.rejection);
    job.round = c.round;
    job.load = c.load;
    const Claim* offer = c.moved ? m_claims.offer(id) : nullptr;
    job.moved = offer != nullptr;
    if (job.moved) {
      job.note = "moved from server " + c.last_owner +
                 (offer->load == rejecting_load ? " (it is draining)" : " (its offer: the job waits less here)");
    } else if (!c.last_owner.empty()) {
      job.note = "taken over from server " + c.last_owner;
    } else if (c.in_journal) {
      job.note = "resumed after a server restart";
    }
    election.won.push_back(std::move(job));
  }
  return election;
}

std::set<std::string> WorkSharing::take_claims() {
  std::set<std::string> changed;
  for (auto& news : m_bus.take_claims()) {
    try {
      if (news.claim) m_claims.update(news.job_id, std::move(*news.claim));
      if (news.lapsed) {
        m_log.debug("claim of server {} on job {} lapsed", shown(news.server_id), shown(news.job_id));
        m_claims.lapse(news.job_id, news.server_id);
      }
      changed.insert(news.job_id);
    } catch (const std::exception& e) {  // one claim's problem, never the server's
      m_log.error("claim of server {} on job {}: {}; dropped", shown(news.server_id), shown(news.job_id),
                  shown(e.what(), 300));
    }
  }
  return changed;
}

std::optional<std::string> WorkSharing::overruled(const std::string& id, std::uint32_t round) const {
  const Claim* holder = m_claims.holder(id);
  if (holder == nullptr) return std::nullopt;
  // Two owners (claims crossed, or a lease lapsed while the owner was alive): the same rule on
  // every server keeps one. Ours loses to a done claim or to a lower (round, server id).
  const bool we_lose =
      holder->state == ClaimState::done || std::tie(holder->round, holder->server_id) < std::tie(round, m_config.server_id);
  if (!we_lose) return std::nullopt;
  return holder->server_id;
}

std::optional<std::string> WorkSharing::answer_rival_owner(const std::string& id, std::uint32_t round) {
  const Claim* rival = m_claims.holder(id);
  if (rival == nullptr || rival->state != ClaimState::owner || overruled(id, round)) return std::nullopt;
  if (!say_owner_again(id, round)) return std::nullopt;
  return rival->server_id;
}

bool WorkSharing::say_owner_again(const std::string& id, std::uint32_t round) {
  if (m_offers.contains(id)) return false;  // our offered claim of round + 1 stands
  m_bus.write_claim(id, ClaimState::owner, round, load_milli());
  return true;
}

bool WorkSharing::note_peer(const std::string& server_id, bool alive, const PeerLoad& load) {
  if (alive) {
    auto [peer, added] = m_peers.try_emplace(server_id);
    if (added) m_log.info("sees server {}", shown(server_id));
    auto& p = peer->second;
    const auto now = Clock::now();
    // A new word counts afresh; the same word again only after a while (it may have missed the
    // job's request at our last offer, e.g. it was starting).
    if (added || load.free_workers != p.load.free_workers || load.jobs_done != p.load.jobs_done ||
        now - p.counted_at >= recount_after) {
      p = Peer{.load = load, .offered = 0, .counted_at = now};
    }
    p.load.active = load.active;  // whether elections wait for its bid: always its latest word
    return added;
  }
  if (m_peers.erase(server_id) > 0) m_log.info("server {} is gone", shown(server_id));
  return false;
}

bool WorkSharing::electing() const {
  return std::any_of(m_candidates.begin(), m_candidates.end(),
                     [](const auto& entry) { return entry.second.bidding && !entry.second.rejection; });
}

std::size_t WorkSharing::offer_capacity() const {
  std::size_t free = 0;
  for (const auto& [id, peer] : m_peers) {
    free += static_cast<std::size_t>(std::max(0, peer.load.free_workers - peer.offered));
  }
  return free;
}

void WorkSharing::open_offer(Job& job, bool draining) {
  Offer offer;
  offer.round = std::max(job.round, m_claims.max_round(job.id)) + 1;
  // Our load counting the job (it is withheld, and queued() counts it): a bid below it waits less.
  offer.load = draining ? rejecting_load : load_milli();
  const auto now = Clock::now();
  // Twice the bidders' settle: they bid as the offer arrives and decide claim_settle_s later, so
  // their owner claim is usually here before we decide (claims that cross anyway: "conflicts").
  offer.decide_at = std::max(now + 2 * from_seconds(m_config.claim_settle_s), m_started_at + discovery_grace);
  m_bus.write_claim(job.id, ClaimState::offered, offer.round, offer.load);
  m_log.info("offering job {} to the other servers (round {}, load {})", job.id, offer.round,
             draining ? std::string("any: draining") : std::to_string(offer.load));
  m_offers[job.id] = offer;
  // Spend the announced free workers, the most free first (which peer takes it, the bids decide).
  auto most = std::max_element(m_peers.begin(), m_peers.end(), [](const auto& a, const auto& b) {
    return a.second.load.free_workers - a.second.offered < b.second.load.free_workers - b.second.offered;
  });
  if (most != m_peers.end()) ++most->second.offered;
}

std::optional<std::string> WorkSharing::offer_taken(const std::string& id) const {
  const auto offer = m_offers.find(id);
  if (offer == m_offers.end()) return std::nullopt;
  const Claim* holder = m_claims.holder(id);
  if (holder == nullptr) return std::nullopt;
  if (holder->state == ClaimState::done || holder->round >= offer->second.round) return holder->server_id;
  return std::nullopt;  // an owner of an earlier round: not the answer to this offer
}

void WorkSharing::close_offer(const std::string& id) { m_offers.erase(id); }

void WorkSharing::drain() {
  for (auto& [id, c] : m_candidates) {
    if (!c.bidding) continue;
    c.bidding = false;
    m_bus.retract_claim(id);
    m_log.debug("draining: bid for job {} retracted", id);
  }
}

void WorkSharing::withdraw(const std::string& id) {
  if (m_candidates.erase(id) > 0) m_bus.write_claim(id, ClaimState::done, 0, 0);
}

void WorkSharing::retention_over(const std::string& id) {
  if (m_requests_gone.erase(id) > 0) {
    m_bus.retract_claim(id);
  } else {
    m_kept_done.insert(id);
  }
}

void WorkSharing::request_gone(const std::string& id, bool retained) {
  if (m_kept_done.erase(id) > 0) {
    m_bus.retract_claim(id);
    m_log.debug("request of job {} is gone: its done claim retracted", shown(id));
  } else if (retained) {
    m_requests_gone.insert(id);
  }
}

void WorkSharing::say_done_again(const std::string& id) {
  if (!m_kept_done.insert(id).second) return;
  m_bus.write_claim(id, ClaimState::done, 0, 0);
  m_log.debug("job {} finished here before: done claim again while its request lives", shown(id));
}

std::optional<std::string> WorkSharing::finished_by(const std::string& id) const {
  if (!m_claims.finished(id)) return std::nullopt;
  return m_claims.holder(id)->server_id;
}

}  // namespace winnow::server
