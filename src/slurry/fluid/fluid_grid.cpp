#include "slurry/fluid/fluid_grid.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/core.h>

#include "slurry/core/error.hpp"

namespace slurry {

namespace {
constexpr std::size_t kParallelCells = 16384;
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
  nz_whole_ = n_[2];
}

FluidGrid FluidGrid::slab(const FluidGrid& whole, int k_begin, int k_end, const Comm& comm, int below, int above) {
  if (!(0 <= k_begin && k_begin < k_end && k_end <= whole.nz()))
    throw InputError("fluid slab", fmt::format("layers [{}, {}) of {}", k_begin, k_end, whole.nz()),
                     "at least one layer inside the grid");
  FluidGrid g = whole;  // the same lengths and spacings, bit for bit
  g.n_[2] = k_end - k_begin;
  g.stride_ = whole.stride_;
  g.storage_ = g.stride_[2] * static_cast<std::size_t>(g.n_[2] + 2);
  g.parallel_ = g.owned_cells() >= kParallelCells;
  g.offset_ = {0, 0, k_begin};
  g.nz_whole_ = whole.nz();
  g.below_ = below;
  g.above_ = above;
  g.comm_ = &comm;
  g.partners_.clear();
  if (below >= 0) g.partners_.push_back(below);
  if (above >= 0) g.partners_.push_back(above);
  return g;
}

double FluidGrid::min_spacing() const { return std::min({h_[0], h_[1], h_[2]}); }

void FluidGrid::fill_periodic(std::vector<double>& f) const {
  const int nxl = n_[0], nyl = n_[1], nzl = n_[2];
  // x first (owned j), then y over the full x range, which fills the corners too.
  for (int k = -1; k <= nzl; ++k) {
    for (int j = 0; j < nyl; ++j) {
      f[index(-1, j, k)] = f[index(nxl - 1, j, k)];
      f[index(nxl, j, k)] = f[index(0, j, k)];
    }
    for (int i = -1; i <= nxl; ++i) {
      f[index(i, -1, k)] = f[index(i, nyl - 1, k)];
      f[index(i, nyl, k)] = f[index(i, 0, k)];
    }
  }
}

void FluidGrid::exchange_z(std::vector<double>& f) const {
  if (partners_.empty()) return;
  // One plane (stride_[2] doubles, x/y halo included) each way per neighbour: the owned layer
  // next to the border goes out, the neighbour's arrives in the halo layer beyond it.
  const std::size_t plane = stride_[2];
  send_.resize(partners_.size());
  recv_.resize(partners_.size());
  for (std::size_t q = 0; q < partners_.size(); ++q) {
    const bool down = partners_[q] == below_;
    const std::size_t from = index(-1, -1, down ? 0 : n_[2] - 1);
    send_[q].assign(f.begin() + static_cast<std::ptrdiff_t>(from), f.begin() + static_cast<std::ptrdiff_t>(from + plane));
    recv_[q].resize(plane);
  }
  comm_->exchange(partners_, send_, recv_, true);
  for (std::size_t q = 0; q < partners_.size(); ++q) {
    const bool down = partners_[q] == below_;
    const std::size_t to = index(-1, -1, down ? -1 : n_[2]);
    std::copy(recv_[q].begin(), recv_[q].end(), f.begin() + static_cast<std::ptrdiff_t>(to));
  }
}

}  // namespace slurry
