// Lubrication resistances: coefficients and per-pair constants. The evaluators are inline in
// lubrication.hpp; docs/physics_lubrication.md has the derivations and checks.
#include "slurry/interactions/lubrication.hpp"

#include <numbers>
#include <stdexcept>
#include <string>

namespace slurry {

namespace {

constexpr double pi = std::numbers::pi;

double evaluate(const ResistanceExpansion& e, double xi, LubricationExpansion expansion) {
  const double log_term = std::log(1.0 / xi);
  double value = e.inv_xi / xi + e.log * log_term;
  if (expansion == LubricationExpansion::with_xi_log) value += e.xi_log * xi * log_term;
  return value;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("lubrication: " + what);
}

}  // namespace

LubricationCoefficients lubrication_coefficients(double b) {
  // b = beta = lambda of Jeffrey & Onishi (1984) = a_s / a_r.
  const double b2 = b * b, b3 = b2 * b, b4 = b3 * b;
  const double p1 = 1.0 + b, p2 = p1 * p1, p3 = p2 * p1;
  LubricationCoefficients c;
  // X11A: J&O (3.17); Townsend (2018) eqs. (10)-(12).
  c.X11A = {2.0 * b2 / p3, b * (1.0 + 7.0 * b + b2) / (5.0 * p3),
            (1.0 + 18.0 * b - 29.0 * b2 + 18.0 * b3 + b4) / (42.0 * p3)};
  // Y11A: J&O (4.15)-(4.16.2).
  c.Y11A = {0.0, 4.0 * b * (2.0 + b + 2.0 * b2) / (15.0 * p3),
            2.0 * (16.0 - 45.0 * b + 58.0 * b2 - 45.0 * b3 + 16.0 * b4) / (375.0 * p3)};
  // Y11B: J&O (5.6).
  c.Y11B = {0.0, -b * (4.0 + b) / (5.0 * p2),
            -(32.0 - 33.0 * b + 83.0 * b2 + 43.0 * b3) / (250.0 * p2)};
  // Y21B (force on r per omega_s, by 4 pi eta a_r^2): J&O's index symmetry
  // Y^B_21(beta) = -Y^B_12(1/beta) in their (a_r + a_s) scaling, applied to Townsend's Y12B
  // = -(g2 L + g3 xi L) + const; renormalised: Y21B(beta) = beta^2 [g2(1/beta) L + g3(1/beta) xi L].
  // The log coefficient equals the one that makes the rigid rotation of the pair force-free.
  c.Y21B = {0.0, -b2 * (1.0 + 4.0 * b) / (5.0 * p2),
            -b * (43.0 + 83.0 * b - 33.0 * b2 + 32.0 * b3) / (250.0 * p2)};
  // Y11C: J&O (7.10.1)-(7.10.2).
  c.Y11C = {0.0, 2.0 * b / (5.0 * p1), (8.0 + 6.0 * b + 33.0 * b2) / (125.0 * p1)};
  // Y12C by 8 pi eta a_r^3: J&O (7.10) times (1+beta)^3/8 (J&O scale C12 by pi (a_r+a_s)^3),
  // with the xi-log term as corrected by Townsend (2018) eq. (30).
  c.Y12C = {0.0, b2 / (10.0 * p1), b * (43.0 - 24.0 * b + 43.0 * b2) / (500.0 * p1)};
  return c;
}

LubricationResistances lubrication_resistances(double beta, double xi,
                                               LubricationExpansion expansion) {
  const LubricationCoefficients c = lubrication_coefficients(beta);
  return {evaluate(c.X11A, xi, expansion), evaluate(c.Y11A, xi, expansion),
          evaluate(c.Y11B, xi, expansion), evaluate(c.Y21B, xi, expansion),
          evaluate(c.Y11C, xi, expansion), evaluate(c.Y12C, xi, expansion)};
}

LubricationResistances wall_lubrication_resistances(double xi_wall) {
  // beta -> infinity of the two-sphere forms with xi = 2 xi_wall/(1 + beta):
  // g1 (1+beta)/2 -> 1, g2 -> 1/5, Y11A -> 8/15, Y11B -> -1/5, Y11C -> 2/5. (The constant
  // g2 ln((1+beta)/2) that also appears diverges with beta; the exact O(1) term absorbs it.)
  const double log_term = std::log(1.0 / xi_wall);
  return {1.0 / xi_wall + log_term / 5.0, 8.0 / 15.0 * log_term, -log_term / 5.0, 0.0,
          2.0 / 5.0 * log_term, 0.0};
}

double reynolds_normal_coefficient(double a_r, double a_s, double eta, double h) {
  const double reduced = a_r * a_s / (a_r + a_s);
  return 6.0 * pi * eta * reduced * reduced / h;
}

double wall_reynolds_normal_coefficient(double a, double eta, double h) {
  return 6.0 * pi * eta * a * a / h;
}

double default_outer_cutoff(double a_r, double a_s) {
  return kDefaultOuterCutoffXi * 0.5 * (a_r + a_s);
}

double default_wall_outer_cutoff(double a) { return kDefaultOuterCutoffXi * a; }

LubricationPairConstants make_lubrication_pair_constants(double a_r, double a_s, double eta,
                                                         double inner_cutoff,
                                                         double outer_cutoff) {
  require(a_r > 0.0 && a_s > 0.0, "radii must be positive");
  require(eta > 0.0, "viscosity must be positive");
  require(inner_cutoff > 0.0, "inner cutoff (h_min) must be positive");
  require(outer_cutoff > inner_cutoff, "outer cutoff (h_max) must exceed the inner cutoff");
  require(outer_cutoff <= 0.5 * (a_r + a_s),
          "outer cutoff must not exceed the mean radius (xi <= 1 keeps ln(1/xi) >= 0)");
  const double beta = a_s / a_r;
  const LubricationCoefficients g = lubrication_coefficients(beta);
  const LubricationCoefficients g_s = lubrication_coefficients(1.0 / beta);
  const double A_r = 6.0 * pi * eta * a_r;
  const double B_r = 4.0 * pi * eta * a_r * a_r;
  const double C_r = 8.0 * pi * eta * a_r * a_r * a_r;
  const double C_s = 8.0 * pi * eta * a_s * a_s * a_s;
  LubricationPairConstants c;
  c.a_r = a_r;
  c.a_s = a_s;
  c.inner_cutoff = inner_cutoff;
  c.outer_cutoff = outer_cutoff;
  c.xi_per_gap = 2.0 / (a_r + a_s);
  // 6 pi eta a_r g1 / xi = 6 pi eta a_r g1 (a_r + a_s) / (2h): the Reynolds coefficient times h.
  c.normal_inv_h = reynolds_normal_coefficient(a_r, a_s, eta, 1.0);
  c.normal_log = A_r * g.X11A.log;
  c.tangential = A_r * g.Y11A.log;
  c.coupling_rr = B_r * g.Y11B.log;
  c.coupling_rs = B_r * g.Y21B.log;
  c.rotation_rr = C_r * g.Y11C.log;
  c.rotation_rs = C_r * g.Y12C.log;
  c.rotation_ss = C_s * g_s.Y11C.log;
  return c;
}

LubricationWallConstants make_lubrication_wall_constants(double a, double eta, double inner_cutoff,
                                                         double outer_cutoff) {
  require(a > 0.0, "radius must be positive");
  require(eta > 0.0, "viscosity must be positive");
  require(inner_cutoff > 0.0, "inner cutoff (h_min) must be positive");
  require(outer_cutoff > inner_cutoff, "outer cutoff (h_max) must exceed the inner cutoff");
  require(outer_cutoff <= a, "wall outer cutoff must not exceed the radius (xi = h/a <= 1)");
  LubricationWallConstants c;
  c.a = a;
  c.inner_cutoff = inner_cutoff;
  c.outer_cutoff = outer_cutoff;
  c.xi_per_gap = 1.0 / a;
  c.normal_inv_h = wall_reynolds_normal_coefficient(a, eta, 1.0);
  c.normal_log = 6.0 * pi * eta * a / 5.0;
  c.tangential = 6.0 * pi * eta * a * 8.0 / 15.0;
  c.coupling = -4.0 * pi * eta * a * a / 5.0;
  c.rotation = 8.0 * pi * eta * a * a * a * 2.0 / 5.0;
  return c;
}

}  // namespace slurry
