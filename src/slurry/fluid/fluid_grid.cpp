#include "slurry/fluid/fluid_grid.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/core.h>
#include <omp.h>

#include "slurry/core/error.hpp"

namespace slurry {

namespace {
constexpr std::size_t kParallelCells = 16384;
}

bool FluidGrid::components_side_by_side() const {
  return !partitioned() && !parallel_ && !omp_in_parallel() && omp_get_max_threads() > 1;
}

FluidGrid::FluidGrid(Vec3 size, std::array<int, 3> cells) : n_(cells), L_{size.x, size.y, size.z} {
  for (int d = 0; d < 3; ++d) {
    if (!(std::isfinite(L_[d]) && L_[d] > 0))
      throw InputError("domain.size", std::to_string(L_[d]), "each side a positive length (m)");
  }
  if (n_[0] < 1 || n_[1] < 1 || n_[2] < 2)
    throw InputError("domain.cells",
                     std::to_string(n_[0]) + " x " + std::to_string(n_[1]) + " x " + std::to_string(n_[2]),
                     "nx >= 1, ny >= 1, nz >= 2");
  for (int d = 0; d < 3; ++d) h_[d] = L_[d] / n_[d];
  stride_ = {1, static_cast<std::size_t>(n_[0] + 2),
             static_cast<std::size_t>(n_[0] + 2) * static_cast<std::size_t>(n_[1] + 2)};
  storage_ = stride_[2] * static_cast<std::size_t>(n_[2] + 2);
  parallel_ = owned_cells() >= kParallelCells;
  n_whole_ = n_;
}

FluidGrid FluidGrid::brick(const FluidGrid& whole, std::array<int, 3> lo, std::array<int, 3> hi, const Comm& comm,
                           const Neighbours& neighbour) {
  for (int d = 0; d < 3; ++d)
    if (!(0 <= lo[d] && lo[d] < hi[d] && hi[d] <= whole.n_[d]))
      throw InputError("fluid brick", fmt::format("cells [{}, {}) of {} along {}", lo[d], hi[d], whole.n_[d], "xyz"[d]),
                       "at least one cell inside the grid along each axis");
  FluidGrid g = whole;  // the same lengths and spacings, bit for bit
  for (int d = 0; d < 3; ++d) g.n_[d] = hi[d] - lo[d];
  g.stride_ = {1, static_cast<std::size_t>(g.n_[0] + 2),
               static_cast<std::size_t>(g.n_[0] + 2) * static_cast<std::size_t>(g.n_[1] + 2)};
  g.storage_ = g.stride_[2] * static_cast<std::size_t>(g.n_[2] + 2);
  g.parallel_ = g.owned_cells() >= kParallelCells;
  g.offset_ = lo;
  g.n_whole_ = whole.n_;
  g.neighbour_ = neighbour;
  g.comm_ = &comm;
  const int me = comm.rank();
  for (int d = 0; d < 3; ++d) {
    g.partners_[d].clear();
    // x and y: cut where a neighbour is another rank (else the periodic copy); z: where a side
    // has a neighbour rather than a wall.
    g.cut_[d] = false;
    for (int s = 0; s < 2; ++s) {
      const int q = neighbour[d][s];
      if (d < 2 ? q != me : q >= 0) g.cut_[d] = true;
      if (q >= 0 && q != me && std::find(g.partners_[d].begin(), g.partners_[d].end(), q) == g.partners_[d].end())
        g.partners_[d].push_back(q);
    }
    if (d < 2 && g.cut_[d] && (neighbour[d][0] < 0 || neighbour[d][1] < 0))
      throw InputError("fluid brick", fmt::format("a wall along {}", "xyz"[d]), "x and y are periodic");
  }
  return g;
}

FluidGrid FluidGrid::slab(const FluidGrid& whole, int k_begin, int k_end, const Comm& comm, int below, int above) {
  const int me = comm.rank();
  return brick(whole, {0, 0, k_begin}, {whole.nx(), whole.ny(), k_end}, comm, {{{me, me}, {me, me}, {below, above}}});
}

double FluidGrid::min_spacing() const { return std::min({h_[0], h_[1], h_[2]}); }

// A layer normal to d is every entry of the other two axes, halo included: (n_a + 2)(n_b + 2).
void FluidGrid::copy_layer(int d, const std::vector<double>& f, int layer, double* out) const {
  const int a = d == 0 ? 1 : 0, b = d == 2 ? 1 : 2;
  std::size_t m = 0;
  for (int jb = -1; jb <= n_[b]; ++jb) {
    std::size_t idx = stride_[d] * static_cast<std::size_t>(layer + 1) + stride_[b] * static_cast<std::size_t>(jb + 1);
    for (int ja = -1; ja <= n_[a]; ++ja, idx += stride_[a]) out[m++] = f[idx];
  }
}

void FluidGrid::paste_layer(int d, std::vector<double>& f, int layer, const double* in) const {
  const int a = d == 0 ? 1 : 0, b = d == 2 ? 1 : 2;
  std::size_t m = 0;
  for (int jb = -1; jb <= n_[b]; ++jb) {
    std::size_t idx = stride_[d] * static_cast<std::size_t>(layer + 1) + stride_[b] * static_cast<std::size_t>(jb + 1);
    for (int ja = -1; ja <= n_[a]; ++ja, idx += stride_[a]) f[idx] = in[m++];
  }
}

void FluidGrid::exchange(int d, std::vector<double>& f) const {
  const int n = n_[d];
  if (!cut_[d]) {
    if (d == 2) return;  // the z halo of a whole grid: wall ghosts only
    // The periodic image: layer -1 is layer n - 1, layer n is layer 0.
    const int a = d == 0 ? 1 : 0, b = 2;
    const std::size_t sd = stride_[d], shift = sd * static_cast<std::size_t>(n);
    for (int jb = -1; jb <= n_[b]; ++jb) {
      std::size_t idx = sd + stride_[b] * static_cast<std::size_t>(jb + 1);  // layer 0
      for (int ja = -1; ja <= n_[a]; ++ja, idx += stride_[a]) {
        f[idx - sd] = f[idx + shift - sd];
        f[idx + shift] = f[idx];
      }
    }
    return;
  }
  // Each partner gets the owned layers that face it (layer 0 if it is the neighbour below,
  // layer n - 1 if above; both, in that order, when it is both: two bricks on a periodic axis)
  // and sends its own the same way, so its layer 0 lands in the halo above (n) and its last
  // layer in the halo below (-1).
  const std::vector<int>& partners = partners_[d];
  const std::size_t L = layer_size(d);
  send_.resize(partners.size());
  recv_.resize(partners.size());
  for (std::size_t q = 0; q < partners.size(); ++q) {
    const bool below = neighbour_[d][0] == partners[q], above = neighbour_[d][1] == partners[q];
    const std::size_t count = (below ? 1u : 0u) + (above ? 1u : 0u);
    send_[q].resize(count * L);
    recv_[q].resize(count * L);
    std::size_t at = 0;
    if (below) copy_layer(d, f, 0, send_[q].data() + (at++) * L);
    if (above) copy_layer(d, f, n - 1, send_[q].data() + at * L);
  }
  comm_->exchange(partners, send_, recv_, true);
  for (std::size_t q = 0; q < partners.size(); ++q) {
    const bool below = neighbour_[d][0] == partners[q], above = neighbour_[d][1] == partners[q];
    std::size_t at = 0;
    if (above) paste_layer(d, f, n, recv_[q].data() + (at++) * L);
    if (below) paste_layer(d, f, -1, recv_[q].data() + at * L);
  }
}

}  // namespace slurry
