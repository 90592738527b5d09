#pragma once
// Fixed chunks of particle rows for the coupling's per-cell sums (FluidParticleCoupling::to_fluid).
//
// Why: the per-cell sums of a coupling (solid volume and momentum, Eq. 21; the interval's drag,
// Eq. 19; n beta, Eq. 24) gather terms from every particle, and to_fluid was the largest serial
// part of the resolved step on two threads. A team of threads sums chunks of rows separately.
// The chunks depend on the number of particles alone, never on the team, and their sums are
// added in chunk order: every team size gives the same bits. Each chunk keeps its sums over all
// cells (there are about 20 particles per cell: 8 chunks of 7 sums per cell are fewer operations
// than finding the cells each chunk touches).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/coupling/void_fraction.hpp"

namespace slurry {

struct ParticleChunk {
  std::size_t begin = 0, end = 0;      // its rows [begin, end)
  std::vector<std::size_t> row_end;  // where each of its new rows ends in `share`
  std::vector<CellShare> share;       // its new rows (kept or recomputed), row after row
  std::size_t base = 0;               // where its rows start in the concatenated rows
  bool new_radius = false;            // a row's radius is not in the beta table yet
  std::vector<double> sums;            // `width` sums per cell
  Vec3 particle_total;                 // sum of its particles' interval drag

  void open_sums(std::size_t cells, std::size_t width) { sums.assign(width * cells, 0.0); }
  double* at(std::uint32_t cell, std::size_t width) { return sums.data() + cell * width; }
};

// 8 chunks from 32,768 rows (so a team of up to 8 threads has one each), one per 4,096 below.
inline constexpr std::size_t kChunkRows = 4096, kMaxChunks = 8;

inline void split_into_chunks(std::size_t n, std::vector<ParticleChunk>& chunks) {
  const std::size_t k = std::clamp<std::size_t>(n / kChunkRows, 1, kMaxChunks);
  chunks.resize(k);
  for (std::size_t q = 0; q < k; ++q) {
    chunks[q].begin = n * q / k;
    chunks[q].end = n * (q + 1) / k;
  }
}

}  // namespace slurry
