#include "slurry/fluid/boundary_conditions.hpp"

namespace slurry {

// On a brick the z layers facing a neighbour come from exchange_z first, so that a wall ghost
// computed from the layer next to it (linear extrapolation on a one-layer brick) reads the
// neighbour's value; only the bricks holding a wall write its ghosts; the x and then the y halo
// come last, each over the other axes' halo too, so that the edges and corners are filled. (w's wall face, an owned layer, is
// written before the exchange: fill_velocity_halo.)

void fill_cell_halo(const FluidGrid& g, std::vector<double>& f) {
  g.exchange_z(f);
  const int nz = g.nz();
  for (int j = 0; j < g.ny(); ++j)
    for (int i = 0; i < g.nx(); ++i) {
      if (g.bottom_wall()) f[g.index(i, j, -1)] = f[g.index(i, j, 0)];
      if (g.top_wall()) f[g.index(i, j, nz)] = f[g.index(i, j, nz - 1)];
    }
  g.fill_xy_halo(f);
}

void fill_cell_halo_linear(const FluidGrid& g, std::vector<double>& f) {
  g.exchange_z(f);
  const int nz = g.nz();
  for (int j = 0; j < g.ny(); ++j)
    for (int i = 0; i < g.nx(); ++i) {
      if (g.bottom_wall()) f[g.index(i, j, -1)] = 2.0 * f[g.index(i, j, 0)] - f[g.index(i, j, 1)];
      if (g.top_wall()) f[g.index(i, j, nz)] = 2.0 * f[g.index(i, j, nz - 1)] - f[g.index(i, j, nz - 2)];
    }
  g.fill_xy_halo(f);
}

void fill_velocity_halo(const FluidGrid& g, int d, std::vector<double>& f, double bottom, double top) {
  const int nz = g.nz();
  if (d == 2) {
    // The wall faces: k = 0 of the bottom slab, k = nz of the top one (on a slab above another,
    // k = 0 is the border face, an unknown of this slab). Zeroed before the exchange: a one-layer
    // bottom slab sends its k = 0, the wall face, to the slab above as that slab's k = -1.
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        if (g.bottom_wall()) {
          f[g.index(i, j, -1)] = 0.0;
          f[g.index(i, j, 0)] = 0.0;
        }
        if (g.top_wall()) f[g.index(i, j, nz)] = 0.0;
      }
    g.exchange_z(f);
  } else {
    g.exchange_z(f);
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        if (g.bottom_wall()) f[g.index(i, j, -1)] = 2.0 * bottom - f[g.index(i, j, 0)];
        if (g.top_wall()) f[g.index(i, j, nz)] = 2.0 * top - f[g.index(i, j, nz - 1)];
      }
  }
  g.fill_xy_halo(f);
}

void cell_to_faces(const FluidGrid& g, int d, const std::vector<double>& cell, std::vector<double>& face) {
  const std::size_t s = g.stride(d);
  const int k_begin = d == 2 ? 0 : -1;
  const int k_end = g.nz() + 1;  // x/y-faces: the ghost layers too; z-faces: up to the top wall
  g.for_each(k_begin, k_end, [&](int, int, int, std::size_t P) { face[P] = 0.5 * (cell[P] + cell[P - s]); });
  g.fill_halo(face);
}

}  // namespace slurry
