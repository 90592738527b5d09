#pragma once
// OpenMP loops over particles run in parallel only above this many particles: below it the
// fork/join and barrier costs exceed the work (measured: a 300-particle case ran 10x slower on
// 2 threads of a loaded machine than on 1).
#include <omp.h>

#include <array>
#include <cstddef>
#include <vector>

namespace slurry {
inline constexpr std::size_t kParallelThreshold = 2048;

// The static block of `team` threads' share of n items that thread t takes (as schedule(static)
// would, up to where the remainder goes).
inline std::array<std::size_t, 2> static_block(std::size_t n, int t, int team) {
  return {n * static_cast<std::size_t>(t) / static_cast<std::size_t>(team),
          n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(team)};
}

// Totals of K doubles over the items [0, n): body(i, acc) adds item i's terms into acc[0 .. K).
// On the team (n >= kParallelThreshold) each thread sums its contiguous block in item order, and
// the blocks' totals are added in thread order: the same bits in every run with the same team.
// `reduction(+)` does not give that (libgomp adds the threads' partials in the order they
// arrive: with three or more threads a total changes from run to run in its last bits).
// (The partials live in a buffer kept by the calling thread, written by the team through `part`:
// no allocation per call, which the prescribed flow makes every DEM step.)
template <std::size_t K, class Body>
std::array<double, K> ordered_totals(std::size_t n, Body&& body) {
  const bool team = n >= kParallelThreshold;
  thread_local std::vector<std::array<double, K>> partial;
  partial.assign(team ? static_cast<std::size_t>(omp_get_max_threads()) : 1, std::array<double, K>{});
  std::array<double, K>* const part = partial.data();
#pragma omp parallel if (team)
  {
    const int t = omp_get_thread_num();
    const std::array<std::size_t, 2> b = static_block(n, t, omp_get_num_threads());
    std::array<double, K> acc{};
    for (std::size_t i = b[0]; i < b[1]; ++i) body(i, acc.data());
    part[t] = acc;  // the team is never larger than omp_get_max_threads()
  }
  std::array<double, K> total{};
  for (const std::array<double, K>& a : partial)
    for (std::size_t k = 0; k < K; ++k) total[k] += a[k];
  return total;
}
}  // namespace slurry

namespace slurry {
// Threads a run uses unless told: all `cores` (usable_cpus()), except for small systems where the per-step
// synchronisation costs more than the work (below ~1000 particles per thread).
inline int default_run_threads(std::size_t n_particles, int cores) {
  const int by_size = static_cast<int>(n_particles / 1000);
  return by_size < 1 ? 1 : (by_size < cores ? by_size : cores);
}
}  // namespace slurry
