#include "slurry/core/parallel.hpp"
#include "slurry/neighbors/neighbor_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <type_traits>

namespace slurry {
namespace {

inline std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint64_t>(b);
}

template <class T, class A>
void permute(std::vector<T, A>& v, const std::vector<std::uint32_t>& order, std::vector<T, A>& scratch) {
  scratch.resize(v.size());
  for (std::size_t i = 0; i < order.size(); ++i) scratch[i] = v[order[i]];
  v.swap(scratch);
}

}  // namespace

void NeighborBuilder::configure(const Box& box, double max_center_cutoff, double skin) {
  periodic_z_ = box.lees_edwards;
  for (int d = 0; d < 3; ++d) L_[d] = box.L[d];
  const double reach = max_center_cutoff + skin;
  for (int d = 0; d < 3; ++d) {
    nc_[d] = std::max(1, static_cast<int>(std::floor(box.L[d] / reach)));
    nc_[d] = std::min(nc_[d], 1 << 10);
    cell_size_[d] = box.L[d] / nc_[d];
  }
  const int ncell = nc_[0] * nc_[1] * nc_[2];
  stencil_.assign(ncell, {});
  for (int cz = 0; cz < nc_[2]; ++cz)
    for (int cy = 0; cy < nc_[1]; ++cy)
      for (int cx = 0; cx < nc_[0]; ++cx) {
        std::set<int> cells;
        for (int dz = -1; dz <= 1; ++dz) {
          int z = cz + dz;
          bool across = false;
          if (z < 0 || z >= nc_[2]) {
            if (!periodic_z_) continue;
            z = (z + nc_[2]) % nc_[2];
            across = true;
          }
          for (int dy = -1; dy <= 1; ++dy) {
            const int y = (cy + dy + nc_[1]) % nc_[1];
            if (across) {
              // Lees-Edwards: the image across z is shifted in x by the (changing) offset, so
              // take the whole x-row there; minimum_image() sorts out the geometry.
              for (int x = 0; x < nc_[0]; ++x) cells.insert((z * nc_[1] + y) * nc_[0] + x);
            } else {
              for (int dx = -1; dx <= 1; ++dx) {
                const int x = (cx + dx + nc_[0]) % nc_[0];
                cells.insert((z * nc_[1] + y) * nc_[0] + x);
              }
            }
          }
        }
        stencil_[(cz * nc_[1] + cy) * nc_[0] + cx].assign(cells.begin(), cells.end());
      }
}

bool NeighborBuilder::needs_rebuild(const ParticleSet& p, const NeighborList& list, const Box& box) const {
  const std::size_t n = p.size();
  if (list.x0.size() != n) return true;
  // Two particles close in at most twice the largest displacement; across a Lees-Edwards face
  // the images also slide by the change of the offset since the build.
  double slide = 0;
  if (box.lees_edwards) {
    slide = box.le_offset - list.le_offset0;
    slide = std::abs(slide - box.L.x * std::nearbyint(slide / box.L.x));
  }
  const double lim = 0.5 * (list.skin - slide);
  if (lim <= 0) return true;
  const double lim2 = lim * lim;
  const double Lx = L_[0], Ly = L_[1], Lz = L_[2];
  const bool pz = periodic_z_;
  int moved = 0;
  // Displacements by minimum image: a particle wrapped across a periodic face has not moved.
#pragma omp parallel for reduction(| : moved) schedule(static) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    double dx = p.x[i] - list.x0[i], dy = p.y[i] - list.y0[i], dz = p.z[i] - list.z0[i];
    dx -= Lx * std::nearbyint(dx / Lx);
    dy -= Ly * std::nearbyint(dy / Ly);
    if (pz) dz -= Lz * std::nearbyint(dz / Lz);
    moved |= (dx * dx + dy * dy + dz * dz > lim2) ? 1 : 0;
  }
  return moved != 0;
}

bool NeighborBuilder::needs_rebuild(double max_displacement2, const NeighborList& list, const Box& box) {
  double slide = 0;
  if (box.lees_edwards) {
    slide = box.le_offset - list.le_offset0;
    slide = std::abs(slide - box.L.x * std::nearbyint(slide / box.L.x));
  }
  const double lim = 0.5 * (list.skin - slide);
  return lim <= 0 || max_displacement2 > lim * lim;
}

