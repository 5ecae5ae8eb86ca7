// SPDX-License-Identifier: MIT
#pragma once
// The barrier inside a step's parallel region (simulation.cpp, contact_pass.cpp): every thread of
// the team waits until all have arrived; what any thread wrote before it, every thread reads
// after it. It spins for a short, bounded time before it sleeps, whatever OMP_WAIT_POLICY says.
//
// Why not `#pragma omp barrier`: under OMP_WAIT_POLICY=passive, which a shared machine needs
// (spinning OpenMP threads made two threads 9× slower than one when the cores were busy,
// README "Performance"), libgomp's barrier sleeps at once, and on this VM a sleep and wake-up
// costs tens of µs against a step's 0.2–2 ms of work per thread. Spinning for up to `spin_limit`
// before sleeping catches a partner that is a little behind, and bounds what a thread burns when
// its partner has been descheduled (the shared-machine case). Measured (bench/RESULTS.md, "The
// step's barriers"): on two threads, passive, the small preset's voluntary context switches fell
// from 1.83 M to 1.17 M and its wall time by 15 %; workload (c)'s by 5 %, to within 4 % of
// libgomp's spinning barrier.
//
// A generation barrier: arrivals count up with acq_rel read-modify-writes, the last arrival
// resets the count and publishes a new generation (release), the others wait for it (acquire),
// so every write before the barrier happens before every read after it. The team size is passed
// at each call (omp_get_num_threads(): all threads of a team pass the same). Copying gives a fresh
// barrier (SimulationState is copied when a state is restored).

#include <atomic>
#include <chrono>
#include <cstdint>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace winnow::engine {

/// The calling thread's team: its size and this thread's number in it (1 and 0 outside a
/// parallel region, or without OpenMP).
inline int team_size() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}
inline int team_rank() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

class TeamBarrier {
 public:
  /// How long a thread spins before it sleeps.
  static constexpr std::chrono::microseconds spin_limit{50};

  TeamBarrier() = default;
  TeamBarrier(const TeamBarrier&) {}
  TeamBarrier& operator=(const TeamBarrier&) { return *this; }

  void arrive_and_wait(int team) {
    if (team <= 1) return;
    const std::uint32_t gen = m_generation.load(std::memory_order_acquire);
    if (m_arrived.fetch_add(1, std::memory_order_acq_rel) + 1 == static_cast<std::uint32_t>(team)) {
      m_arrived.store(0, std::memory_order_relaxed);  // before the release below: nobody arrives again until then
      m_generation.fetch_add(1, std::memory_order_acq_rel);
      m_generation.notify_all();
      return;
    }
    const auto start = std::chrono::steady_clock::now();
    for (unsigned spins = 0;; ++spins) {
      if (m_generation.load(std::memory_order_acquire) != gen) return;
      pause();
      if ((spins & 63u) == 63u && std::chrono::steady_clock::now() - start > spin_limit) break;
    }
    while (m_generation.load(std::memory_order_acquire) == gen) m_generation.wait(gen, std::memory_order_acquire);
  }

 private:
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }

  std::atomic<std::uint32_t> m_arrived{0};
  std::atomic<std::uint32_t> m_generation{0};
};

}  // namespace winnow::engine
