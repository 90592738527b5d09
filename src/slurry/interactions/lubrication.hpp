#pragma once
// Pairwise lubrication between unequal spheres, and between a sphere and a plane wall:
// the paper's Eqs. (15)-(16) (Jeffrey & Onishi 1984; Jeffrey 1992; Townsend 2018; adapted for
// DEM by Cheal & Ness 2018). See docs/physics_lubrication.md for the forms, their sources,
// the checks against exact tables and the cutoff behaviour.
//
// Conventions (shared/reference/lubrication.md):
//   k     unit vector from the centre of r to the centre of s (for a wall: from the sphere
//         centre toward the wall, i.e. minus the wall's outward normal into the fluid)
//   h     surface-to-surface gap; beta = a_s/a_r; xi = 2h/(a_r + a_s); L = ln(1/xi)
//   Normalisations by the radius of the sphere the force acts on:
//     A-type 6 pi eta a_r, B-type 4 pi eta a_r^2, C-type 8 pi eta a_r^3.
//
// Force and torque on r (hydrodynamic, velocities relative to the undisturbed flow):
//   F_r = -6 pi eta a_r [X11A kk + Y11A (I - kk)].(u_r - u_s)
//         + 4 pi eta a_r^2 [Y11B (omega_r x k) + Y21B (omega_s x k)]
//   T_r = -4 pi eta a_r^2 Y11B (u_r - u_s) x k - 8 pi eta a_r^3 (I - kk).[Y11C omega_r + Y12C omega_s]
// and on s the same with r <-> s (beta -> 1/beta, k -> -k, normalised by a_s); F_s = -F_r.
// The paper writes Eq. (15)-(16) with dimensional coefficients whose B-type ones carry the
// opposite sign (Y^B_paper = -4 pi a_r^2 Y^B here); the physics is the same.
#include <algorithm>
#include <cmath>

#include "slurry/core/fast_math.hpp"
#include "slurry/core/vec3.hpp"

