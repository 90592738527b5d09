#include "slurry/analysis/fit_apparent_particles.hpp"

#include <fmt/format.h>

#include <cmath>

#include "slurry/core/error.hpp"
#include "slurry/interactions/repulsion.hpp"

namespace slurry {

double equilibrium_separation(double rate_ratio, double debye_length, double delta, double alpha) {
  if (!(rate_ratio > 0))
    throw InputError("rate_ratio", fmt::format("{}", rate_ratio), "> 0 for Eq. (55)");
  return delta + alpha * debye_length * std::log(1.0 / rate_ratio);
}

double separation_alpha(double h_bar, double rate_ratio, double debye_length, double delta) {
  // A rate ratio of 1 recomputed from F0 (repulsion.rate_ratio = 1) comes back as 1 - 1e-16:
  // ln(1/x) ~ 1e-16 would give alpha ~ 1e15, so "below 1" means below 1 - 1e-6.
  if (!(rate_ratio > 0 && rate_ratio < kAlphaRateRatioBelow))
    throw InputError("rate_ratio", fmt::format("{}", rate_ratio),
                     "0 < gamma-dot/gamma-dot* < 1 - 1e-6 for Eq. (62) (ln(gamma-dot*/gamma-dot) must be > 0)");
  if (!(debye_length > 0))
    throw InputError("repulsion.debye_length", fmt::format("{}", debye_length), "> 0");
  return (h_bar - delta) / (debye_length * std::log(1.0 / rate_ratio));
}

const char* to_string(RateRegime r) {
  switch (r) {
    case RateRegime::Frictionless: return "frictionless";
    case RateRegime::Transitional: return "transitional";
    case RateRegime::Frictional: return "frictional";
  }
  return "?";
}

void validate(const JammingRegimes& r) {
  if (!(r.frictionless_below > 0 && r.frictional_above > r.frictionless_below))
    throw InputError("regimes", fmt::format("[{}, {}]", r.frictionless_below, r.frictional_above),
                     "0 < frictionless bound < frictional bound (rate ratios)");
  for (double p : {r.phi_j_frictionless, r.phi_j_frictional})
    if (!(p > 0 && p < 1)) throw InputError("phi_j", fmt::format("{}", p), "0 < phi_j < 1");
}

RateRegime rate_regime(double x, const JammingRegimes& r) {
  if (x <= r.frictionless_below) return RateRegime::Frictionless;
  if (x >= r.frictional_above) return RateRegime::Frictional;
  return RateRegime::Transitional;
}

double regime_jamming_fraction(double x, const JammingRegimes& r) {
  if (!(x > 0)) throw InputError("rate_ratio", fmt::format("{}", x), "> 0");
  switch (rate_regime(x, r)) {
    case RateRegime::Frictionless: return r.phi_j_frictionless;
    case RateRegime::Frictional: return r.phi_j_frictional;
    case RateRegime::Transitional: break;
  }
  // Sec. VI.B.3: "phi_j varies in proportion to ln(gamma*/gamma)" between the two values.
  const double s = std::log(x / r.frictionless_below) / std::log(r.frictional_above / r.frictionless_below);
  return r.phi_j_frictionless + s * (r.phi_j_frictional - r.phi_j_frictionless);
}

double apparent_jamming_fraction(double phi_j, double H, double a) {
  if (!(a > 0)) throw InputError("particles.radii", fmt::format("{}", a), "> 0");
  return phi_j * std::pow(1.0 + H / (2.0 * a), -3.0);
}

Eq57Lambda kd_exponent_eq57(double eta_r, double eta_r_err, double phi, double phi_j_star, double C) {
  if (!(C > 0)) throw InputError("C", fmt::format("{}", C), "> 0");
  if (!(eta_r > 0)) throw InputError("eta_r", fmt::format("{}", eta_r), "> 0");
  if (!(phi > 0 && phi < phi_j_star))
    throw InputError("phi", fmt::format("{} (phi_j* = {})", phi, phi_j_star),
                     "0 < phi < phi_j*: Eq. (57) is undefined for phi >= phi_j*");
  const double lnu = std::log(1.0 - phi / phi_j_star);  // < 0
  Eq57Lambda out;
  out.lambda = -std::log(eta_r / C) / lnu;
  out.lambda_error = (std::isfinite(eta_r_err) && eta_r_err > 0) ? eta_r_err / eta_r / -lnu : 0.0;
  return out;
}

double drag_force_scale(double viscosity, double a, double shear_rate, double phi) {
  // The force at which gamma-dot = gamma-dot*, i.e. Eq. (52) solved for F0 with rate ratio 1.
  return repulsive_force_for_rate_ratio(1.0, shear_rate, viscosity, a, phi);
}

double apparent_spring_constant(double drag_force, double debye_length) {
  if (!(debye_length > 0))
    throw InputError("repulsion.debye_length", fmt::format("{}", debye_length), "> 0");
  return drag_force / debye_length;
}

}  // namespace slurry
