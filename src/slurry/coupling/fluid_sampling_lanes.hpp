#pragma once
// The fluid velocity at the particle centres, u_e(x_r) (Eq. 18's fluid velocity; FluidSolver::
// velocity_at), at several particles per register: once per fluid step at every particle
// (FluidParticleCoupling::sample_fluid), the coupling's largest per-particle cost after the
// binning. The same operations lane by lane as velocity_at, at the register width the run's
// pair kernel uses (packed_pair_lanes(): SLURRY_SIMD), so every width gives the same bits.
#include <cstddef>

#include "slurry/fluid/fluid_solver.hpp"

namespace slurry {

// ux[r], uy[r], uz[r] = u_e at (x[r], y[r], z[r]) for r in [lo, hi). lanes: 1 (scalar, velocity_at
// compiled as the packed widths are: no fused multiply-adds), 2, 4 or 8; 0 = packed_pair_lanes().
void sample_fluid_velocity(const FluidSolver& fluid, const double* x, const double* y, const double* z,
                           std::size_t lo, std::size_t hi, double* ux, double* uy, double* uz, int lanes = 0);

}  // namespace slurry
