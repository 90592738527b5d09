#pragma once
// The spring-dashpot contact of Eqs. (26)-(31) with Coulomb friction, as one evaluator used by
// the pair loop (sphere-sphere) and the wall loop (sphere-plane: a_s = 0, omega_s = 0).
//
// Conventions: k points from r to s; the asperities touch at surface gap h = delta_rs, so the
// overlap is delta_rs - h (DESIGN.md §3). `shear` is the incremental tangential displacement
// of r relative to s at the contact point (Eq. 28's delta^t), kept between steps by the caller.
#include <cmath>

#include "slurry/core/vec3.hpp"
#include "slurry/interactions/interaction_model.hpp"

namespace slurry {

struct ContactForce {
  Vec3 force_r;   // on r; the force on s is -force_r
  Vec3 torque_r;  // Eq. (29) with each particle's own radius
  Vec3 torque_s;
};

// v_rel = u_r - u_s (centre velocities); h < k.contact_gap is the caller's test.
inline ContactForce contact_force(const PairConstants& c, const Vec3& k, double h, double a_r, double a_s,
                                  const Vec3& v_rel, const Vec3& w_r, const Vec3& w_s, Vec3& shear, double dt) {
  // Eq. (30): relative velocity of the contact points; Eq. (31): its normal part (> 0 closing).
  const Vec3 u = v_rel + cross(a_r * w_r + a_s * w_s, k);
  const double un = dot(u, k);
  const Vec3 ut = u - un * k;
  // Eq. (27): F_n = -(k_n delta^n + eta^n u^n) k.
  const double fn = c.k_n * (c.contact_gap - h) + c.gamma_n * un;
  const Vec3 Fn = -fn * k;
  // Eq. (28) with k_t = k_n and no tangential dashpot: rotate the stored spring into the
  // current tangent plane (keeping its length), add this step's slip, cap at mu |F_n|.
  const double s2_old = norm2(shear);
  shear -= dot(shear, k) * k;
  const double s2_new = norm2(shear);
  if (s2_new > 0 && s2_new != s2_old) shear *= std::sqrt(s2_old / s2_new);
  shear += dt * ut;
  Vec3 Ft = -c.k_t * shear;
  const double ft = norm(Ft), fmax = c.friction * std::abs(fn);
  if (ft > fmax) {
    Ft *= fmax / ft;  // sliding: the spring is truncated to the Coulomb limit
    shear = -(1.0 / c.k_t) * Ft;
  }
  return {Fn + Ft, a_r * cross(k, Ft), a_s * cross(k, Ft)};
}

}  // namespace slurry
