// Reading the fluid state: point interpolation for the particles (coupling), cell-centred
// velocities and the x-y averaged z-profile. Part of FluidSolver (fluid_solver.hpp). They read
// the whole grid (grid(), fields()): on a slab of a distributed run, the copy assembled after
// each step, so a particle's points may lie anywhere and nothing here communicates.
#include <algorithm>
#include <cmath>

#include "slurry/fluid/fluid_solver.hpp"

namespace slurry {

Vec3 FluidSolver::velocity_at(const Vec3& x) const {
  const FluidGrid& g = grid();
  const FluidFields& fields = this->fields();
  double pos[3] = {x.x, x.y, x.z};
  for (int e = 0; e < 2; ++e)  // periodic (a coordinate well inside [0, L) has floor(x / L) = 0)
    if (!(pos[e] >= 0.0 && pos[e] < (1.0 - 1e-10) * g.length(e))) pos[e] -= g.length(e) * std::floor(pos[e] / g.length(e));
  pos[2] = std::clamp(pos[2], 0.0, g.length(2));
  // Component d lives at x_d = i h_d (faces) and at cell centres in the other two directions:
  // per axis, the lower node and weight on both lattices, once for the three components.
  // Stay inside the halo: along d the faces run 0..n (n is the periodic image, or the top wall
  // for w); across, the cell centres run -1..n (halo: periodic image or wall ghost).
  int node[2][3];      // [0]: face lattice, [1]: centre lattice
  double weight[2][3];
  for (int e = 0; e < 3; ++e) {
    const double q = pos[e] / g.h(e);
    for (int lattice = 0; lattice < 2; ++lattice) {
      const double t = q - (lattice ? 0.5 : 0.0);
      int i = static_cast<int>(t);  // floor(t), without the libm-style sequence
      if (t < i) --i;
      double f = t - i;
      const int hi = g.n(e) - 1, lo = lattice ? -1 : 0;
      if (i > hi) { i = hi; f = 1.0; }
      if (i < lo) { i = lo; f = 0.0; }
      node[lattice][e] = i;
      weight[lattice][e] = f;
    }
  }
  const std::size_t sy = g.stride(1), sz = g.stride(2);
  double out[3];
  for (int d = 0; d < 3; ++d) {
    const int lx = d == 0 ? 0 : 1, ly = d == 1 ? 0 : 1, lz = d == 2 ? 0 : 1;
    const std::size_t base = g.index(node[lx][0], node[ly][1], node[lz][2]);
    const double wx[2] = {1.0 - weight[lx][0], weight[lx][0]};
    const double wy[2] = {1.0 - weight[ly][1], weight[ly][1]};
    const double wz[2] = {1.0 - weight[lz][2], weight[lz][2]};
    const double* u = fields.velocity[d].data() + base;
    const std::size_t off[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
    double s = 0.0;
    for (int c = 0; c < 8; ++c) {
      // A zero weight adds +-0 (the halo values are finite): no test needed.
      const double wt = wx[c & 1] * wy[(c >> 1) & 1] * wz[(c >> 2) & 1];
      s += wt * u[off[c]];
    }
    out[d] = s;
  }
  return {out[0], out[1], out[2]};
}

Vec3 FluidSolver::cell_velocity(int i, int j, int k) const {
  const FluidGrid& g = grid();
  const FluidFields& fields = this->fields();
  const std::size_t P = g.index(i, j, k);
  double out[3];
  for (int d = 0; d < 3; ++d) out[d] = 0.5 * (fields.velocity[d][P] + fields.velocity[d][P + g.stride(d)]);
  return {out[0], out[1], out[2]};
}

FluidZProfile FluidSolver::z_profile() const {
  const FluidGrid& g = grid();
  FluidZProfile prof;
  const double n_columns = static_cast<double>(g.nx()) * g.ny();
  for (int k = 0; k < g.nz(); ++k) {
    double ux = 0, uy = 0, eps = 0;
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const Vec3 u = cell_velocity(i, j, k);
        ux += u.x;
        uy += u.y;
        eps += fields().void_fraction[g.index(i, j, k)];
      }
    prof.z.push_back(g.cell_centre(2, k));
    prof.u_x.push_back(ux / n_columns);
    prof.u_y.push_back(uy / n_columns);
    prof.void_fraction.push_back(eps / n_columns);
  }
  return prof;
}

}  // namespace slurry
