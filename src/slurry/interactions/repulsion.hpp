#pragma once
// Electrostatic double-layer repulsion, Eq. (35), with the asperity plateau:
// |F| = F0 exp(-(h - delta_rs)/lambda_D) for h > delta_rs, F0 for h <= delta_rs, cut where the
// neglected force falls below tolerance*F0, i.e. at h_cut = delta_rs + lambda_D ln(1/tolerance).
// (DESIGN.md §3: the length in the exponent is the Debye length lambda_D = kappa^-1.)
#include <cmath>

#include "slurry/core/fast_math.hpp"

namespace slurry {

struct RepulsionParameters {
  double F0 = 0;            // force at contact (N)
  double debye_length = 1;  // lambda_D (m)
  double delta = 0;         // the pair's asperity sum delta_rs (m)
  double h_cut = 0;         // beyond this gap the force is zero
  double inv_debye_length = 1;  // 1 / lambda_D (the pair loop multiplies)

  static RepulsionParameters make(double F0, double debye_length, double delta_rs, double tolerance) {
    return {F0, debye_length, delta_rs, delta_rs + debye_length * std::log(1.0 / tolerance), 1.0 / debye_length};
  }
};

// Magnitude of the repulsive force at surface gap h (positive: pushes the pair apart).
inline double repulsive_force(const RepulsionParameters& p, double h) {
  if (h >= p.h_cut) return 0.0;
  if (h <= p.delta) return p.F0;
  // The inline table-driven exp (core/fast_math.hpp): no call, so the pair loop keeps its
  // registers (docs/performance.md, issue 7, perf2).
  return p.F0 * fast_math::exp((p.delta - h) * p.inv_debye_length);
}

// Eq. (52): gamma-dot* = F0 / (6 pi eta a^2 eps^-3.70), eps = 1 - phi.
inline double repulsive_rate_scale(double F0, double viscosity, double a, double phi) {
  return F0 / (6.0 * M_PI * viscosity * a * a * std::pow(1.0 - phi, -3.70));
}
inline double repulsive_force_for_rate_ratio(double rate_ratio, double shear_rate, double viscosity, double a,
                                             double phi) {
  return shear_rate / rate_ratio * 6.0 * M_PI * viscosity * a * a * std::pow(1.0 - phi, -3.70);
}

}  // namespace slurry
