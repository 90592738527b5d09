// Reading the fluid state: point interpolation for the particles (coupling), cell-centred
// velocities and the x-y averaged z-profile. Part of FluidSolver (fluid_solver.hpp).
#include <algorithm>
#include <cmath>

#include "slurry/fluid/fluid_solver.hpp"

namespace slurry {

Vec3 FluidSolver::velocity_at(const Vec3& x) const {
  const FluidGrid& g = grid_;
  double pos[3] = {x.x, x.y, x.z};
  for (int e = 0; e < 2; ++e) pos[e] -= g.length(e) * std::floor(pos[e] / g.length(e));  // periodic
  pos[2] = std::clamp(pos[2], 0.0, g.length(2));
  double out[3];
  for (int d = 0; d < 3; ++d) {
    // Component d lives at x_d = i h_d and at cell centres in the other two directions.
    int i0[3];
    double w[3];
    for (int e = 0; e < 3; ++e) {
      const double t = pos[e] / g.h(e) - (e == d ? 0.0 : 0.5);
      int i = static_cast<int>(std::floor(t));
      double f = t - i;
      // Stay inside the halo: along d the faces run 0..n (n is the periodic image, or the top
      // wall for w); across, the cell centres run -1..n (halo: periodic image or wall ghost).
      const int hi = g.n(e) - 1;
      const int lo = (e == d) ? 0 : -1;
      if (i > hi) { i = hi; f = 1.0; }
      if (i < lo) { i = lo; f = 0.0; }
      i0[e] = i;
      w[e] = f;
    }
    const std::vector<double>& u = f_.velocity[d];
    double s = 0.0;
    for (int c = 0; c < 8; ++c) {
      const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
      const double wt = (di ? w[0] : 1.0 - w[0]) * (dj ? w[1] : 1.0 - w[1]) * (dk ? w[2] : 1.0 - w[2]);
      if (wt != 0.0) s += wt * u[g.index(i0[0] + di, i0[1] + dj, i0[2] + dk)];
    }
    out[d] = s;
  }
  return {out[0], out[1], out[2]};
}

Vec3 FluidSolver::cell_velocity(int i, int j, int k) const {
  const std::size_t P = grid_.index(i, j, k);
  double out[3];
  for (int d = 0; d < 3; ++d) out[d] = 0.5 * (f_.velocity[d][P] + f_.velocity[d][P + grid_.stride(d)]);
  return {out[0], out[1], out[2]};
}

FluidZProfile FluidSolver::z_profile() const {
  const FluidGrid& g = grid_;
  FluidZProfile prof;
  const double n_columns = global_sum(static_cast<double>(g.nx()) * g.ny());
  for (int k = 0; k < g.nz(); ++k) {
    double ux = 0, uy = 0, eps = 0;
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const Vec3 u = cell_velocity(i, j, k);
        ux += u.x;
        uy += u.y;
        eps += f_.void_fraction[g.index(i, j, k)];
      }
    prof.z.push_back(g.cell_centre(2, k));
    prof.u_x.push_back(global_sum(ux) / n_columns);
    prof.u_y.push_back(global_sum(uy) / n_columns);
    prof.void_fraction.push_back(global_sum(eps) / n_columns);
  }
  return prof;
}

}  // namespace slurry
