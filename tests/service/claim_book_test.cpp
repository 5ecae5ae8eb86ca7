// SPDX-License-Identifier: MIT
// The election rules of work sharing (server/include/winnow/server/claim_book.hpp), without DDS:
// every server must reach the same verdict from the same claims.
#include "winnow/server/claim_book.hpp"

#include <cstdio>
#include <string>

using namespace winnow::server;

namespace {

int failures = 0;
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "FAIL: %s\n", what);
    ++failures;
  }
}

Claim claim(const std::string& server, ClaimState state, std::uint32_t round, std::int64_t load = 0) {
  Claim c;
  c.server_id = server;
  c.state = state;
  c.round = round;
  c.load = load;
  c.seen = std::chrono::steady_clock::now();
  return c;
}

}  // namespace

int main() {
  // Equal bids: each side, holding the other's bid, elects the same server.
  for (int i = 0; i < 50; ++i) {
    const std::string job = "job-" + std::to_string(i);
    ClaimBook at_s1, at_s2;
    at_s1.update(job, claim("s2", ClaimState::bid, 1));
    at_s2.update(job, claim("s1", ClaimState::bid, 1));
    check(at_s1.winner(job, claim("s1", ClaimState::bid, 1)) == at_s2.winner(job, claim("s2", ClaimState::bid, 1)),
          "both servers elect the same owner");
  }
  {  // A burst spreads: of 50 equal elections, each of two servers wins some.
    int s1 = 0;
    for (int i = 0; i < 50; ++i) {
      const std::string job = "burst-" + std::to_string(i);
      ClaimBook book;
      book.update(job, claim("s2", ClaimState::bid, 1));
      s1 += book.winner(job, claim("s1", ClaimState::bid, 1)) == "s1";
    }
    check(s1 > 10 && s1 < 40, "the hash tie-break spreads equal bids");
  }
  {  // Lower load wins; other rounds and lapsed bids do not count.
    ClaimBook book;
    book.update("j", claim("s2", ClaimState::bid, 1, 0));
    check(book.winner("j", claim("s1", ClaimState::bid, 1, 1000)) == "s2", "the less loaded server wins");
    check(book.winner("j", claim("s1", ClaimState::bid, 2, 1000)) == "s1", "a bid of another round is ignored");
    book.lapse("j", "s2");
    check(book.winner("j", claim("s1", ClaimState::bid, 1, 1000)) == "s1", "a lapsed bid is ignored");
    check(book.size() == 0, "a lapsed bid is forgotten");
  }
  {  // Holders: an alive owner holds; of two, the lower (round, id); a done claim beats both.
    ClaimBook book;
    check(book.holder("j") == nullptr, "nobody holds an unknown job");
    book.update("j", claim("s3", ClaimState::owner, 2));
    book.update("j", claim("s2", ClaimState::owner, 1));
    check(book.holder("j") && book.holder("j")->server_id == "s2", "the lower round holds");
    check(book.max_round("j") == 2, "max round");
    book.lapse("j", "s2");
    check(book.holder("j") && book.holder("j")->server_id == "s3", "the other owner holds once s2 lapsed");
    book.lapse("j", "s3");
    check(book.holder("j") == nullptr && book.max_round("j") == 0, "a dead owner holds nothing");
    book.update("j", claim("s4", ClaimState::done, 3));
    book.update("j", claim("s1", ClaimState::owner, 1));
    check(book.finished("j") && book.holder("j")->server_id == "s4", "a done claim holds");
    book.lapse("j", "s4");
    check(book.finished("j"), "a finished job stays finished when its server dies");
    book.update("j", claim("s4", ClaimState::bid, 1));
    check(book.finished("j"), "a later bid of the same server does not undo done");
    book.lapse("j", "s1");
    book.lapse("j", "s4");
    book.purge(std::chrono::steady_clock::now() + std::chrono::seconds(1));
    check(book.size() == 0, "purge drops finished jobs past the retention");
  }
  check(claim_hash("a", "b") != claim_hash("ab", ""), "the separator matters");
  {  // A bid to reject loses to every bid to run, however loaded (the busiest server's load is
     // 1000 × max_queue / 1 worker, far below rejecting_load); of rejecting bids, one is elected,
     // the same on both sides.
    for (int i = 0; i < 50; ++i) {
      const std::string job = "reject-" + std::to_string(i);
      ClaimBook at_s1, at_s2;
      at_s1.update(job, claim("s2", ClaimState::bid, 1, 1'000'000));
      at_s2.update(job, claim("s1", ClaimState::bid, 1, rejecting_load));
      check(at_s1.winner(job, claim("s1", ClaimState::bid, 1, rejecting_load)) == "s2" &&
                at_s2.winner(job, claim("s2", ClaimState::bid, 1, 1'000'000)) == "s2",
            "the server that can run the job wins over the one that rejects it");
      ClaimBook both_1, both_2;
      both_1.update(job, claim("s2", ClaimState::bid, 1, rejecting_load));
      both_2.update(job, claim("s1", ClaimState::bid, 1, rejecting_load));
      check(both_1.winner(job, claim("s1", ClaimState::bid, 1, rejecting_load)) ==
                both_2.winner(job, claim("s2", ClaimState::bid, 1, rejecting_load)),
            "of two rejecting servers, both elect the same one to publish the rejection");
    }
  }
  {  // Offers (work stealing): an offered claim holds nothing, and an alive owner or a done claim
     // beats it.
    ClaimBook book;
    book.update("j", claim("s1", ClaimState::offered, 2, 3000));
    check(book.holder("j") == nullptr, "an offer holds nothing");
    check(book.offer("j") && book.offer("j")->server_id == "s1", "the offer is seen");
    check(book.max_round("j") == 2 && book.max_bid_round("j") == 0, "an offer is a round but no bid");
    book.update("j", claim("s2", ClaimState::owner, 2, 1000));
    check(book.offer("j") == nullptr && book.holder("j")->server_id == "s2", "an owner of the round beats the offer");
    book.lapse("j", "s2");
    book.update("j", claim("s3", ClaimState::done, 1));
    check(book.offer("j") == nullptr && book.finished("j"), "a done claim beats an offer");
  }
  // Every server reaches the same verdict on an offer: the offering owner s1 (load 3000 counting
  // the job: 1 running + 2 queued on 1 worker) and two idle bidders s2, s3 (1000: the job alone).
  for (int i = 0; i < 50; ++i) {
    const std::string job = "offer-" + std::to_string(i);
    const Claim offer = claim("s1", ClaimState::offered, 2, 3000);
    const Claim b2 = claim("s2", ClaimState::bid, 2, 1000);
    const Claim b3 = claim("s3", ClaimState::bid, 2, 1000);
    ClaimBook at_s1, at_s2, at_s3;
    at_s1.update(job, b2);
    at_s1.update(job, b3);
    at_s2.update(job, offer);
    at_s2.update(job, b3);
    at_s3.update(job, offer);
    at_s3.update(job, b2);
    const std::string w1 = at_s1.winner(job, offer), w2 = at_s2.winner(job, b2), w3 = at_s3.winner(job, b3);
    check(w1 == w2 && w2 == w3, "the owner and both bidders elect the same server for an offered job");
    check(w1 != "s1", "an idle bidder takes the offered job from a busy owner");
    // The elected bidder dies before it owns the job: the other bidder, by the same rule at both.
    const std::string other = w1 == "s2" ? "s3" : "s2";
    at_s1.lapse(job, w1);
    (other == "s2" ? at_s2 : at_s3).lapse(job, w1);
    check(at_s1.winner(job, offer) == other && (other == "s2" ? at_s2.winner(job, b2) : at_s3.winner(job, b3)) == other,
          "when the elected bidder dies before owning, the other bidder is elected");
    at_s1.lapse(job, other);
    check(at_s1.winner(job, offer) == "s1", "with every bidder gone the owner keeps its job");
  }
  {  // Only a strictly lower load takes an offered job: an equal or higher one leaves it where it
     // is, as does a bid of another round (a late one, of the round before).
    ClaimBook at_owner, at_bidder;
    const Claim offer = claim("s1", ClaimState::offered, 3, 2000);
    at_bidder.update("j", offer);
    at_owner.update("j", claim("s0", ClaimState::bid, 3, 2000));  // equal: would win on the hash alone
    at_owner.update("j", claim("s2", ClaimState::bid, 3, 5000));
    at_owner.update("j", claim("s3", ClaimState::bid, 2, 0));
    check(at_owner.winner("j", offer) == "s1", "equal, higher and other-round bids leave the job with its owner");
    check(at_bidder.winner("j", claim("s0", ClaimState::bid, 3, 2000)) == "s1", "the equal bidder agrees: s1 keeps it");
    // Never back: s2 took it with load 1000 (its load counting the job) from s1 at 2000. Were s2
    // to offer it again, s1's bid counting the job is its old 2000 again, not below 1000.
    ClaimBook back;
    back.update("j", claim("s1", ClaimState::bid, 4, 2000));
    check(back.winner("j", claim("s2", ClaimState::offered, 4, 1000)) == "s2", "a moved job does not move back");
  }
  {  // A draining owner offers with rejecting_load: any bid takes the job, however loaded.
    ClaimBook book;
    book.update("j", claim("s2", ClaimState::bid, 2, 1'000'000));
    check(book.winner("j", claim("s1", ClaimState::offered, 2, rejecting_load)) == "s2",
          "a draining owner's job goes to any bidder");
  }
  {  // The offering owner dies: its offer lapses like an owner claim, and the bids of its round
     // elect among themselves (a takeover); a bid that was not below the offer may win now.
    ClaimBook book;
    book.update("j", claim("s1", ClaimState::offered, 2, 2000));
    book.update("j", claim("s3", ClaimState::bid, 2, 4000));
    check(book.winner("j", claim("s2", ClaimState::bid, 2, 5000)) == "s1", "while the owner lives, no bid counts");
    book.lapse("j", "s1");
    check(book.offer("j") == nullptr && book.holder("j") == nullptr, "a dead owner's offer is gone");
    check(book.winner("j", claim("s2", ClaimState::bid, 2, 5000)) == "s3", "then the bids elect as after any death");
  }
  {  // Who has spoken for a job in a round (an election waits for every active peer's word).
    ClaimBook book;
    check(!book.heard_from("j", "s2", 1), "nothing heard of a job no claim names");
    book.update("j", claim("s2", ClaimState::bid, 1));
    check(book.heard_from("j", "s2", 1) && !book.heard_from("j", "s3", 1), "a bid is s2's word, not s3's");
    check(!book.heard_from("j", "s2", 2), "a bid of round 1 is no word in round 2 (a takeover)");
    book.update("j", claim("s2", ClaimState::owner, 3));
    check(book.heard_from("j", "s2", 2), "an owner claim of a later round is a word");
    book.lapse("j", "s2");
    check(!book.heard_from("j", "s2", 1), "a lapsed claim is forgotten: no word");
    book.update("j", claim("s3", ClaimState::done, 0));
    check(book.heard_from("j", "s3", 5), "a done claim is a word in every round");
  }
  if (failures == 0) std::puts("claim book ok");
  return failures == 0 ? 0 : 1;
}
