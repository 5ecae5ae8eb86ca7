// SPDX-License-Identifier: MIT
#pragma once
// Work sharing (README "Several servers on one domain"): the claim book of the other servers'
// JobClaims, the jobs this server may have to run (candidates), bidding and the election. Every
// server that sees a request bids for it — to run it, or with rejecting_load to reject it; after
// claim_settle_s, and once every active peer has bid (or word_wait() has passed), the alive bids
// elect one owner (ClaimBook's rules), which alone journals, queues,
// runs and publishes the job, or publishes its rejection. The others
// stand by; when the owner's claim loses liveliness (its process died) or is disposed (it
// stopped) before the job is done, they bid again in the next round and the winner takes it over.
// Work stealing: an owner with queued jobs that no worker of its own will start soon, seeing peers
// with free workers (their ServerInfo), offers some of them (an offered claim, next round); a
// draining owner offers all of them. Peers bid when the job would wait less with them, and the
// winner owns it; with no such bid the owner keeps it (ClaimBook's rules).
// elect() returns the jobs this server won; the caller accepts them (or rejects them when its
// queue is full). Main thread only.

#include "bus.hpp"
#include "job_ledger.hpp"
#include "server_support.hpp"

#include "winnow/experiment/experiment.hpp"
#include "winnow/server/claim_book.hpp"
#include "winnow/server/server_config.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/logger.h>

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace winnow::server {

/// A job this server won: it writes the owner claim (own()) and accepts it, or, for a
/// `rejection`, publishes that (its done claim ends the election everywhere).
struct WonJob {
  std::string id;
  nlohmann::json request;
  std::optional<experiment::ValidExperiment> config;
  std::optional<std::string> rejection;  ///< the reason, when this server bid to reject it
  std::uint32_t round = 0;
  std::int64_t load = 0;
  std::string note;  ///< "taken over from server X", "moved from server X", "resumed after a server restart", or empty
  bool moved = false;  ///< won from another server's offer (work stealing)
};

struct Election {
  std::vector<WonJob> won;
  /// Rows of our journal whose job another server holds or finished: (id, reason) for handed_over.
  std::vector<std::pair<std::string, std::string>> handed_over;
};

class WorkSharing {
 public:
  WorkSharing(const ServerConfig& config, Bus& bus, const JobLedger& ledger, spdlog::logger& log);

  /// A valid job: bids for it, or stands by while another server holds it. `in_journal`: our
  /// journal has its row (a restart).
  void offer(const std::string& id, const nlohmann::json& request, const experiment::ValidExperiment& config,
             bool in_journal);
  /// A request this server would reject (`reason`): bids with rejecting_load, so the job goes to
  /// any server that can run it; won, the rejection is the job's verdict. Lost to a server that
  /// runs it, it is dropped (not taken over should that server die: its journal resumes it).
  void offer_rejection(const std::string& id, std::string reason);
  /// Another server holds a job we owned (`holder`): back to a bid claim, standing by for it.
  void stand_by(const Job& job, const std::string& holder);
  /// Drops a job this server bid for (it was rejected after the bid): a done claim ends the
  /// election for every server, as a rejection by the winner does.
  void withdraw(const std::string& id);
  /// Writes the owner claim of a job won (before it is accepted).
  void own(const WonJob& job);
  /// Decides the bids that are due; returns what this server won.
  [[nodiscard]] Election elect();

  /// Takes the other servers' claims; returns the ids whose claims changed.
  [[nodiscard]] std::set<std::string> take_claims();
  /// The server that holds a job we own in `round`, when its claim beats ours: a done claim, or
  /// an owner with a lower (round, server id) — two owners, one keeps it (README "conflicts").
  [[nodiscard]] std::optional<std::string> overruled(const std::string& id, std::uint32_t round) const;
  /// A job we own in `round` that another alive server claims to own too, and that we keep (it
  /// loses by the rule of overruled): writes our owner claim again, so that it sees ours and
  /// hands the job over. Needed when it took the job over because our claims lost liveliness
  /// (a stall of more than msg::server_lease) while our participant lived: then DDS delivers
  /// nothing of ours again when we resume, and the other server ran the job to its end beside
  /// us (test stall with STALL_LEASE=default). Returns the rival's id when it wrote.
  std::optional<std::string> answer_rival_owner(const std::string& id, std::uint32_t round);
  /// Writes our owner claim of a job we hold in `round` again (not while it is offered: that
  /// claim of round + 1 stands). For a server that comes back (note_peer): while we were gone
  /// to it our claims lapsed there, and a lapse is not undone by the liveliness coming back.
  /// Returns whether it wrote.
  bool say_owner_again(const std::string& id, std::uint32_t round);
  /// Another server came or spoke (alive, with its load) or went (its ServerInfo lost liveliness).
  /// Returns true when the server is new here, or back after it was gone.
  bool note_peer(const std::string& server_id, bool alive, const PeerLoad& load = {});

  // --- work stealing (README "Several servers on one domain", offers)
  /// How many queued jobs this server may offer now: the free workers the other servers announced
  /// in their last ServerInfo, less what this server offered since they last said something new
  /// (other free workers or jobs done), or at the latest 3 s ago. So a peer that did not take an
  /// offer (it does not know the job) is not offered job after job, and the same word read again
  /// each second does not draw offer after offer.
  [[nodiscard]] std::size_t offer_capacity() const;
  [[nodiscard]] bool has_peers() const { return !m_peers.empty(); }
  /// Whether a bid of ours to run a job is undecided: a burst is being elected, our load and the
  /// others' announced free workers are about to change (an offer now would be on stale words).
  [[nodiscard]] bool electing() const;
  /// Offers a job held here, taken out of the queue (JobLedger::withhold), in the next round; a
  /// draining server offers with rejecting_load (any bid takes it).
  void open_offer(Job& job, bool draining);
  [[nodiscard]] bool is_offered(const std::string& id) const { return m_offers.contains(id); }
  /// The round of our offer of the job (0 if none).
  [[nodiscard]] std::uint32_t offer_round(const std::string& id) const {
    const auto it = m_offers.find(id);
    return it == m_offers.end() ? 0 : it->second.round;
  }
  /// The server that took an offered job: an alive owner of the offer's round or later, or a done
  /// claim. The caller hands the job over (stand_by(), JobLedger::hand_over).
  [[nodiscard]] std::optional<std::string> offer_taken(const std::string& id) const;
  /// The offer is over (taken, or the job ended here): forgotten; its round is the job's now.
  void close_offer(const std::string& id);
  /// The offers decided in our favour (no bid counted against them): each gets its owner claim
  /// again (the offer's round) and is returned with that round, for the caller to put back in the
  /// queue. Offers of jobs no longer held here (`held` false: cancelled meanwhile) are dropped.
  template <class Held>
  [[nodiscard]] std::vector<std::pair<std::string, std::uint32_t>> settle_offers(Held&& held);
  /// A draining server takes part in no election any more: its undecided bids are retracted, so
  /// the others elect among themselves at once (they waited for a decision it would never make).
  void drain();

  [[nodiscard]] bool is_candidate(const std::string& id) const { return m_candidates.contains(id); }
  /// Whether another server has claimed the job (a bid, an owner or a done claim, alive or not).
  [[nodiscard]] bool claimed_elsewhere(const std::string& id) const { return m_claims.max_round(id) > 0; }
  /// The server whose done claim finished the job, if any did.
  [[nodiscard]] std::optional<std::string> finished_by(const std::string& id) const;
  /// Forgets finished jobs last heard of before `limit` (the retention).
  void purge(Clock::time_point limit) { m_claims.purge(limit); }

  // --- our done claims (README "bounded claims"): a job finished here keeps its done claim on
  // the bus for the retention and, beyond it, for as long as its request is alive (a server that
  // joins later receives the request and must learn that the job is finished). So at most
  // (live requests + jobs in the retention) of our claims are alive.
  /// A job we finished reached the end of its retention: its done claim goes, unless its request
  /// is still alive.
  void retention_over(const std::string& id);
  /// The request of a job is no longer alive; `retained`: the job is inside our retention.
  void request_gone(const std::string& id, bool retained);
  /// A request of a job our journal holds as finished (past the retention: a restart, or the
  /// client wrote it again): the done claim again, kept while the request lives.
  void say_done_again(const std::string& id);

 private:
  /// A valid job this server knows but does not own: it bids for it, or stands by while another
  /// server owns it and bids again when that owner's claim lapses.
  struct Candidate {
    nlohmann::json request;
    std::optional<experiment::ValidExperiment> config;
    std::optional<std::string> rejection;  ///< offer_rejection(): the reason
    bool bidding = false;  ///< our bid of `round` is on the bus and undecided
    std::uint32_t round = 0;
    std::int64_t load = 0;
    Clock::time_point decide_at{};
    Clock::time_point bid_at{};  ///< when our bid of `round` was written
    std::string last_owner;   ///< who held it last (for the "taken over from" note)
    bool in_journal = false;  ///< our journal has a row (restart, or handed over earlier)
    bool moved = false;       ///< our bid is for an offer of `last_owner`
    std::uint32_t declined = 0;  ///< the round of an offer we did not bid for (we are no less loaded)
  };
  /// An offer of ours: its round, its load, when it is decided.
  struct Offer {
    std::uint32_t round = 0;
    std::int64_t load = 0;
    Clock::time_point decide_at{};
  };
  /// A peer's load by its last ServerInfo, and how many of our offers went out since it changed.
  struct Peer {
    PeerLoad load;
    int offered = 0;
    Clock::time_point counted_at{};  ///< when its free workers were counted afresh
  };
  void bid(const std::string& id, Candidate& candidate, std::uint32_t round);
  /// How long after its bid an election waits for the word of every active peer.
  [[nodiscard]] Clock::duration word_wait() const;
  /// An active peer with no word (ClaimBook::heard_from) for the job in `round`, if any.
  [[nodiscard]] std::optional<std::string> unheard_peer(const std::string& id, std::uint32_t round) const;
  /// 1000 × (queued + running + bidding to run) / workers.
  [[nodiscard]] std::int64_t load_milli() const;

  const ServerConfig& m_config;
  Bus& m_bus;
  const JobLedger& m_ledger;
  spdlog::logger& m_log;
  ClaimBook m_claims;                             ///< the other servers' claims
  std::map<std::string, Candidate> m_candidates;  ///< jobs we may have to run
  std::map<std::string, Peer> m_peers;            ///< the other servers seen alive
  std::map<std::string, Offer> m_offers;          ///< our jobs offered to the others
  std::set<std::string> m_kept_done;              ///< past the retention, done claim kept: request alive
  std::set<std::string> m_requests_gone;          ///< in the retention, request no longer alive
  Clock::time_point m_started_at = Clock::now();
};

template <class Held>
std::vector<std::pair<std::string, std::uint32_t>> WorkSharing::settle_offers(Held&& held) {
  std::vector<std::pair<std::string, std::uint32_t>> kept;
  const auto now = Clock::now();
  for (auto it = m_offers.begin(); it != m_offers.end();) {
    const auto& [id, offer] = *it;
    if (!held(id)) {
      it = m_offers.erase(it);
      continue;
    }
    if (now < offer.decide_at || offer_taken(id)) {
      ++it;
      continue;
    }
    Claim mine;
    mine.server_id = m_config.server_id;
    mine.state = ClaimState::offered;
    mine.round = offer.round;
    mine.load = offer.load;
    if (m_claims.winner(id, mine) != m_config.server_id) {
      ++it;  // a bidder won: its owner claim comes (take_claims hands the job over), or its bid lapses
      continue;
    }
    m_bus.write_claim(id, ClaimState::owner, offer.round, offer.load);
    m_log.debug("job {}: offer of round {} not taken; keeping it", id, offer.round);
    kept.emplace_back(id, offer.round);
    it = m_offers.erase(it);
  }
  return kept;
}

}  // namespace winnow::server
