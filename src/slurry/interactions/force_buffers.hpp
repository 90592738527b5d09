#pragma once
// Per-thread force and torque accumulators: the half pair list writes to both particles of a
// pair, so each OpenMP thread sums into its own arrays (no atomics in the hot loop), and the
// arrays are summed into the ParticleSet afterwards. Sized once; no allocation per step.
#include <vector>

#include "slurry/particles/particle_set.hpp"

namespace slurry {

struct ForceBuffers {
  int threads = 1;
  std::size_t n = 0;
  std::vector<double> f;  // [thread][component 0..5][particle]: fx fy fz tx ty tz

  void resize(int n_threads, std::size_t n_particles) {
    threads = n_threads;
    n = n_particles;
    f.assign(static_cast<std::size_t>(threads) * 6 * n, 0.0);
  }
  double* of(int thread, int component) { return f.data() + (static_cast<std::size_t>(thread) * 6 + component) * n; }
};

}  // namespace slurry
