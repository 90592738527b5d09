#pragma once
// fluid.model = "prescribed": the ideal simple shear u = gamma-dot (z - z0) e_x of the paper's
// comparison models (z0 = 0 between walls, so u = 0 at the fixed wall; Lz/2 for Lees-Edwards).
// Drag per Eq. (18), f = beta (u(z_r) - u_r), with Di Felice's beta (Eqs. 20-23) at the box's
// mean phi, or (fluid.drag = "stokes") Stokes' beta = 6 pi eta a of each particle. beta is frozen between couplings (every dt_CFD), as a CFD-DEM code holds the fluid
// fields between couplings; f is evaluated every DEM step from the half-step velocity.
#include <string>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

// The drag law of the prescribed flow (fluid.drag).
enum class DragLaw { DiFelice, Stokes };

// "di-felice" -> DiFelice, "stokes" -> Stokes (the values case_schema.cpp accepts).
DragLaw drag_law_from_name(const std::string& name);

class PrescribedShearFlow {
 public:
  PrescribedShearFlow() = default;
  PrescribedShearFlow(double shear_rate, double z0, double phi, double fluid_density, double viscosity, Vec3 gravity,
                      double particle_density, DragLaw drag = DragLaw::DiFelice)
      : shear_rate_(shear_rate), z0_(z0), eps_(1.0 - phi), rho_(fluid_density), eta_(viscosity), g_(gravity),
        rho_p_(particle_density), drag_(drag) {}

  double velocity_x(double z) const { return shear_rate_ * (z - z0_); }
  double shear_rate() const { return shear_rate_; }
  double void_fraction() const { return eps_; }
  DragLaw drag_law() const { return drag_; }

  // beta of every particle: Di Felice's from its current slip, or Stokes' (coupling steps).
  void update_drag_coefficients(const ParticleSet& p, std::vector<double>& beta) const;

  // Adds drag, weight and buoyancy (-V_p rho_e g: the hydrostatic part of -V_p div S*, Eq. 14).
  // Returns the total drag force on the particles (momentum taken from the imposed flow).
  Vec3 add_forces(ParticleSet& p, const std::vector<double>& beta) const;

  // The same for the particles [lo, hi) only, by one thread (Simulation::steps' team); beta
  // already has a value per particle.
  void update_drag_coefficients_rows(const ParticleSet& p, std::vector<double>& beta, std::size_t lo, std::size_t hi) const;
  void add_forces_rows(ParticleSet& p, const std::vector<double>& beta, std::size_t lo, std::size_t hi) const;

 private:
  // Particle i's drag (returned) added to its force, with its net weight where gravity is set.
  Vec3 add_force_on(ParticleSet& p, const std::vector<double>& beta, std::size_t i, bool gravity) const {
    const double b = beta[i];
    const double fx = b * (velocity_x(p.z[i]) - p.vx[i]), fy = -b * p.vy[i], fz = -b * p.vz[i];
    p.fx[i] += fx;
    p.fy[i] += fy;
    p.fz[i] += fz;
    if (gravity) {
      // (m - V rho_e) g = m (1 - rho_e/rho_p) g
      const double m_net = (1.0 / p.inv_mass[i]) * (1.0 - rho_ / rho_p_);
      p.fx[i] += m_net * g_.x;
      p.fy[i] += m_net * g_.y;
      p.fz[i] += m_net * g_.z;
    }
    return {fx, fy, fz};
  }
  double shear_rate_ = 0, z0_ = 0, eps_ = 1, rho_ = 1e3, eta_ = 1e-3;
  Vec3 g_{};
  double rho_p_ = 1e3;
  DragLaw drag_ = DragLaw::DiFelice;
};

}  // namespace slurry
