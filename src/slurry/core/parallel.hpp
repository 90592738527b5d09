#pragma once
// OpenMP loops over particles run in parallel only above this many particles: below it the
// fork/join and barrier costs exceed the work (measured: a 300-particle case ran 10x slower on
// 2 threads of a loaded machine than on 1).
#include <cstddef>

namespace slurry {
inline constexpr std::size_t kParallelThreshold = 2048;
}

namespace slurry {
// Threads a run uses unless told: all cores, except for small systems where the per-step
// synchronisation costs more than the work (below ~1000 particles per thread).
inline int default_run_threads(std::size_t n_particles, int cores) {
  const int by_size = static_cast<int>(n_particles / 1000);
  return by_size < 1 ? 1 : (by_size < cores ? by_size : cores);
}
}  // namespace slurry