bool NeighborBuilder::needs_rebuild_streaming(double max_displacement2, double strain, const NeighborList& list,
                                              const Box& box) {
  if (!(strain >= 0)) return true;  // build time unknown (NaN): this test cannot vouch for the list
  // kick_drift folds x-displacements into one period: the streaming since the build must stay
  // well below half of it (it does: 0.25 Lx is thousands of steps at any rate).
  if (strain * box.L.z >= 0.25 * box.L.x) return true;
  double slide = 0;
  if (box.lees_edwards) {
    slide = (box.le_offset - list.le_offset0) - strain * box.L.z;
    slide = std::abs(slide - box.L.x * std::nearbyint(slide / box.L.x));
  }
  const double lim = (list.skin - slide - strain * list.cutoff) / (2.0 * (1.0 + strain));
  return lim <= 0 || max_displacement2 > lim * lim;
}

void NeighborBuilder::bin(const ParticleSet& p) {
  const std::size_t n = p.size();
  const int ncell = nc_[0] * nc_[1] * nc_[2];
  cell_of_.resize(n);
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    const double pos[3] = {p.x[i], p.y[i], p.z[i]};
    for (int d = 0; d < 3; ++d) c[d] = std::clamp(static_cast<int>(pos[d] / cell_size_[d]), 0, nc_[d] - 1);
    cell_of_[i] = static_cast<std::uint32_t>((c[2] * nc_[1] + c[1]) * nc_[0] + c[0]);
    ++cell_start_[cell_of_[i] + 1];
  }
  for (int c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
}

void NeighborBuilder::build(ParticleSet& p, NeighborList& list, const Box& box,
                            const std::vector<double>& pair_cut2, int n_species, std::vector<std::uint32_t>& order) {
  keep_histories(p, list);
  sort_by_cell(p, box, order);
  list_pairs(p, list, box, pair_cut2, n_species);
}

// 1. Keep the histories of the pairs in contact, keyed by (lower id, higher id).
void NeighborBuilder::keep_histories(const ParticleSet& p, const NeighborList& list) {
  const std::size_t n = p.size();
  kept_.clear();
  for (std::size_t i = 0; i + 1 < list.first.size() && i < n; ++i)
    for (std::uint32_t k = list.first[i]; k < list.first[i + 1]; ++k)
      if (list.touching[k])
        kept_.push_back({p.id[i], p.id[list.partner[k]], list.shear_x[k], list.shear_y[k], list.shear_z[k]});
}

// 2. Sort the particles by cell (counting sort) for memory locality in the pair loop.
void NeighborBuilder::sort_by_cell(ParticleSet& p, const Box& box, std::vector<std::uint32_t>& order) {
  (void)box;
  const std::size_t n = p.size();
  bin(p);
  order.resize(n);
  {
    std::vector<std::uint32_t>& fill = sorted_;
    fill.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }
  // The arrays permuted by a team, one array at a time per thread, each thread with its own
  // scratch (a rebuild of the resolved Table I cell spent about a third of its time here).
  auto arrays = p.double_arrays();
  const int team = n >= kParallelThreshold ? std::max(1, omp_get_max_threads()) : 1;
  if (static_cast<int>(scratch_.size()) < team) scratch_.resize(static_cast<std::size_t>(team));
#pragma omp parallel for schedule(static) num_threads(team) if (team > 1)
  for (std::size_t a = 0; a < arrays.size(); ++a)
    permute(*arrays[a], order, scratch_[static_cast<std::size_t>(omp_get_thread_num())]);
  permute(p.species, order, scratch_int_);
  permute(p.id, order, scratch_id_);
}

