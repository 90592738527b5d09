#pragma once
// Spring and damping coefficients of the Hooke contact (Eqs. 32-34), generalised to unequal
// spheres and walls as LIGGGHTS' Hooke model does: effective radius R* = a_r a_s/(a_r+a_s) and
// effective mass m* = m_r m_s/(m_r+m_s) (R* = a, m* = m against a wall). For two equal spheres
// R* = a/2, m* = m/2 and Eq. (32) is recovered exactly.
#include <cmath>
#include <numbers>

namespace slurry {

// Eq. (34): Y* = Y / (2 (1 - nu^2)) for two bodies of the same material.
inline double effective_youngs_modulus(double youngs_modulus, double poisson_ratio) {
  return youngs_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio));
}

// Eq. (32) in LIGGGHTS' form: k_n = (16/15) sqrt(R*) Y* (15 m* v_ch^2 / (16 sqrt(R*) Y*))^(1/5).
inline double hooke_stiffness(double r_eff, double m_eff, double y_eff, double v_ch) {
  const double s = std::sqrt(r_eff);
  return 16.0 / 15.0 * s * y_eff * std::pow(15.0 * m_eff * v_ch * v_ch / (16.0 * s * y_eff), 0.2);
}

// Eq. (33) with the square root that the print lost (DESIGN.md §3):
// gamma_n = sqrt(4 m* k_n / (1 + (pi / ln e)^2)); zero damping for e = 1.
inline double hooke_damping(double m_eff, double k_n, double restitution) {
  if (restitution >= 1.0) return 0.0;
  const double r = std::numbers::pi / std::log(restitution);
  return std::sqrt(4.0 * m_eff * k_n / (1.0 + r * r));
}

// Damped oscillator of the normal contact: angular frequency and duration pi/omega.
inline double contact_frequency(double m_eff, double k_n, double gamma_n) {
  const double psi = gamma_n / (2.0 * m_eff);
  return std::sqrt(k_n / m_eff - psi * psi);
}

inline double effective(double a, double b) { return a * b / (a + b); }

// Critical time steps of Appendix A. Eq. (A8): Belytschko, sqrt(m/k). Eq. (A19): velocity
// Verlet with a velocity-proportional damper c (from the half-step velocity), exact for the
// pair's relative motion when m is its effective mass m*.
inline double critical_time_step_A8(double m_eff, double k_n) { return std::sqrt(m_eff / k_n); }
inline double critical_time_step_A19(double m_eff, double k_n, double damping) {
  // (sqrt(c^2 + 4 m k) - c) / k, written without cancellation for c >> sqrt(m k).
  return 4.0 * m_eff / (std::sqrt(damping * damping + 4.0 * m_eff * k_n) + damping);
}

}  // namespace slurry
