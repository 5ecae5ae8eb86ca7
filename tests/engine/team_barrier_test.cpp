// SPDX-License-Identifier: MIT
// The step's team barrier (engine/src/team_barrier.hpp) against what a barrier must guarantee:
// nobody leaves before everybody has arrived, and every write before it is seen by every thread
// after it, over many reuses of one barrier, in the spinning and in the sleeping path. Plain
// std::threads, so the tsan tier checks the ordering too (TSan sees std::atomic, not libgomp).
#include "team_barrier.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <thread>
#include <vector>

namespace winnow::engine {
namespace {

// Runs body(rank) on `team` threads and joins them.
template <typename Body>
void on_team(int team, Body body) {
  std::vector<std::thread> threads;
  for (int rank = 0; rank < team; ++rank) threads.emplace_back(body, rank);
  for (std::thread& t : threads) t.join();
}

TEST(TeamBarrier, EveryThreadSeesEveryWriteMadeBeforeIt) {
  // Plain (non-atomic) slots written before the barrier and read by every thread after it, then
  // a second barrier before the next round overwrites them: a thread let through early reads a
  // slot of the round before (and TSan reports the race). 3 threads on 2 cores make a thread
  // arrive descheduled, the sleeping path; 2 threads mostly meet while spinning.
  for (const int team : {2, 3}) {
    TeamBarrier barrier;
    constexpr int rounds = 3000;
    std::vector<long> slot(static_cast<std::size_t>(team), -1);
    std::atomic<int> wrong{0};
    on_team(team, [&](int rank) {
      for (int r = 0; r < rounds; ++r) {
        slot[static_cast<std::size_t>(rank)] = static_cast<long>(r) * team + rank;
        barrier.arrive_and_wait(team);
        for (int k = 0; k < team; ++k) {
          if (slot[static_cast<std::size_t>(k)] != static_cast<long>(r) * team + k) wrong.fetch_add(1);
        }
        barrier.arrive_and_wait(team);
      }
    });
    EXPECT_EQ(wrong.load(), 0) << team << " threads";
  }
}

TEST(TeamBarrier, AThreadThatSleptPastTheSpinLimitIsWokenWhenTheLastArrives) {
  // The partner arrives 20 spin limits late, so the waiter has gone to sleep; it must wake
  // then, not before (returned_early) and not never (the test would hang: ctest's timeout).
  TeamBarrier barrier;
  std::atomic<bool> partner_arrived{false};
  std::atomic<bool> returned_early{false};
  on_team(2, [&](int rank) {
    if (rank == 1) {
      std::this_thread::sleep_for(20 * TeamBarrier::spin_limit);
      partner_arrived.store(true);
      barrier.arrive_and_wait(2);
    } else {
      barrier.arrive_and_wait(2);
      if (!partner_arrived.load()) returned_early.store(true);
    }
  });
  EXPECT_FALSE(returned_early.load());
}

TEST(TeamBarrier, ATeamOfOneDoesNotWait) {
  TeamBarrier barrier;
  for (int i = 0; i < 3; ++i) barrier.arrive_and_wait(1);  // would block forever if it counted
  SUCCEED();
}

TEST(TeamBarrier, ACopyIsAFreshBarrier) {
  // SimulationState is copied when a state is restored: the copy must not inherit a count.
  TeamBarrier barrier;
  std::atomic<bool> arrived{false};
  std::thread first([&] {
    arrived.store(true);
    barrier.arrive_and_wait(2);  // waits for the second arrival below
  });
  while (!arrived.load()) std::this_thread::yield();
  std::this_thread::sleep_for(std::chrono::milliseconds(1));  // let `first` be counted in `barrier`
  TeamBarrier copy = barrier;
  std::atomic<int> passed{0};
  on_team(2, [&](int) {
    copy.arrive_and_wait(2);
    passed.fetch_add(1);
  });
  EXPECT_EQ(passed.load(), 2);
  barrier.arrive_and_wait(2);  // releases `first`
  first.join();
}

}  // namespace
}  // namespace winnow::engine
