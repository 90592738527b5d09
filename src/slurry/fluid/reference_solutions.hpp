#pragma once
// Analytical solutions the fluid solver is checked against (tests, `slurry validate`).
// Walls at z = 0 (fixed) and z = Lz (moving at U); the flows are uniform in x and y.
#include <cmath>
#include <numbers>

#include "slurry/fluid/mixture_viscosity.hpp"

namespace slurry {

// Plane Couette flow: u_x = U z / Lz, for any uniform eps if the solid phase moves with the
// fluid (no slip, so no drag), with the shear stress eta_BG U / Lz.
inline double couette_velocity(double z, double Lz, double U) { return U * z / Lz; }

// Plane Poiseuille flow driven by a body force density f (N/m^3) between fixed walls, eps = 1:
// u_x = f z (Lz - z) / (2 eta).
inline double poiseuille_velocity(double z, double Lz, double f, double eta) { return f * z * (Lz - z) / (2.0 * eta); }

// Drag coefficient per unit volume, n beta, of Di Felice's closure, Eqs. (20)-(23), in its
// low-Reynolds limit (C_D -> 4.8^2/Re, chi -> 3.7): beta = (4.8^2/4) pi eta a eps^(1-3.7)
// = 5.76 pi eta a eps^-2.7 per particle, n = phi / (4/3 pi a^3):
//     n beta = 4.32 phi eta eps^-2.7 / a^2.
// Stokes' drag (C_D = 24/Re), which Eq. (60) uses, gives 4.5 instead of 4.32 (factor 0.96).
inline double di_felice_low_re_drag_per_volume(double phi, double a, double eta) {
  const double eps = 1.0 - phi;
  const double beta = 0.25 * 4.8 * 4.8 * std::numbers::pi * eta * a * std::pow(eps, 1.0 - 3.7);
  return phi / (4.0 / 3.0 * std::numbers::pi * a * a * a) * beta;
}

// Brinkman length of shear flow through a motionless bed (Sec. VI.A.2): with <u>_p = 0 and
// uniform eps, Eq. (2) at steady state is eps (eta_BG - phi eta_e) u'' = n beta u, so
//     xi = sqrt( eps (eta_BG - phi eta_e) / (n beta) ).
inline double brinkman_length(double phi, double eta_e, double D, double F, double drag_per_volume) {
  const double eps = 1.0 - phi;
  return std::sqrt(eps * (batchelor_green_viscosity(phi, eta_e, D, F) - phi * eta_e) / drag_per_volume);
}

// Eq. (60) as printed: xi = [eta_e/(eta_BG - phi eta_e) 9 phi (1-phi)^-3.7 / (2 a^2)]^(-1/2),
// i.e. brinkman_length with Stokes' n beta = 4.5 phi eta eps^-2.7 / a^2.
inline double brinkman_length_eq60(double phi, double a, double eta_e, double D, double F) {
  const double inv_xi2 = eta_e / (batchelor_green_viscosity(phi, eta_e, D, F) - phi * eta_e) * 9.0 * phi *
                         std::pow(1.0 - phi, -3.7) / (2.0 * a * a);
  return 1.0 / std::sqrt(inv_xi2);
}

// Eq. (59): u_x / U = sinh(z/xi) / sinh(Lz/xi), written without overflow for Lz >> xi.
inline double brinkman_velocity(double z, double Lz, double U, double xi) {
  const double num = -std::expm1(-2.0 * z / xi), den = -std::expm1(-2.0 * Lz / xi);
  return U * std::exp((z - Lz) / xi) * num / den;
}

}  // namespace slurry
