#pragma once
// Velocity Verlet with rotation, as LIGGGHTS/LAMMPS and Appendix A: half kick, drift, forces
// from the positions x_{n+1} and the half-step velocities v_{n+1/2}, half kick.
#include <algorithm>
#include <vector>

#include "slurry/core/parallel.hpp"
#include "slurry/domain/box.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

// v += dt/2 F/m, omega += dt/2 T/I.
inline void half_kick(ParticleSet& p, double dt) {
  const std::size_t n = p.owned();  // ghosts follow their owners
  const double h = 0.5 * dt;
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    const double im = p.inv_mass[i] * h, ii = p.inv_inertia[i] * h;
    p.vx[i] += im * p.fx[i];
    p.vy[i] += im * p.fy[i];
    p.vz[i] += im * p.fz[i];
    p.wx[i] += ii * p.tx[i];
    p.wy[i] += ii * p.ty[i];
    p.wz[i] += ii * p.tz[i];
  }
}

// The first half kick and the drift in one pass: v += dt/2 F/m, omega += dt/2 T/I, x += dt v.
// Positions are NOT wrapped here (wrap_into_box does it at neighbour rebuilds: a particle a
// fraction of the skin outside the box is still found by the minimum image). Returns the
// largest squared displacement since (x0, y0, z0), the positions at the last rebuild.
inline double kick_drift(ParticleSet& p, double dt, const std::vector<double>& x0, const std::vector<double>& y0,
                         const std::vector<double>& z0) {
  const std::size_t n = p.owned();  // ghosts follow their owners
  const double h = 0.5 * dt;
  double max2 = 0;
#pragma omp parallel for schedule(static) reduction(max : max2) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    const double im = p.inv_mass[i] * h, ii = p.inv_inertia[i] * h;
    p.vx[i] += im * p.fx[i];
    p.vy[i] += im * p.fy[i];
    p.vz[i] += im * p.fz[i];
    p.wx[i] += ii * p.tx[i];
    p.wy[i] += ii * p.ty[i];
    p.wz[i] += ii * p.tz[i];
    p.x[i] += dt * p.vx[i];
    p.y[i] += dt * p.vy[i];
    p.z[i] += dt * p.vz[i];
    const double dx = p.x[i] - x0[i], dy = p.y[i] - y0[i], dz = p.z[i] - z0[i];
    max2 = std::max(max2, dx * dx + dy * dy + dz * dz);
  }
  return max2;
}

// Back into the primary box (Lees-Edwards crossings also change v_x by -+ gamma-dot Lz).
inline void wrap_into_box(ParticleSet& p, const Box& box) {
  const std::size_t n = p.owned();  // ghosts follow their owners
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    double dvx;
    double x = p.x[i], y = p.y[i], z = p.z[i];
    box.wrap(x, y, z, dvx);
    p.x[i] = x;
    p.y[i] = y;
    p.z[i] = z;
    p.vx[i] += dvx;
  }
}

}  // namespace slurry
