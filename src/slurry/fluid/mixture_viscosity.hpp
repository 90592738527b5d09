#pragma once
// Mixture viscosity of the fluid effective stress <S>*_e, Eqs. (40)-(42):
//   eta_m = eta_BG = eta_e (1 + D phi + F phi^2),  D = 2.5 (Einstein), F = 7.6 (Batchelor-Green).
namespace slurry {

inline double batchelor_green_viscosity(double phi, double eta_e, double D, double F) {
  return eta_e * (1.0 + D * phi + F * phi * phi);
}

}  // namespace slurry
