#pragma once
// The coupling's kernels at several particles or cells per register, at the register width the
// run's pair kernel uses (packed_pair_lanes(): SLURRY_SIMD); the same operations lane by lane as
// their scalar forms, so every width gives the same bits:
// - the fluid velocity at the particle centres, u_e(x_r) (Eq. 18; FluidSolver::velocity_at),
//   once per fluid step at every particle (FluidParticleCoupling::sample_fluid);
// - Di Felice's beta_c(a) per cell (Eqs. 20-23; di_felice_beta), tabulated at every coupling.
#include <cstddef>

#include "slurry/fluid/fluid_solver.hpp"

namespace slurry {

// ux[r], uy[r], uz[r] = u_e at (x[r], y[r], z[r]) for r in [lo, hi). lanes: 1 (scalar, velocity_at
// compiled as the packed widths are: no fused multiply-adds), 2, 4 or 8; 0 = packed_pair_lanes().
void sample_fluid_velocity(const FluidSolver& fluid, const double* x, const double* y, const double* z,
                           std::size_t lo, std::size_t hi, double* ux, double* uy, double* uz, int lanes = 0);

// out[c] = di_felice_beta(a, slip[c], eps[c], rho, eta) for every c in [0, n) with holds[c]; the
// other entries are left as they are. lanes as above.
void di_felice_table(double a, const double* slip, const double* eps, const char* holds, std::size_t n, double rho,
                     double eta, double* out, int lanes = 0);

}  // namespace slurry
