#pragma once
// The threaded pair pass (pair_forces.cpp) without full-size per-thread force arrays.
//
// The half pair list writes to both particles of a pair. Each thread of a team owns a
// contiguous block of the list's rows (split by listed pairs, so the blocks carry similar work)
// and writes the forces of its own particles straight into p.f / p.t. A pair whose partner lies
// in another thread's block puts the partner's share into the thread's small "foreign" buffer
// instead, and after the loop each thread adds the other threads' foreign shares of its own
// particles. The particles are cell-sorted at rebuilds, so few partners are foreign (those next
// to a block border, and across a periodic face): no atomics, no zeroing and reducing of
// 6 N doubles per thread per step. The static blocks also make a threaded run reproducible:
// a team of the same size sums every force in the same order every time.
#include <cstdint>
#include <vector>

#include "slurry/core/team_barrier.hpp"

namespace slurry {

struct ForceBuffers {
  int team = 0;  // the team size the split was made for (0: none yet)
  std::size_t rows = 0, pairs = 0;
  std::vector<std::size_t> row_begin;                // team + 1: thread t owns rows [row_begin[t], row_begin[t + 1])
  std::vector<std::int32_t> slot;                    // per listed pair: -1 (partner in the same block) or its foreign slot
  std::vector<std::vector<std::uint32_t>> foreign;   // per thread: the partners outside its block, sorted, once each
  std::vector<std::vector<double>> f;                // per thread: 6 doubles (fx fy fz tx ty tz) per foreign slot
  TeamBarrier barrier;                               // the pass's one barrier: foreign shares complete

  // Splits the CSR list (first: rows + 1 offsets, partner) among `team` threads.
  void build(int team, const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& partner);
  bool fits(int t, std::size_t n_rows, std::size_t n_pairs) const {
    return team == t && rows == n_rows && pairs == n_pairs;
  }
};

}  // namespace slurry
