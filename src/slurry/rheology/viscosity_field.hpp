#pragma once
// The suspension viscosity field of Eqs. (46)-(48), per CFD cell (the paper's volume of
// average): eta_m = |tau_m : gd_m| / |gd_m : gd_m|, with
//   <S>_m = <S>*_e + (pair stress: contact, repulsion, lubrication n<A>_p)   (Eq. 46, 17, 44-45)
//   tau_m its deviatoric part, gd_m = grad u_m + grad u_m^T of the suspension velocity
//   u_m = eps <u>_e + (1 - eps) <u>_p (volume-weighted, whose divergence vanishes),
//   |gd_m| = [(1/2) gd_m : gd_m]^(1/2)                                        (Eq. 48).
// The fluid part is the effective stress the solver uses, eta_BG(phi_cell) gd_e (Eqs. 40-42).
// Gradients: central differences between cell centres, periodic in x and y; in z the walls'
// velocities at z = 0 and z = Lz close the first and last layers (second order on the
// uneven stencil). docs/physics.md ("Viscosity field") maps this to the paper.
#include <span>
#include <vector>

#include "slurry/core/vec3.hpp"

namespace slurry {

struct ViscosityFieldInput {
  int nx = 1, ny = 1, nz = 1;
  Vec3 h{1, 1, 1};                         // cell sizes (m)
  std::span<const double> void_fraction;   // eps per cell, packed (i fastest, then j, then k)
  std::span<const Vec3> fluid_velocity;    // cell-centred <u>_e
  std::span<const Vec3> solid_velocity;    // Eq. (21) per cell (any value where eps = 1)
  std::span<const double> particle_stress; // 9 per cell (row-major, Pa), tension positive
  double eta_e = 1e-3, bg_D = 2.5, bg_F = 7.6;
  Vec3 bottom_wall_velocity{}, top_wall_velocity{};
};

struct ViscosityField {
  std::vector<double> eta;         // eta_m / eta_e per cell (NaN where gd_m = 0)
  std::vector<double> shear_rate;  // |gd_m| per cell, Eq. (48) (1/s)
  // The domain average of Eq. (47) over the cells (what the paper plots), and the ratio of the
  // domain sums sum|tau:gd| / sum gd:gd (a rate-weighted mean, which cells of vanishing local
  // shear rate cannot dominate).
  double mean_eta = 0, ratio_eta = 0;
  // Per z-layer (x-y means): Eq. (47), |gd_m|, d<u>_e,x/dz and du_m,x/dz, <u>_e,x, the solid
  // x-velocity (solid-volume weighted) and phi.
  std::vector<double> layer_eta, layer_shear_rate, layer_fluid_shear_rate, layer_suspension_shear_rate;
  std::vector<double> layer_fluid_ux, layer_solid_ux, layer_phi;
};

ViscosityField viscosity_field(const ViscosityFieldInput& in);

}  // namespace slurry
