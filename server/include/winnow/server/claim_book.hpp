// SPDX-License-Identifier: MIT
#pragma once
// What one server knows of the other servers' JobClaims (README "Several servers on one domain").
// Plain values, no DDS: the server feeds it the samples and liveliness changes of its JobClaim
// reader and asks it who holds a job and who wins an election. Every server evaluates the same
// rules on the same claims, so they agree without a broker:
//   - a job is *finished* once any server's claim on it says done (alive or not);
//   - a job is *held* by an alive owner claim; of two alive owners the lower (round, server id)
//     holds it (the other one stops: README, "conflicts");
//   - with no holder, the alive bids of the highest round elect the owner: the lowest load, then the
//     lowest claim_hash(job, server), then the lowest server id. A server that would reject the
//     request bids too, with rejecting_load: any server that can run the job wins over it, and
//     of servers that all reject, one is elected to say so (one request, one final state);
//   - an *offered* claim re-opens the election of a job its owner holds queued and not started
//     (work stealing: the owner has no free worker for it and a peer has; or the owner drains).
//     The owner has taken the job out of its queue first, so none of its workers can start it
//     while it is offered. The offer is of round r + 1 (r: the highest round known for the job)
//     and carries the owner's load counting the job (rejecting_load when draining). It holds
//     nothing: peers that know the job bid in round r + 1, but a bid counts only if its load
//     (counting the job) is strictly lower than the offer's; of those, the usual order elects.
//     With no such bid the owner keeps the job (its owner claim again, round r + 1). So a job
//     moves only to a server where it waits less, never back (the mover's load with the job is
//     below the old owner's), and a job that has started is never offered. The offer is an
//     owner's claim, so when the owner dies it lapses like one: the peers' bids of round r + 1
//     (or the next round) take the job over as after any owner's death.
// Not thread-safe: the server's main thread owns it.

#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <string_view>

namespace winnow::server {

enum class ClaimState { bid, owner, done, offered };

struct Claim {
  std::string server_id;
  ClaimState state = ClaimState::bid;
  std::uint32_t round = 0;
  std::int64_t load = 0;  ///< 1000 × jobs per worker when the claim was written
  bool alive = true;
  std::chrono::steady_clock::time_point seen{};
};

/// The load of a bid to reject the job (an unknown crop set, a limit of this server): as if the
/// bidder were infinitely loaded, so the election prefers any server that can run it. The
/// servers' verdicts differ only by what each has received or allows (a crop set that reached
/// one of them, another sample of the same set id, their max_steps), and a rejection decided
/// outside the election split one request into rejected here and done there (issue 10, found
/// by the bus fuzzer).
inline constexpr std::int64_t rejecting_load = std::numeric_limits<std::int64_t>::max();

/// FNV-1a (64 bit, fmix64-finished) of job id, a NUL and server id: a tie-break that spreads a burst of equal bids
/// over the servers, the same on every host and build.
[[nodiscard]] std::uint64_t claim_hash(std::string_view job_id, std::string_view server_id);

/// Whether bid `a` beats bid `b` for this job (lower load, then lower hash, then lower id).
[[nodiscard]] bool bid_precedes(std::string_view job_id, const Claim& a, const Claim& b);

class ClaimBook {
 public:
  /// Records a claim of another server (a valid sample).
  void update(const std::string& job_id, Claim claim);
  /// The claim of (job, server) lost liveliness or was disposed. A done claim is kept (the job stays
  /// finished); any other is forgotten.
  void lapse(const std::string& job_id, const std::string& server_id);

  [[nodiscard]] bool finished(const std::string& job_id) const;
  /// The claim that holds the job: a done claim, else the alive owner with the lowest (round, id);
  /// null when nobody holds it.
  [[nodiscard]] const Claim* holder(const std::string& job_id) const;
  /// The highest round of any claim known for the job (0 if none).
  [[nodiscard]] std::uint32_t max_round(const std::string& job_id) const;
  /// The highest round among the alive bids (0 if none).
  [[nodiscard]] std::uint32_t max_bid_round(const std::string& job_id) const;
  /// Whether `server_id` has spoken for the job in `round` or later: a claim of such a round, or
  /// a done claim. An election waits for this of every active peer (WorkSharing::elect).
  [[nodiscard]] bool heard_from(const std::string& job_id, const std::string& server_id, std::uint32_t round) const;
  /// The alive offered claim of the job (the one with the highest round), when nobody holds it.
  [[nodiscard]] const Claim* offer(const std::string& job_id) const;
  /// The server elected among `mine` and the alive bids of the same round. When an offer of that
  /// round is alive (`mine` itself, for the offering owner, or one of the book's), only bids of
  /// a strictly lower load than the offer's count, and with none the offering owner keeps it.
  [[nodiscard]] std::string winner(const std::string& job_id, const Claim& mine) const;

  /// Drops finished jobs last heard of before `limit` (the retention).
  void purge(std::chrono::steady_clock::time_point limit);
  [[nodiscard]] std::size_t size() const { return m_jobs.size(); }

 private:
  std::map<std::string, std::map<std::string, Claim>> m_jobs;  ///< job id → server id → claim
};

}  // namespace winnow::server
