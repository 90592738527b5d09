#include "slurry/fluid/boundary_conditions.hpp"

namespace slurry {

void fill_cell_halo(const FluidGrid& g, std::vector<double>& f) {
  const int nz = g.nz();
  for (int j = 0; j < g.ny(); ++j)
    for (int i = 0; i < g.nx(); ++i) {
      f[g.index(i, j, -1)] = f[g.index(i, j, 0)];
      f[g.index(i, j, nz)] = f[g.index(i, j, nz - 1)];
    }
  g.fill_periodic(f);
}

void fill_cell_halo_linear(const FluidGrid& g, std::vector<double>& f) {
  const int nz = g.nz();
  for (int j = 0; j < g.ny(); ++j)
    for (int i = 0; i < g.nx(); ++i) {
      f[g.index(i, j, -1)] = 2.0 * f[g.index(i, j, 0)] - f[g.index(i, j, 1)];
      f[g.index(i, j, nz)] = 2.0 * f[g.index(i, j, nz - 1)] - f[g.index(i, j, nz - 2)];
    }
  g.fill_periodic(f);
}

void fill_velocity_halo(const FluidGrid& g, int d, std::vector<double>& f, double bottom, double top) {
  const int nz = g.nz();
  for (int j = 0; j < g.ny(); ++j)
    for (int i = 0; i < g.nx(); ++i) {
      if (d < 2) {
        f[g.index(i, j, -1)] = 2.0 * bottom - f[g.index(i, j, 0)];
        f[g.index(i, j, nz)] = 2.0 * top - f[g.index(i, j, nz - 1)];
      } else {
        f[g.index(i, j, -1)] = 0.0;
        f[g.index(i, j, 0)] = 0.0;
        f[g.index(i, j, nz)] = 0.0;
      }
    }
  g.fill_periodic(f);
}

void cell_to_faces(const FluidGrid& g, int d, const std::vector<double>& cell, std::vector<double>& face) {
  const std::size_t s = g.stride(d);
  const int k_begin = d == 2 ? 0 : -1;
  const int k_end = g.nz() + 1;  // x/y-faces: the ghost layers too; z-faces: up to the top wall
  g.for_each(k_begin, k_end, [&](int, int, int, std::size_t P) { face[P] = 0.5 * (cell[P] + cell[P - s]); });
  g.fill_periodic(face);
}

}  // namespace slurry
