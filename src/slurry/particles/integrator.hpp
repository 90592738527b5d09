#pragma once
// Velocity Verlet with rotation, as LIGGGHTS/LAMMPS and Appendix A: half kick, drift, forces
// from the positions x_{n+1} and the half-step velocities v_{n+1/2}, half kick.
#include <algorithm>
#include <array>
#include <limits>
#include <span>
#include <vector>

#include <omp.h>

#include "slurry/core/parallel.hpp"
#include "slurry/domain/box.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

// The loops below go through raw, non-aliasing pointers: through the vectors, each store to
// p.vx[i] could (for the compiler) change the other vectors' data pointers, which it then
// reloads every iteration; `omp simd` lets the compiler use packed instructions. Same arithmetic
// per particle, same results.
struct KickArrays {
  double* __restrict vx;
  double* __restrict vy;
  double* __restrict vz;
  double* __restrict wx;
  double* __restrict wy;
  double* __restrict wz;
  const double* __restrict fx;
  const double* __restrict fy;
  const double* __restrict fz;
  const double* __restrict tx;
  const double* __restrict ty;
  const double* __restrict tz;
  const double* __restrict inv_mass;
  const double* __restrict inv_inertia;
  explicit KickArrays(ParticleSet& p)
      : vx(p.vx.data()), vy(p.vy.data()), vz(p.vz.data()), wx(p.wx.data()), wy(p.wy.data()), wz(p.wz.data()),
        fx(p.fx.data()), fy(p.fy.data()), fz(p.fz.data()), tx(p.tx.data()), ty(p.ty.data()), tz(p.tz.data()),
        inv_mass(p.inv_mass.data()), inv_inertia(p.inv_inertia.data()) {}
};

// v += dt/2 F/m, omega += dt/2 T/I for the particles [lo, hi) (one thread's rows in
// Simulation::steps' team).
inline void half_kick_rows(ParticleSet& p, double dt, std::size_t lo, std::size_t hi) {
  const double h = 0.5 * dt;
  const KickArrays a(p);  // per thread: shared, the pointers would be reloaded from the team's frame
#pragma omp simd
  for (std::size_t i = lo; i < hi; ++i) {
    const double im = a.inv_mass[i] * h, ii = a.inv_inertia[i] * h;
    a.vx[i] += im * a.fx[i];
    a.vy[i] += im * a.fy[i];
    a.vz[i] += im * a.fz[i];
    a.wx[i] += ii * a.tx[i];
    a.wy[i] += ii * a.ty[i];
    a.wz[i] += ii * a.tz[i];
  }
}

// v += dt/2 F/m, omega += dt/2 T/I.
inline void half_kick(ParticleSet& p, double dt) {
  const std::size_t n = p.owned();  // ghosts follow their owners
#pragma omp parallel if (n >= kParallelThreshold)
  {
    const auto b = static_block(n, omp_get_thread_num(), omp_get_num_threads());
    half_kick_rows(p, dt, b[0], b[1]);
  }
}

