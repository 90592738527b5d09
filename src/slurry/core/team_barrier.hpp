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
// (a pause is 20-30 ns here). Memory: arrive (acq_rel) and the generation's release/acquire order every
// thread's writes before the barrier before every thread's reads after it, like omp barrier.
//
// Copying or moving gives a fresh barrier (it holds no state between uses).
#include <atomic>
#include <cstdlib>
#include <strings.h>
#include <thread>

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
    for (unsigned spins = 0; generation_.load(std::memory_order_acquire) == g; ++spins) {
      if (spins < spins_before_yield()) pause();
      else std::this_thread::yield();
    }
  }

 private:
  static unsigned spins_before_yield() {
    static const unsigned n = [] {
      const char* w = std::getenv("OMP_WAIT_POLICY");
      if (w && (strcasecmp(w, "active") == 0)) return 1u << 15;
      if (w && (strcasecmp(w, "passive") == 0)) return 16u;
      return 1u << 11;
    }();
    return n;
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
