// Reading the fluid state: point interpolation for the particles (coupling), cell-centred
// velocities and the x-y averaged z-profile. Part of FluidSolver (fluid_solver.hpp). They read
// the whole grid (grid(), fields()): on a slab of a distributed run, the copy assembled after
// each step, so a particle's points may lie anywhere and nothing here communicates.
#include <algorithm>
#include <cmath>

#include "slurry/fluid/fluid_solver.hpp"

namespace slurry {

// velocity_at: inline in fluid_solver.hpp (the coupling samples it at every particle once per
// fluid step; inlined there the grid's constants stay in registers across the loop).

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
