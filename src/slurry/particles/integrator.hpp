#pragma once
// Velocity Verlet with rotation, as LIGGGHTS/LAMMPS and Appendix A: half kick, drift, forces
// from the positions x_{n+1} and the half-step velocities v_{n+1/2}, half kick.
#include "slurry/core/parallel.hpp"
#include "slurry/domain/box.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

// v += dt/2 F/m, omega += dt/2 T/I.
inline void half_kick(ParticleSet& p, double dt) {
  const std::size_t n = p.size();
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

// x += dt v, then back into the primary box (Lees-Edwards crossings change v_x).
inline void drift(ParticleSet& p, const Box& box, double dt) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] += dt * p.vx[i];
    p.y[i] += dt * p.vy[i];
    p.z[i] += dt * p.vz[i];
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
