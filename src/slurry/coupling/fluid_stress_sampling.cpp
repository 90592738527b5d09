#include "slurry/coupling/fluid_stress_sampling.hpp"

#include <algorithm>

#include "slurry/fluid/boundary_conditions.hpp"
#include "slurry/fluid/mixture_viscosity.hpp"
#include "slurry/fluid/viscous_stress.hpp"

namespace slurry {

void effective_stress_divergence(const FluidSolver& fluid, std::vector<Vec3>& div_stress) {
  const FluidGrid& g = fluid.grid();
  const FluidFields& f = fluid.fields();
  const FluidParams& prm = fluid.params();
  const double eta = prm.viscosity;

  // Copies with their halos filled as the solver fills them (the solver refreshes its own halos
  // only inside step(); the owned values may have been reset by set_phase_fields since).
  std::vector<double> eps = f.void_fraction, p = f.pressure, extra(g.storage_size(), 0.0);
  fill_cell_halo(g, eps);
  fill_cell_halo(g, p);
  for (std::size_t P = 0; P < extra.size(); ++P)
    extra[P] = batchelor_green_viscosity(1.0 - eps[P], eta, prm.bg_D, prm.bg_F) - eta;  // Eq. (42)
  // Mixture velocity u_v = eps u + phi u_p on the faces, Eq. (38), then div tau per component:
  // the components side by side on a small grid (FluidGrid::components_side_by_side; each is
  // the arithmetic of one thread). This runs at every coupling, between the particles' threaded
  // passes (docs/performance.md, "Session 13").
  FaceVector mixture, divergence, eps_face, solid_face;
  FaceVector solid = f.solid_velocity;  // its halo filled below (the fields' own may be stale)
  const int nz = g.nz();
  const auto mixture_component = [&](int d) {
    fill_cell_halo_linear(g, solid[d]);
    eps_face[d].resize(g.storage_size());
    solid_face[d].resize(g.storage_size());
    cell_to_faces(g, d, eps, eps_face[d]);
    cell_to_faces(g, d, solid[d], solid_face[d]);
    mixture[d].resize(g.storage_size());
    for (std::size_t P = 0; P < eps_face[d].size(); ++P)
      mixture[d][P] = eps_face[d][P] * f.velocity[d][P] + (1.0 - eps_face[d][P]) * solid_face[d][P];
    if (d == 2)
      for (int j = -1; j <= g.ny(); ++j)
        for (int i = -1; i <= g.nx(); ++i) {
          mixture[2][g.index(i, j, 0)] = 0.0;
          mixture[2][g.index(i, j, nz)] = 0.0;
        }
  };
  const auto divergence_component = [&](int d) {  // reads every component's mixture velocity
    divergence[d].assign(g.storage_size(), 0.0);
    stress_divergence(g, d, eta, extra, f.velocity, mixture, divergence[d]);
    g.fill_xy_halo(divergence[d]);
  };
  g.for_components(mixture_component);
  g.for_components(divergence_component);

  div_stress.assign(g.owned_cells(), Vec3{});
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const std::size_t P = g.index(i, j, k);
        double out[3];
        for (int d = 0; d < 3; ++d) {
          const std::size_t s = g.stride(d);
          const double h = g.h(d);
          // Face values below (P) and above (P + s): grad p - div tau.
          const double lo = (p[P] - p[P - s]) / h - divergence[d][P];
          const double hi = (p[P + s] - p[P]) / h - divergence[d][P + s];
          if (d == 2 && k == 0)
            out[d] = hi;
          else if (d == 2 && k == nz - 1)
            out[d] = lo;
          else
            out[d] = 0.5 * (lo + hi);
        }
        div_stress[g.packed_index(i, j, k)] = {out[0], out[1], out[2]};
      }
}

Vec3 fluid_rotation_at(const FluidSolver& fluid, const Vec3& x) {
  const FluidGrid& g = fluid.grid();
  // grad[e] = d u / d x_e (a Vec3 of the three components).
  Vec3 grad[3];
  for (int e = 0; e < 3; ++e) {
    const double h = 0.5 * g.h(e);
    double lo[3] = {x.x, x.y, x.z}, hi[3] = {x.x, x.y, x.z};
    lo[e] -= h;
    hi[e] += h;
    if (e == 2) {
      lo[2] = std::max(lo[2], 0.0);
      hi[2] = std::min(hi[2], g.length(2));
    }
    const double span = hi[e] - lo[e];
    grad[e] = (fluid.velocity_at({hi[0], hi[1], hi[2]}) - fluid.velocity_at({lo[0], lo[1], lo[2]})) / span;
  }
  // omega = (1/2) curl u: (dw/dy - dv/dz, du/dz - dw/dx, dv/dx - du/dy) / 2.
  return {0.5 * (grad[1].z - grad[2].y), 0.5 * (grad[2].x - grad[0].z), 0.5 * (grad[0].y - grad[1].x)};
}

}  // namespace slurry
