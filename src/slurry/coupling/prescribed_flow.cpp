#include "slurry/core/parallel.hpp"
#include "slurry/coupling/prescribed_flow.hpp"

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
    // Independent of the slip: the same every coupling, recomputed only because the particles
    // are re-sorted and migrate between couplings.
    for (std::size_t i = 0; i < n; ++i) beta[i] = stokes_beta(p.radius[i], eta_);
    return;
  }
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 slip{velocity_x(p.z[i]) - p.vx[i], -p.vy[i], -p.vz[i]};
    beta[i] = di_felice_beta(p.radius[i], norm(slip), eps_, rho_, eta_);
  }
}

Vec3 PrescribedShearFlow::add_forces(ParticleSet& p, const std::vector<double>& beta) const {
  const std::size_t n = p.owned();
  const bool gravity = g_.x != 0 || g_.y != 0 || g_.z != 0;
  double dx = 0, dy = 0, dz = 0;
#pragma omp parallel for schedule(static) reduction(+ : dx, dy, dz) if (n >= kParallelThreshold)
  for (std::size_t i = 0; i < n; ++i) {
    const double b = beta[i];
    const double fx = b * (velocity_x(p.z[i]) - p.vx[i]), fy = -b * p.vy[i], fz = -b * p.vz[i];
    p.fx[i] += fx;
    p.fy[i] += fy;
    p.fz[i] += fz;
    dx += fx;
    dy += fy;
    dz += fz;
    if (gravity) {
      // (m - V rho_e) g = m (1 - rho_e/rho_p) g
      const double m_net = (1.0 / p.inv_mass[i]) * (1.0 - rho_ / rho_p_);
      p.fx[i] += m_net * g_.x;
      p.fy[i] += m_net * g_.y;
      p.fz[i] += m_net * g_.z;
    }
  }
  return {dx, dy, dz};
}

}  // namespace slurry
