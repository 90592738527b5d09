#pragma once
// Drag coefficients beta (kg/s) of one particle, f = beta (u_e - u_p) (Eq. 18).
//
// Di Felice's drag coefficient, Eqs. (20)-(23), written so that it is finite at zero slip.
// beta = (pi a^2) (1/2) rho |w| C_D(Re) eps^(2-chi), Re = eps rho |w| 2a / eta,
// C_D = (0.63 + 4.8/sqrt(Re))^2, chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2).
// Expanding |w| C_D = 0.63^2 |w| + 2(0.63)(4.8) |w|/sqrt(Re) + 4.8^2 |w|/Re removes the 1/Re:
// at |w| -> 0, beta -> 5.76 pi eta a eps^(1-3.7) (0.96 of Stokes' 6 pi eta a, times eps^-2.7).
#include <cmath>

#include "slurry/core/fast_math.hpp"

namespace slurry {

// The logarithms and exponentials are core/fast_math's (under 1 ulp of libm's; pow(eps, y) as
// exp(y ln eps), log10 as ln / ln 10): the same operations run lane by lane in
// di_felice_beta_lanes (coupling/coupling_lanes.inc), which tabulates beta per cell at every
// coupling, so both give the same bits.
inline constexpr double kInvLn10 = 0.43429448190325182765;  // 1 / ln 10

inline double di_felice_chi(double reynolds) {
  if (!(reynolds > 0)) return 3.7;  // log10(Re) -> -inf: the exponential vanishes
  const double t = 1.5 - fast_math::log(reynolds) * kInvLn10;
  return 3.7 - 0.65 * fast_math::exp(-0.5 * t * t);
}

// Drag coefficient beta (kg/s) of one particle of radius a, slip speed |u_e - u_p| = slip,
// fluid volume fraction eps.
inline double di_felice_beta(double a, double slip, double eps, double fluid_density, double viscosity) {
  const double reynolds = eps * fluid_density * slip * 2.0 * a / viscosity;
  const double w_over_re = viscosity / (eps * fluid_density * 2.0 * a);   // |w| / Re
  const double w_over_sqrt_re = std::sqrt(slip * w_over_re);              // |w| / sqrt(Re)
  const double w_cd = 0.63 * 0.63 * slip + 2.0 * 0.63 * 4.8 * w_over_sqrt_re + 4.8 * 4.8 * w_over_re;
  const double eps_power = fast_math::exp((2.0 - di_felice_chi(reynolds)) * fast_math::log(eps));  // eps^(2-chi)
  return M_PI * a * a * 0.5 * fluid_density * w_cd * eps_power;
}

// Stokes' drag of an isolated sphere, beta = 6 pi eta a: no void-fraction factor, no inertia
// (fluid.drag = "stokes", a prescribed-flow option for comparisons with codes whose drag is this
// law, e.g. LAMMPS' fix langevin at zero temperature; Di Felice's beta tends to 0.96 of it times
// eps^-2.7 at zero slip: 8.3x it at phi = 0.55).
inline double stokes_beta(double a, double viscosity) { return 6.0 * M_PI * viscosity * a; }

}  // namespace slurry
