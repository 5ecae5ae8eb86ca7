// SPDX-License-Identifier: MIT
#include "winnow/server/claim_book.hpp"

#include <tuple>

namespace winnow::server {

std::uint64_t claim_hash(std::string_view job_id, std::string_view server_id) {
  std::uint64_t h = 14695981039346656037ULL;
  auto mix = [&](unsigned char c) {
    h ^= c;
    h *= 1099511628211ULL;
  };
  for (char c : job_id) mix(static_cast<unsigned char>(c));
  mix(0);
  for (char c : server_id) mix(static_cast<unsigned char>(c));
  // FNV's last byte barely reaches the high bits: finish with MurmurHash3's fmix64 avalanche.
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}

bool bid_precedes(std::string_view job_id, const Claim& a, const Claim& b) {
  return std::make_tuple(a.load, claim_hash(job_id, a.server_id), std::string_view(a.server_id)) <
         std::make_tuple(b.load, claim_hash(job_id, b.server_id), std::string_view(b.server_id));
}

void ClaimBook::update(const std::string& job_id, Claim claim) {
  auto& claims = m_jobs[job_id];
  auto& slot = claims[claim.server_id];
  // A done claim is final: a later sample of the same server (a restart that re-bids before it
  // read its own journal) does not make the job unfinished.
  if (slot.state == ClaimState::done && !slot.server_id.empty()) {
    slot.alive = claim.alive;
    slot.seen = claim.seen;
    return;
  }
  slot = std::move(claim);
}

void ClaimBook::lapse(const std::string& job_id, const std::string& server_id) {
  auto job = m_jobs.find(job_id);
  if (job == m_jobs.end()) return;
  auto it = job->second.find(server_id);
  if (it == job->second.end()) return;
  if (it->second.state == ClaimState::done) {
    it->second.alive = false;
  } else {
    job->second.erase(it);
    if (job->second.empty()) m_jobs.erase(job);
  }
}

bool ClaimBook::finished(const std::string& job_id) const {
  const Claim* h = holder(job_id);
  return h != nullptr && h->state == ClaimState::done;
}

const Claim* ClaimBook::holder(const std::string& job_id) const {
  auto job = m_jobs.find(job_id);
  if (job == m_jobs.end()) return nullptr;
  const Claim* best = nullptr;
  for (const auto& [server, claim] : job->second) {
    if (claim.state == ClaimState::done) return &claim;
    if (claim.state != ClaimState::owner || !claim.alive) continue;
    if (best == nullptr || std::tie(claim.round, claim.server_id) < std::tie(best->round, best->server_id)) {
      best = &claim;
    }
  }
  return best;
}

std::uint32_t ClaimBook::max_round(const std::string& job_id) const {
  std::uint32_t round = 0;
  if (auto job = m_jobs.find(job_id); job != m_jobs.end()) {
    for (const auto& [server, claim] : job->second) round = std::max(round, claim.round);
  }
  return round;
}

std::uint32_t ClaimBook::max_bid_round(const std::string& job_id) const {
  std::uint32_t round = 0;
  if (auto job = m_jobs.find(job_id); job != m_jobs.end()) {
    for (const auto& [server, claim] : job->second) {
      if (claim.alive && claim.state == ClaimState::bid) round = std::max(round, claim.round);
    }
  }
  return round;
}

bool ClaimBook::heard_from(const std::string& job_id, const std::string& server_id, std::uint32_t round) const {
  const auto job = m_jobs.find(job_id);
  if (job == m_jobs.end()) return false;
  const auto it = job->second.find(server_id);
  return it != job->second.end() && (it->second.state == ClaimState::done || it->second.round >= round);
}

const Claim* ClaimBook::offer(const std::string& job_id) const {
  if (holder(job_id) != nullptr) return nullptr;
  auto job = m_jobs.find(job_id);
  if (job == m_jobs.end()) return nullptr;
  const Claim* best = nullptr;
  for (const auto& [server, claim] : job->second) {
    if (claim.state != ClaimState::offered || !claim.alive) continue;
    if (best == nullptr || claim.round > best->round) best = &claim;
  }
  return best;
}

std::string ClaimBook::winner(const std::string& job_id, const Claim& mine) const {
  auto job = m_jobs.find(job_id);
  // The offer of this round, if one is alive: the offering owner's own claim, or one it wrote.
  const Claim* offered = mine.state == ClaimState::offered ? &mine : nullptr;
  if (offered == nullptr && job != m_jobs.end()) {
    for (const auto& [server, claim] : job->second) {
      if (claim.alive && claim.state == ClaimState::offered && claim.round == mine.round) offered = &claim;
    }
  }
  // A bid counts against an offer only if the job would wait less there (a strictly lower load):
  // equal loads keep the job where it is, so nothing moves for nothing and nothing moves back.
  const auto counts = [&](const Claim& bid) { return offered == nullptr || bid.load < offered->load; };
  const Claim* best = mine.state == ClaimState::bid && counts(mine) ? &mine : nullptr;
  if (job != m_jobs.end()) {
    for (const auto& [server, claim] : job->second) {
      if (!claim.alive || claim.state != ClaimState::bid || claim.round != mine.round || !counts(claim)) continue;
      if (best == nullptr || bid_precedes(job_id, claim, *best)) best = &claim;
    }
  }
  if (best != nullptr) return best->server_id;
  return offered != nullptr ? offered->server_id : mine.server_id;
}

void ClaimBook::purge(std::chrono::steady_clock::time_point limit) {
  for (auto job = m_jobs.begin(); job != m_jobs.end();) {
    bool keep = false;
    for (const auto& [server, claim] : job->second) keep = keep || claim.alive || claim.seen > limit;
    job = keep ? std::next(job) : m_jobs.erase(job);
  }
}

}  // namespace winnow::server
