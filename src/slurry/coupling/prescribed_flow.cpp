#include "slurry/core/parallel.hpp"
#include "slurry/coupling/prescribed_flow.hpp"

#include <omp.h>

#include <cmath>

#include "slurry/core/error.hpp"
#include "slurry/coupling/drag.hpp"

namespace slurry {

DragLaw drag_law_from_name(const std::string& name) {
  if (name == "di-felice") return DragLaw::DiFelice;
  if (name == "stokes") return DragLaw::Stokes;
  throw InputError("fluid.drag", "\"" + name + "\"", "expected one of \"di-felice\", \"stokes\"");
}

void PrescribedShearFlow::update_drag_coefficients(const ParticleSet& p, std::vector<double>& beta) const {
  const std::size_t n = p.owned();
  beta.resize(n);
  if (drag_ == DragLaw::Stokes) {
    update_drag_coefficients_rows(p, beta, 0, n);
    return;
  }
#pragma omp parallel if (n >= kParallelThreshold)
  {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    update_drag_coefficients_rows(p, beta, n * t / team, n * (t + 1) / team);
  }
}

void PrescribedShearFlow::update_drag_coefficients_rows(const ParticleSet& p, std::vector<double>& beta, std::size_t lo,
                                                        std::size_t hi) const {
  if (drag_ == DragLaw::Stokes) {
    // Independent of the slip: the same every coupling, recomputed only because the particles
    // are re-sorted and migrate between couplings.
    for (std::size_t i = lo; i < hi; ++i) beta[i] = stokes_beta(p.radius[i], eta_);
    return;
  }
  for (std::size_t i = lo; i < hi; ++i) {
    const Vec3 slip{velocity_x(p.z[i]) - p.vx[i], -p.vy[i], -p.vz[i]};
    beta[i] = di_felice_beta(p.radius[i], norm(slip), eps_, rho_, eta_);
  }
}

Vec3 PrescribedShearFlow::add_forces(ParticleSet& p, const std::vector<double>& beta) const {
  const std::size_t n = p.owned();
  const bool gravity = g_.x != 0 || g_.y != 0 || g_.z != 0;
  const std::array<double, 3> t = ordered_totals<3>(n, [&](std::size_t i, double* acc) {  // the same bits every run
    const Vec3 f = add_force_on(p, beta, i, gravity);
    acc[0] += f.x;
    acc[1] += f.y;
    acc[2] += f.z;
  });
  return {t[0], t[1], t[2]};
}

void PrescribedShearFlow::add_forces_rows(ParticleSet& p, const std::vector<double>& beta, std::size_t lo,
                                          std::size_t hi) const {
  const bool gravity = g_.x != 0 || g_.y != 0 || g_.z != 0;
  if (gravity) {
    for (std::size_t i = lo; i < hi; ++i) add_force_on(p, beta, i, true);
    return;
  }
  // add_force_on without gravity, through non-aliasing pointers so that the loop vectorises: the
  // same expressions (velocity_x, b (u - v_x), -b v_y, -b v_z), the same bits.
  const double* __restrict b = beta.data();
  const double* __restrict z = p.z.data();
  const double* __restrict vx = p.vx.data();
  const double* __restrict vy = p.vy.data();
  const double* __restrict vz = p.vz.data();
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  const double rate = shear_rate_, z0 = z0_;
#pragma omp simd
  for (std::size_t i = lo; i < hi; ++i) {
    fx[i] += b[i] * (rate * (z[i] - z0) - vx[i]);
    fy[i] += -b[i] * vy[i];
    fz[i] += -b[i] * vz[i];
  }
}

}  // namespace slurry