// The first half kick and the drift in one pass: v += dt/2 F/m, omega += dt/2 T/I, x += dt v.
// Positions are NOT wrapped here (wrap_into_box does it at neighbour rebuilds: a particle a
// fraction of the skin outside the box is still found by the minimum image). Returns the
// largest squared displacement since (x0, y0, z0), the positions at the last rebuild, by the
// minimum image in x and y when their periods Lx, Ly are given (> 0): the resolved coupling wraps
// the centres between rebuilds (to bin them), and a particle wrapped across a periodic face has
// not moved. Without that, every wrap looked like a jump of a box length and forced a rebuild:
// in Table I's cell a centre crosses an x-face every few steps, and the list was rebuilt at
// almost every coupling (docs/performance.md, "Rebuilds").
// With `streaming` = (gamma-dot (t - t_build), u_x(z = 0) (t - t_build)) the displacement is taken
// relative to the imposed shear flow u = gamma-dot z + u_x(0) along x: x - x0 - (streaming[0] z0 +
// streaming[1]) (NeighborBuilder::needs_rebuild_streaming explains why that is enough); then
// `absolute2`, if given, receives the largest squared displacement without it (both tests are
// sufficient, so a list stays valid while either holds).
namespace integrator_detail {
// kFold: fold x/y into one period; kStreaming: also the displacement relative to the streaming.
// Compiled per case so that each loop carries only the work its run needs.
// The particles [lo, hi); max2, max2a: the largest squared displacements found, raised here.
// kPreKick: first the previous step's closing half kick (v += dt/2 F/m with the same forces),
// kept in registers: Simulation::run_steps fuses it into the next step's pass, the same two
// additions in the same order as half_kick then kick_drift, one pass over the arrays less.
template <bool kFold, bool kStreaming, bool kPreKick = false>
inline void kick_drift_rows(ParticleSet& p, double dt, std::span<const double> x0, std::span<const double> y0,
                            std::span<const double> z0, double Lx, double Ly, std::array<double, 2> streaming,
                            std::size_t lo, std::size_t hi, double& max2_io, double& max2a_io) {
  const double h = 0.5 * dt;
  const double hx = 0.5 * Lx, hy = 0.5 * Ly;
  const double sa = streaming[0], sb = streaming[1];
  double max2 = max2_io, max2a = max2a_io;
  {
    const KickArrays a(p);  // per thread (see half_kick_rows)
    // Not restrict: callers may pass the positions themselves as the reference (tests do).
    double* x = p.x.data();
    double* y = p.y.data();
    double* z = p.z.data();
    const double* rx = x0.data();
    const double* ry = y0.data();
    const double* rz = z0.data();
    // `simd`: iterations are independent (a caller passing x0 = p.x has only a dependence within
    // one iteration, kept in order), and the max reduction is exact in any order, so the loop
    // may use packed instructions without changing a bit of the result.
#pragma omp simd reduction(max : max2, max2a)
    for (std::size_t i = lo; i < hi; ++i) {
      const double im = a.inv_mass[i] * h, ii = a.inv_inertia[i] * h;
      double vx0 = a.vx[i], vy0 = a.vy[i], vz0 = a.vz[i];
      double wx0 = a.wx[i], wy0 = a.wy[i], wz0 = a.wz[i];
      if constexpr (kPreKick) {
        vx0 += im * a.fx[i];
        vy0 += im * a.fy[i];
        vz0 += im * a.fz[i];
        wx0 += ii * a.tx[i];
        wy0 += ii * a.ty[i];
        wz0 += ii * a.tz[i];
      }
      const double vx = vx0 + im * a.fx[i], vy = vy0 + im * a.fy[i], vz = vz0 + im * a.fz[i];
      a.vx[i] = vx;
      a.vy[i] = vy;
      a.vz[i] = vz;
      a.wx[i] = wx0 + ii * a.tx[i];
      a.wy[i] = wy0 + ii * a.ty[i];
      a.wz[i] = wz0 + ii * a.tz[i];
      x[i] += dt * vx;
      y[i] += dt * vy;
      z[i] += dt * vz;
      double dx = x[i] - rx[i], dy = y[i] - ry[i];
      const double dz = z[i] - rz[i];
      if constexpr (kFold) {  // branch-free, so the loop stays vectorised: one period where |d| > L/2
        const double wx = dx > hx ? Lx : 0.0, wx_ = dx < -hx ? Lx : 0.0;
        const double wy = dy > hy ? Ly : 0.0, wy_ = dy < -hy ? Ly : 0.0;
        dx = (dx - wx) + wx_;
        dy = (dy - wy) + wy_;
      }
      const double yz2 = dy * dy + dz * dz;
      max2a = std::max(max2a, dx * dx + yz2);
      if constexpr (kStreaming) {
        const double dxs = dx - (sa * rz[i] + sb);
        max2 = std::max(max2, dxs * dxs + yz2);
      }
    }
  }
  max2_io = max2;
  max2a_io = max2a;
}

}  // namespace integrator_detail

// kick_drift for the particles [lo, hi) only, by one thread (Simulation::run_steps' team): raises
// `moved2` (what kick_drift returns) and `absolute2` by this block's displacements. With
// `pre_kick`, half_kick(p, dt) of these particles first, in the same pass (kick_drift_rows). The
// periods Lx, Ly (> 0) fold the displacements as in kick_drift (the resolved coupling wraps).
inline void kick_drift_range(ParticleSet& p, double dt, std::span<const double> x0, std::span<const double> y0,
                             std::span<const double> z0, double Lx, double Ly, std::array<double, 2> streaming,
                             bool pre_kick, std::size_t lo, std::size_t hi, double& moved2, double& absolute2) {
  using integrator_detail::kick_drift_rows;
  const bool fold = Lx > 0 && Ly > 0, stream = streaming[0] != 0.0 || streaming[1] != 0.0;
  double m2 = 0, m2a = 0;
  const auto run = [&]<bool kFold, bool kStream, bool kPre>() {
    kick_drift_rows<kFold, kStream, kPre>(p, dt, x0, y0, z0, Lx, Ly, streaming, lo, hi, m2, m2a);
  };
  if (fold) {
    if (stream) pre_kick ? run.template operator()<true, true, true>() : run.template operator()<true, true, false>();
    else pre_kick ? run.template operator()<true, false, true>() : run.template operator()<true, false, false>();
  } else {
    if (stream) pre_kick ? run.template operator()<false, true, true>() : run.template operator()<false, true, false>();
    else pre_kick ? run.template operator()<false, false, true>() : run.template operator()<false, false, false>();
  }
  moved2 = std::max(moved2, stream ? m2 : m2a);
  absolute2 = std::max(absolute2, m2a);
}

inline double kick_drift(ParticleSet& p, double dt, std::span<const double> x0, std::span<const double> y0,
                         std::span<const double> z0, double Lx = 0, double Ly = 0,
                         std::array<double, 2> streaming = {0.0, 0.0}, double* absolute2 = nullptr) {
  const std::size_t n = p.owned();  // ghosts follow their owners
  double moved = 0, absolute = 0;   // maxima: exact in any order
#pragma omp parallel if (n >= kParallelThreshold) reduction(max : moved, absolute)
  {
    const auto b = static_block(n, omp_get_thread_num(), omp_get_num_threads());
    kick_drift_range(p, dt, x0, y0, z0, Lx, Ly, streaming, false, b[0], b[1], moved, absolute);
  }
  if (absolute2) *absolute2 = absolute;
  return moved;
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
