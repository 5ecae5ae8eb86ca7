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
  if (failures == 0) std::puts("claim book ok");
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
  return failures == 0 ? 0 : 1;
}