// 4, from the kept pairs' side (one rank, ids dense enough for a table): a kept pair (lower id,
// higher id) can only be listed in the row of its lower id, so a table from id to row and a scan of
// that row's few partners find it. The same pairs get the same histories as the search below (a
// binary search in the kept pairs for every listed pair: about 15 probes each, a third of a rebuild
// of the Table I cell; docs/performance.md, "Session 11: the neighbour build"). With ghosts an id
// may have two rows (a periodic image on the same rank): the search then. Returns false where it
// does not apply.
bool NeighborBuilder::reattach_by_row(const ParticleSet& p, NeighborList& list) {
  const std::size_t n = p.size();
  if (p.ghosts != 0 || n == 0) return false;
  std::int64_t lo = p.id[0], hi = p.id[0];
  for (std::size_t i = 0; i < n; ++i) {
    lo = std::min(lo, p.id[i]);
    hi = std::max(hi, p.id[i]);
  }
  if (lo < 0 || hi >= static_cast<std::int64_t>(2 * n + 64)) return false;
  constexpr std::uint32_t kNoRow = ~std::uint32_t{0};
  row_of_id_.assign(static_cast<std::size_t>(hi) + 1, kNoRow);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t& row = row_of_id_[static_cast<std::size_t>(p.id[i])];
    if (row != kNoRow) return false;  // an id twice: the search, as for ghosts
    row = static_cast<std::uint32_t>(i);
  }
  const std::size_t m = kept_.size();
  const std::int64_t ids = hi + 1;
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::size_t q = 0; q < m; ++q) {
    const PairHistory& h = kept_[q];
    if (h.lo < 0 || h.lo >= ids) continue;  // a particle gone since (none on one rank, but cheap)
    const std::uint32_t i = row_of_id_[static_cast<std::size_t>(h.lo)];
    if (i == kNoRow) continue;
    for (std::uint32_t k = list.first[i]; k < list.first[i + 1]; ++k)
      if (p.id[list.partner[k]] == h.hi) {  // at most once: a row lists a partner once
        list.shear_x[k] = h.sx;
        list.shear_y[k] = h.sy;
        list.shear_z[k] = h.sz;
        list.touching[k] = 1;
        break;
      }
  }
  return true;
}