namespace slurry {

// Dimensionless scalar resistances (normalised as above; Y21B is the coefficient of omega_s in
// F_r, normalised by 4 pi eta a_r^2; Y12C the coefficient of omega_s in T_r, by 8 pi eta a_r^3).
struct LubricationResistances {
  double X11A, Y11A, Y11B, Y21B, Y11C, Y12C;
};

// One scalar as R(xi) = inv_xi / xi + log * ln(1/xi) + xi_log * xi ln(1/xi).
struct ResistanceExpansion {
  double inv_xi = 0.0, log = 0.0, xi_log = 0.0;
};

// The expansion coefficients of all six scalars for size ratio beta = a_s/a_r.
// inv_xi and log: Jeffrey & Onishi (1984) singular terms (the reference's g1, g2, ...), with
// Y21B and Y12C renormalised to a_r (Townsend 2018). xi_log: the O(xi ln 1/xi) terms of
// Jeffrey & Onishi as corrected by Townsend (2018); Y21B's from Townsend's Y12B by the
// Jeffrey-Onishi index symmetry Y^B_21(beta) = -Y^B_12(1/beta).
struct LubricationCoefficients {
  ResistanceExpansion X11A, Y11A, Y11B, Y21B, Y11C, Y12C;
};
LubricationCoefficients lubrication_coefficients(double beta);

// Which terms of the near-contact expansion to keep.
//   leading_and_log: 1/xi and ln(1/xi) only. This is the paper's closure (Cheal & Ness 2018),
//     and the one used by the pair evaluator: its tangential resistance matrix is positive
//     semi-definite for xi <= 1 (it only dissipates), with the rigid rotation of the pair as
//     its null mode.
//   with_xi_log: adds the O(xi ln 1/xi) terms. Closer to the exact functions (gap-to-gap
//     differences to ~1e-7 instead of ~1e-3), but without the O(1) constants the tangential
//     matrix is then slightly indefinite, so it is offered for comparisons only.
enum class LubricationExpansion { leading_and_log, with_xi_log };

// The scalars at size ratio beta and dimensionless gap xi = 2h/(a_r + a_s) (xi > 0).
LubricationResistances lubrication_resistances(
    double beta, double xi, LubricationExpansion expansion = LubricationExpansion::leading_and_log);

// Sphere-plane limit (beta -> infinity with the gap scaled by the sphere: xi_wall = h/a):
//   X11A = 1/xi + (1/5) L, Y11A = (8/15) L, Y11B = -(1/5) L, Y11C = (2/5) L (L = ln(1/xi_wall));
// Y21B and Y12C are zero (a wall does not rotate). Cox & Brenner (1967), Goldman, Cox &
// Brenner (1967) log coefficients; see docs/physics_lubrication.md.
LubricationResistances wall_lubrication_resistances(double xi_wall);

// The leading (Reynolds) normal coefficient c(h) = 6 pi eta (a_r a_s/(a_r + a_s))^2 / h, force
// per unit approach velocity; the damping of Eq. (A9) (`slurry check`'s time-step criterion)
// with h = the pair's inner cutoff. For a sphere and a wall: 6 pi eta a^2 / h.
double reynolds_normal_coefficient(double a_r, double a_s, double eta, double h);
double wall_reynolds_normal_coefficient(double a, double eta, double h);

// The outer cutoff when the case does not set one: h_max = 0.05 of the pair's mean radius
// (xi_max = 0.05), as in Ness-group DEM; for a wall, 0.05 a.
inline constexpr double kDefaultOuterCutoffXi = 0.05;
double default_outer_cutoff(double a_r, double a_s);
double default_wall_outer_cutoff(double a);

// Per-species-pair constants, built once (dimensional: N s/m, N s, N m s). The evaluator then
// needs one log and one division per pair. Force/torque coefficients at gap h (regularised,
// hr = max(h, h_min)), with L = ln((a_r + a_s) / (2 hr)):
//   XA = normal_inv_h / hr + normal_log L       (= 6 pi eta a_r X11A)
//   YA = tangential L                           (= 6 pi eta a_r Y11A)
//   B11 = coupling_rr L, B21 = coupling_rs L    (= 4 pi eta a_r^2 Y11B, 4 pi eta a_r^2 Y21B)
//   C11 = rotation_rr L, C12 = rotation_rs L,   (= 8 pi eta a_r^3 Y11C, 8 pi eta a_r^3 Y12C)
//   C22 = rotation_ss L                         (= 8 pi eta a_s^3 Y11C(1/beta))
// All are zero for h >= h_max.
struct LubricationPairConstants {
  double a_r = 0.0, a_s = 0.0;
  double inner_cutoff = 0.0;   // h_min: resistances evaluated at max(h, h_min)
  double outer_cutoff = 0.0;   // h_max: no lubrication for h >= h_max
  double xi_per_gap = 0.0;     // 2 / (a_r + a_s)
  double normal_inv_h = 0.0;   // 6 pi eta (a_r a_s/(a_r+a_s))^2   [N s]
  double normal_log = 0.0;     // 6 pi eta a_r g2                  [N s/m]
  double tangential = 0.0;     // 6 pi eta a_r (Y11A log coefficient)
  double coupling_rr = 0.0;    // 4 pi eta a_r^2 (Y11B log coefficient)   [N s]
  double coupling_rs = 0.0;    // 4 pi eta a_r^2 (Y21B log coefficient)
  double rotation_rr = 0.0;    // 8 pi eta a_r^3 (Y11C log coefficient)   [N m s]
  double rotation_rs = 0.0;    // 8 pi eta a_r^3 (Y12C log coefficient) (= s's coefficient of omega_r)
  double rotation_ss = 0.0;    // 8 pi eta a_s^3 (Y11C(1/beta) log coefficient)
};

// Throws std::invalid_argument unless a_r, a_s, eta > 0 and 0 < h_min < h_max <= (a_r + a_s)/2
// (xi_max <= 1 keeps ln(1/xi) >= 0, so every resistance is dissipative).
LubricationPairConstants make_lubrication_pair_constants(double a_r, double a_s, double eta,
                                                         double inner_cutoff, double outer_cutoff);

struct LubricationPairForces {
  Vec3 force_r, force_s, torque_r, torque_s;
};

// The pair evaluator, Eqs. (15)-(16). k: unit vector r -> s; h: surface gap (may be negative
// for overlapping asperities: the regularisation covers it); du = u_r - u_s relative to the
// undisturbed flow; omega_r, omega_s relative to the fluid rotation rate. No allocation; the
// only data-dependent choices (regularisation, outer cutoff) compile to selects.
//
// The projections are expanded so that the pair costs two cross products and three dot
// products (this runs once per lubricated pair per step, the pair loop's largest cost). The
// log is fast_math::log, which the packed pass evaluates two or four lanes at a time with the
// same operations (log_lanes): the one loop and the packed pass give the same bits.
//   F_r = -XA du_n k - YA (du - du_n k) + B11 omega_r x k + B21 omega_s x k
//       = (YA - XA) du_n k - YA du + (B11 omega_r + B21 omega_s) x k
//   T_r = -B11 du x k - C11 (I - kk).omega_r - C12 (I - kk).omega_s
//       = -B11 du x k - (C11 omega_r + C12 omega_s) + (C11 omega_r.k + C12 omega_s.k) k
//   T_s = -B21 du x k - (C22 omega_s + C12 omega_r) + (C22 omega_s.k + C12 omega_r.k) k
// kWithinCutoff: the caller has tested h < c.outer_cutoff (the pair loop does), so the cut-off
// factor is 1 and is left out (x * 1 = x: the same results).
template <bool kWithinCutoff = false>
inline LubricationPairForces lubrication_pair(const LubricationPairConstants& c, const Vec3& k,
                                              double h, const Vec3& du, const Vec3& omega_r,
                                              const Vec3& omega_s) {
  const double hr = std::max(h, c.inner_cutoff);
  const double on = kWithinCutoff || h < c.outer_cutoff ? 1.0 : 0.0;
  const double log_term = -fast_math::log(hr * c.xi_per_gap) * on;  // ln(1/xi), zero beyond h_max
  const double XA = c.normal_inv_h * on / hr + c.normal_log * log_term;
  const double YA = c.tangential * log_term;
  const double B11 = c.coupling_rr * log_term;
  const double B21 = c.coupling_rs * log_term;
  const double C11 = c.rotation_rr * log_term;
  const double C12 = c.rotation_rs * log_term;
  const double C22 = c.rotation_ss * log_term;

  const double du_n = dot(du, k), wr_n = dot(omega_r, k), ws_n = dot(omega_s, k);
  const Vec3 du_x_k = cross(du, k);
  const Vec3 spin_x_k = cross(B11 * omega_r + B21 * omega_s, k);

  LubricationPairForces out;
  out.force_r = ((YA - XA) * du_n) * k - YA * du + spin_x_k;
  out.force_s = -out.force_r;
  out.torque_r = (C11 * wr_n + C12 * ws_n) * k - B11 * du_x_k - (C11 * omega_r + C12 * omega_s);
  out.torque_s = (C22 * ws_n + C12 * wr_n) * k - B21 * du_x_k - (C22 * omega_s + C12 * omega_r);
  return out;
}

// Sphere-wall constants (the beta -> infinity limit, xi = h/a). Coefficients as in the pair
// constants with a_r = a; no omega_s terms.
struct LubricationWallConstants {
  double a = 0.0;
  double inner_cutoff = 0.0, outer_cutoff = 0.0;
  double xi_per_gap = 0.0;     // 1 / a
  double normal_inv_h = 0.0;   // 6 pi eta a^2
  double normal_log = 0.0;     // 6 pi eta a (1/5)
  double tangential = 0.0;     // 6 pi eta a (8/15)
  double coupling = 0.0;       // 4 pi eta a^2 (-1/5)
  double rotation = 0.0;       // 8 pi eta a^3 (2/5)
};

// Throws std::invalid_argument unless a, eta > 0 and 0 < h_min < h_max <= a.
LubricationWallConstants make_lubrication_wall_constants(double a, double eta, double inner_cutoff,
                                                         double outer_cutoff);

struct LubricationWallForces {
  Vec3 force, torque;
};

// Sphere next to a plane wall. k: unit vector from the sphere centre toward the wall;
// h: gap; du = u_sphere - U_wall (the undisturbed flow at a no-slip wall is the wall's
// velocity); omega: the sphere's angular velocity in the wall's frame (the wall does not
// rotate; the fluid's rotation rate is not subtracted here).
inline LubricationWallForces lubrication_wall(const LubricationWallConstants& c, const Vec3& k,
                                              double h, const Vec3& du, const Vec3& omega) {
  const double hr = std::max(h, c.inner_cutoff);
  const double on = h < c.outer_cutoff ? 1.0 : 0.0;
  const double log_term = -std::log(hr * c.xi_per_gap) * on;
  const double XA = c.normal_inv_h * on / hr + c.normal_log * log_term;
  const double YA = c.tangential * log_term;
  const double B = c.coupling * log_term;
  const double C = c.rotation * log_term;

  const double du_n = dot(du, k);
  const Vec3 du_t = du - du_n * k;
  const Vec3 omega_t = omega - dot(omega, k) * k;

  LubricationWallForces out;
  out.force = (-XA * du_n) * k - YA * du_t + B * cross(omega, k);
  out.torque = -B * cross(du, k) - C * omega_t;
  return out;
}

}  // namespace slurry
