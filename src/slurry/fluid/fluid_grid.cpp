#include "slurry/fluid/fluid_grid.hpp"

#include <algorithm>
#include <cmath>
#include <string>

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

}  // namespace slurry