// 3. Pairs within a_r + a_s + reach + skin, listed under the lower id; pairs of two ghosts are
//    left to the ranks that own them.
void NeighborBuilder::list_pairs(const ParticleSet& p, NeighborList& list, const Box& box,
                                 const std::vector<double>& pair_cut2, int n_species) {
  const std::size_t n = p.size(), n_owned = p.owned();
  // The particles of each cell: [cell_start_[c], cell_start_[c+1]) indexes them directly when
  // they are sorted by cell (one rank); a distributed run's ghosts, appended after the sorted
  // owned particles, are found through members_ (the same ranges, sorted by cell here).
  bin(p);
  const bool direct = p.ghosts == 0;
  if (!direct) {
    members_.resize(n);
    std::vector<std::uint32_t>& fill = sorted_;
    fill.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }
  std::sort(kept_.begin(), kept_.end(), [](const PairHistory& a, const PairHistory& b) { return a.key() < b.key(); });
  // A distributed rebuild may receive a pair's history twice (from both ranks that held it):
  // the copies are equal, keep one.
  kept_.erase(std::unique(kept_.begin(), kept_.end(), [](const PairHistory& a, const PairHistory& b) { return a.key() == b.key(); }),
              kept_.end());
  list.first.assign(n + 1, 0);
  // The rows in one block per thread, each listing into its own buffer, then concatenated: a row's
  // partners come in the same (stencil, cell, member) order whatever the blocks, so the list is
  // the one a single loop makes. One loop, compiled twice: without ghosts (one rank) it is the
  // loop of before issue 8.
  const std::size_t blocks = n >= kParallelThreshold ? static_cast<std::size_t>(std::max(1, omp_get_max_threads())) : 1;
  if (block_partners_.size() < blocks) block_partners_.resize(blocks);
  if (block_count_.size() < blocks) block_count_.resize(blocks);
  const auto scan = [&](auto with_ghosts) {
    constexpr bool kGhosts = decltype(with_ghosts)::value;
#pragma omp parallel for schedule(static) if (blocks > 1)
    for (std::size_t b = 0; b < blocks; ++b) {
      // `out` as a buffer with `count` entries in use, written without a branch per candidate:
      // the id test is a coin toss (ids are not ordered in space), and as a branch its
      // mispredictions were most of the scan (docs/performance.md, "Session 11: the neighbour
      // build"). It grows only when a row could overflow it (kept between builds).
      std::vector<std::uint32_t>& out = block_partners_[b];
      std::size_t count = 0;
      for (std::size_t i = n * b / blocks; i < n * (b + 1) / blocks; ++i) {
        list.first[i] = static_cast<std::uint32_t>(count);  // within the block, shifted below
        const Vec3 xi = p.position(i);
        const std::int64_t idi = p.id[i];
        const int si = p.species[i];
        [[maybe_unused]] const bool ghost_i = kGhosts && i >= n_owned;
        for (int c : stencil_[cell_of_[i]]) {
          const std::uint32_t m0 = cell_start_[c], m1 = cell_start_[c + 1];
          if (out.size() < count + (m1 - m0)) out.resize(std::max(2 * out.size(), count + (m1 - m0)));
          std::uint32_t* const w = out.data();
          for (std::uint32_t m = m0; m < m1; ++m) {
            const std::uint32_t j = kGhosts ? members_[m] : m;
            bool keep = p.id[j] > idi;
            if constexpr (kGhosts) keep = keep && !(ghost_i && j >= n_owned);
            int zs;
            const Vec3 d = box.minimum_image(p.position(j) - xi, zs);
            keep = keep & (norm2(d) < pair_cut2[si * n_species + p.species[j]]);
            w[count] = j;  // kept only if `keep`: the next candidate overwrites it otherwise
            count += keep ? 1 : 0;
          }
        }
      }
      block_count_[b] = count;
    }
  };
  if (direct) scan(std::false_type{});
  else scan(std::true_type{});
  std::vector<std::size_t> base(blocks + 1, 0);
  for (std::size_t b = 0; b < blocks; ++b) base[b + 1] = base[b] + block_count_[b];
  list.partner.resize(base[blocks]);
#pragma omp parallel for schedule(static) if (blocks > 1)
  for (std::size_t b = 0; b < blocks; ++b) {
    std::copy(block_partners_[b].begin(), block_partners_[b].begin() + static_cast<std::ptrdiff_t>(block_count_[b]),
              list.partner.begin() + static_cast<std::ptrdiff_t>(base[b]));
    for (std::size_t i = n * b / blocks; i < n * (b + 1) / blocks; ++i)
      list.first[i] += static_cast<std::uint32_t>(base[b]);
  }
  list.first[n] = static_cast<std::uint32_t>(list.partner.size());

  // 4. Histories back onto the new list.
  const std::size_t np = list.partner.size();
  list.shear_x.assign(np, 0.0);
  list.shear_y.assign(np, 0.0);
  list.shear_z.assign(np, 0.0);
  list.touching.assign(np, 0);
  list.reach2.clear();  // the pair pass refills it for the new pairs
  if (!kept_.empty() && !reattach_by_row(p, list)) {
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = list.first[i]; k < list.first[i + 1]; ++k) {
        const std::uint64_t key = pair_key(p.id[i], p.id[list.partner[k]]);
        auto it = std::lower_bound(kept_.begin(), kept_.end(), key, [](const PairHistory& a, std::uint64_t b) { return a.key() < b; });
        if (it != kept_.end() && it->key() == key) {
          list.shear_x[k] = it->sx;
          list.shear_y[k] = it->sy;
          list.shear_z[k] = it->sz;
          list.touching[k] = 1;
        }
      }
  }
  list.x0 = p.x;
  list.y0 = p.y;
  list.z0 = p.z;
  list.le_offset0 = box.le_offset;
  ++list.builds;
}

void mark_image_rows(const ParticleSet& p, NeighborList& list, const Box& box) {
  const std::size_t rows = list.first.empty() ? 0 : list.first.size() - 1;
  // Exact only if no listed separation can reach half the box: at most the listing distance at
  // the build, plus the skin it may change by before the next.
  const double span = list.cutoff + list.skin;
  const bool exact = !list.wraps_between_builds && span < 0.5 * box.L.x && span < 0.5 * box.L.y;
  list.row_image.assign(rows, exact ? 0 : 1);
  if (!exact) return;
  for (std::size_t i = 0; i < rows; ++i)
    for (std::uint32_t q = list.first[i]; q < list.first[i + 1]; ++q) {
      const std::uint32_t j = list.partner[q];
      if (std::abs(p.x[j] - p.x[i]) > 0.5 * box.L.x || std::abs(p.y[j] - p.y[i]) > 0.5 * box.L.y) {
        list.row_image[i] = 1;
        break;
      }
    }
}

}  // namespace slurry
