#pragma once
// A barrier for the threads of one OpenMP team, spinning in user space.
//
// Why not `#pragma omp barrier`: libgomp's barrier wakes the waiting threads with a futex system
// call every time, even with OMP_WAIT_POLICY=active, and on this machine (a VM with page-table
// isolation) a system call costs about a microsecond: measured 1.3-1.4 us per `omp barrier` and
// 2.7 us per fork/join of an empty 2-thread region, against 0.04-0.07 us for this barrier
// (docs/performance.md, "Issue 7, fifth pass"). The granular bench step takes 40 us on
// two threads, so a handful of them was a quarter of it.
//
// How: the last thread to arrive resets the count and advances the generation; the others spin
// on the generation. A waiter that spins long yields its core, so that an oversubscribed team
// (more threads than free cores) still makes progress instead of burning the core the late
// thread needs. How long it spins first follows OMP_WAIT_POLICY as libgomp reads it: "active"
// about a millisecond, unset about 50 us, "passive" (what ./run sets) a few pause instructions
// (a pause is 20-30 ns here); with more threads than the process has CPUs (core/cpu_budget.hpp) a
// few pauses whatever the policy, since the thread waited for is then often not running at all. Memory: arrive (acq_rel) and the generation's release/acquire order every
// thread's writes before the barrier before every thread's reads after it, like omp barrier.
//
// Copying or moving gives a fresh barrier (it holds no state between uses).
#include <atomic>
#include <cstdlib>
#include <strings.h>
#include <thread>

#include "slurry/core/cpu_budget.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace slurry {

class TeamBarrier {
 public:
  TeamBarrier() = default;
  TeamBarrier(const TeamBarrier&) {}
  TeamBarrier& operator=(const TeamBarrier&) { return *this; }

  // Every one of the `team` threads calls this; none returns before all have arrived.
  void arrive_and_wait(int team) {
    if (team <= 1) return;
    const unsigned g = generation_.load(std::memory_order_acquire);
    if (count_.fetch_add(1, std::memory_order_acq_rel) == team - 1) {
      count_.store(0, std::memory_order_relaxed);
      generation_.store(g + 1, std::memory_order_release);
      return;
    }
    const unsigned budget = spins_before_yield(team);
    for (unsigned spins = 0; generation_.load(std::memory_order_acquire) == g; ++spins) {
      if (spins < budget) pause();
      else std::this_thread::yield();
    }
  }

  // Pauses a waiter spins before it yields its CPU: by OMP_WAIT_POLICY (`policy`, may be null),
  // and a few only when the team has more threads than `cpus`.
  static unsigned spin_budget(const char* policy, int team, int cpus) {
    if (team > cpus) return 16u;
    if (policy && strcasecmp(policy, "active") == 0) return 1u << 15;
    if (policy && strcasecmp(policy, "passive") == 0) return 16u;
    return 1u << 11;
  }

 private:
  static unsigned spins_before_yield(int team) {
    static const char* const policy = std::getenv("OMP_WAIT_POLICY");
    static const int cpus = usable_cpus();
    return spin_budget(policy, team, cpus);
  }
  static void pause() {
#if defined(__SSE2__)
    _mm_pause();
#endif
  }
  alignas(64) std::atomic<int> count_{0};
  alignas(64) std::atomic<unsigned> generation_{0};
};

}  // namespace slurry
