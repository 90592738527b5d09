#pragma once
// The paper's minimal model of repulsive suspensions (Sec. V.C-D, Sec. VI.B): the equilibrium
// separation H (Eqs. 55, 62), the regime-wise jamming fraction phi_j of the apparent particles
// (Sec. VI.B.3), the jamming fraction phi_j* of the real particles (Eq. 56), the exponent lambda
// of the modified KD law (Eq. 57) and the apparent spring constant k_R (Eq. 66).
// x denotes the rate ratio gamma-dot/gamma-dot* (Eq. 52: slurry/interactions/repulsion.hpp).
// Lengths in m, forces in N. The Debye length lambda_D is the kappa^-1 of the paper.
namespace slurry {

// Eq. (55) taken as an equality, or Eq. (62) with alpha: (H - delta) kappa = alpha ln(1/x), i.e.
// H = delta + alpha lambda_D ln(gamma-dot*/gamma-dot). For x > 1 this falls below delta (the model
// has no separation beyond contact there); callers decide whether to clamp at delta.
double equilibrium_separation(double rate_ratio, double debye_length, double delta, double alpha = 1.0);

// Eq. (62) solved for alpha with H = the measured h-bar of Eq. (61):
// alpha = (h_bar - delta) / (lambda_D ln(1/x)). Throws InputError unless 0 < x < 1 (ln(1/x) > 0).
inline constexpr double kAlphaRateRatioBelow = 1 - 1e-6;  // Eq. (62) needs ln(1/x) > 0: x below this
double separation_alpha(double h_bar, double rate_ratio, double debye_length, double delta);

// The three regimes of Sec. VI.B.1 and the phi_j the paper assigns in each (Sec. VI.B.3): the
// frictionless value below `frictionless_below`, the frictional value above `frictional_above`,
// and in between linear in ln(gamma-dot*/gamma-dot) from one to the other.
enum class RateRegime { Frictionless, Transitional, Frictional };
const char* to_string(RateRegime r);

struct JammingRegimes {
  double phi_j_frictionless = 0.66;  // Fig. 4, mu = 0
  double phi_j_frictional = 0.61;    // Fig. 4, mu = 1
  double frictionless_below = 0.3;   // Sec. VI.C: "frictionless for x <~ 0.3"
  double frictional_above = 10.0;    // not stated in the text (Fig. 5 marks it); our default
};
void validate(const JammingRegimes& r);  // InputError unless 0 < below < above, 0 < phi_j values < 1
RateRegime rate_regime(double rate_ratio, const JammingRegimes& r);
double regime_jamming_fraction(double rate_ratio, const JammingRegimes& r);

// Eq. (56): phi_j* = phi_j (1 + H/(2a))^-3, a the (geometric-mean) particle radius.
double apparent_jamming_fraction(double phi_j, double H, double a);

// Eq. (57) solved for lambda from one measured viscosity: lambda = ln(eta_r/C) / -ln(1 - phi/phi_j*).
// Throws InputError unless 0 < phi < phi_j*, eta_r > 0, C > 0. lambda_error propagates eta_r_err.
struct Eq57Lambda {
  double lambda = 0, lambda_error = 0;
};
Eq57Lambda kd_exponent_eq57(double eta_r, double eta_r_err, double phi, double phi_j_star, double C = 1.0);

// F_d of Eq. (63): the drag force scale 6 pi eta_e a^2 gamma-dot eps^-3.70 (eps = 1 - phi), the
// left side of Eq. (54); F_d = F0 x.
double drag_force_scale(double viscosity, double a, double shear_rate, double phi);

// Eq. (66): k_R = kappa F_d = F_d / lambda_D.
double apparent_spring_constant(double drag_force, double debye_length);

}  // namespace slurry
