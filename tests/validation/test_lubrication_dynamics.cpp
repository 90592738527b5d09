// Validation: lubrication dynamics with the pair and wall evaluators driven by the DEM's
// velocity Verlet (forces from half-step velocities, as LIGGGHTS/LAMMPS and Appendix A), against
// ODEs integrated independently (RK4) from the scalar resistances. See
// docs/physics_lubrication.md ("Dynamics checks") for the set-ups and why the ODEs are right.
//
// Units are arbitrary but consistent (a ~ 1, eta = 1, F = 1); the evaluators are unit-free.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>

#include "slurry/interactions/lubrication.hpp"

namespace slurry {
namespace {

constexpr double pi = std::numbers::pi;

struct Body {
  Vec3 x, v, w;
  double m = 1.0, I = 1.0;
  bool fixed = false;
};

// dh/dt = rate(h), one classical RK4 step.
double rk4_step(const std::function<double(double)>& rate, double h, double dt) {
  const double k1 = rate(h), k2 = rate(h + 0.5 * dt * k1), k3 = rate(h + 0.5 * dt * k2),
               k4 = rate(h + dt * k3);
  return h + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
}

// Mass such that the inertial lag of the approach velocity behind its overdamped value,
// tau |d ln w / dt| = (m/R)(F/(R h)), is `lag` at the start (largest there); time step a
// fraction of the stability limit 2 m/R of velocity Verlet with damping R (Eq. A17, k = 0).
struct Stepping {
  double mass, dt;
};
Stepping choose_stepping(double R0, double h0, double R_max, double F, double lag,
                         double dt_fraction) {
  const double m = lag * R0 * R0 * h0 / F;
  return {m, dt_fraction * m / R_max};
}

// ---------------------------------------------------------------------------------------------
// Two spheres squeezed together by a constant force.

struct SqueezeResult {
  double max_rel_err = 0.0;
  double h_end = 0.0;
  int samples = 0;
};

// Pushes r toward s with force F along k (and s toward r with -F if s is free). With only the
// pair lubrication force acting, the relative approach obeys R(h) w = F in the overdamped
// limit (see the doc), so dh/dt = -F / (6 pi eta a_r X11A(beta, xi)) whether s is free (equal
// and opposite applied forces, any masses) or fixed.
SqueezeResult run_squeeze(double a_r, double a_s, bool s_fixed, double lag = 1e-3) {
  const double eta = 1.0, F = 1.0, beta = a_s / a_r, mean = 0.5 * (a_r + a_s);
  const double h_min = 1e-3 * mean, h_max = default_outer_cutoff(a_r, a_s);
  const LubricationPairConstants c = make_lubrication_pair_constants(a_r, a_s, eta, h_min, h_max);
  auto R = [&](double h) {  // normal resistance from the scalar function, not the evaluator
    return 6 * pi * eta * a_r * lubrication_resistances(beta, 2 * std::max(h, h_min) / (a_r + a_s)).X11A;
  };
  const double h0 = 0.99 * h_max;
  const Stepping st = choose_stepping(R(h0), h0, R(h_min), F, lag, 0.2);
  const Vec3 k = Vec3{1.0, 2.0, 2.0} / 3.0;  // line of centres, deliberately oblique

  Body r, s;
  const double m_s_over_m_r = beta * beta * beta;  // same density
  // Reduced mass m* = st.mass sets the relative dynamics.
  r.m = s_fixed ? st.mass : st.mass * (1 + m_s_over_m_r) / m_s_over_m_r;
  s.m = r.m * m_s_over_m_r;
  s.fixed = s_fixed;
  r.I = 0.4 * r.m * a_r * a_r;
  s.I = 0.4 * s.m * a_s * a_s;
  r.x = {0, 0, 0};
  s.x = (a_r + a_s + h0) * k;
  // Start on the overdamped branch, with zero total momentum.
  const double w0 = F / R(h0);
  if (s_fixed) {
    r.v = w0 * k;
  } else {
    r.v = (w0 * s.m / (r.m + s.m)) * k;
    s.v = (-w0 * r.m / (r.m + s.m)) * k;
  }

  auto forces = [&](Vec3& f_r, Vec3& f_s, Vec3& t_r, Vec3& t_s) {
    const Vec3 d = s.x - r.x;
    const double dist = norm(d);
    const Vec3 kk = d / dist;
    const LubricationPairForces out = lubrication_pair(c, kk, dist - a_r - a_s, r.v - s.v, r.w, s.w);
    f_r = out.force_r + F * kk;
    f_s = out.force_s - (s_fixed ? 0.0 : F) * kk;
    t_r = out.torque_r;
    t_s = out.torque_s;
  };
  Vec3 f_r, f_s, t_r, t_s;
  forces(f_r, f_s, t_r, t_s);

  const int steps_per_sample = 200;
  const double dt = st.dt, dt_ode = steps_per_sample * dt;
  auto rate = [&](double h) { return -F / R(h); };
  double h_ode = h0;
  SqueezeResult res;
  for (long n = 1;; ++n) {
    // velocity Verlet: half kick, drift, forces at the half-step velocities, half kick
    for (Body* b : {&r, &s}) {
      if (b->fixed) continue;
      const Vec3& f = b == &r ? f_r : f_s;
      const Vec3& t = b == &r ? t_r : t_s;
      b->v += (0.5 * dt / b->m) * f;
      b->w += (0.5 * dt / b->I) * t;
      b->x += dt * b->v;
    }
    forces(f_r, f_s, t_r, t_s);
    for (Body* b : {&r, &s}) {
      if (b->fixed) continue;
      const Vec3& f = b == &r ? f_r : f_s;
      const Vec3& t = b == &r ? t_r : t_s;
      b->v += (0.5 * dt / b->m) * f;
      b->w += (0.5 * dt / b->I) * t;
    }
    if (n % steps_per_sample == 0) {
      h_ode = rk4_step(rate, h_ode, dt_ode);
      const double h_sim = norm(s.x - r.x) - a_r - a_s;
      if (h_sim <= h_min || h_ode <= h_min) {
        res.h_end = h_sim;
        break;
      }
      res.max_rel_err = std::max(res.max_rel_err, std::abs(h_sim - h_ode) / h_ode);
      ++res.samples;
    }
  }
  return res;
}

TEST(LubricationDynamics, TwoFreeUnequalSpheresSqueezedTogether) {
  const SqueezeResult res = run_squeeze(1.0, 0.5, /*s_fixed=*/false);
  std::printf("  free pair, beta=0.5: %d samples from 0.99 h_max to h_min, max |h-h_ode|/h_ode = %.2e\n",
              res.samples, res.max_rel_err);
  EXPECT_GT(res.samples, 100);
  EXPECT_LT(res.max_rel_err, 0.01);
}

TEST(LubricationDynamics, SpherePushedTowardAFixedLargerSphere) {
  const SqueezeResult res = run_squeeze(1.0, 2.0, /*s_fixed=*/true);
  std::printf("  fixed s, beta=2: %d samples, max |h-h_ode|/h_ode = %.2e\n", res.samples,
              res.max_rel_err);
  EXPECT_GT(res.samples, 100);
  EXPECT_LT(res.max_rel_err, 0.01);
}

TEST(LubricationDynamics, SqueezeResidualIsTheInertialLag) {
  // The remaining difference comes from the small inertia (the ODE is the overdamped limit):
  // ten times less lag, about ten times less error.
  const SqueezeResult coarse = run_squeeze(1.0, 0.5, false, 1e-3);
  const SqueezeResult fine = run_squeeze(1.0, 0.5, false, 1e-4);
  std::printf("  inertial lag 1e-3: max err %.2e; lag 1e-4: max err %.2e\n", coarse.max_rel_err,
              fine.max_rel_err);
  EXPECT_LT(fine.max_rel_err, 0.2 * coarse.max_rel_err);
}

// ---------------------------------------------------------------------------------------------
// A sphere pushed toward a sliding wall.

TEST(LubricationDynamics, SphereApproachingASlidingWall) {
  // Floor at z = 0 moving at U_wall along x; sphere of radius a above it, pushed down by F.
  // Normal: dh/dt = -F / (6 pi eta a X_wall(h/a)), X_wall = a/h + (1/5) ln(a/h) (the normal
  // resistance does not couple to the tangential motion). Tangential: the sphere, free to
  // translate and rotate, is carried to u = U_wall, omega = 0 (the only force- and
  // torque-free state of the wall resistances).
  const double a = 1.0, eta = 1.0, F = 1.0, U_wall = 0.5;
  const double h_min = 1e-3 * a, h_max = default_wall_outer_cutoff(a);
  const LubricationWallConstants c = make_lubrication_wall_constants(a, eta, h_min, h_max);
  auto R = [&](double h) {
    return 6 * pi * eta * a * wall_lubrication_resistances(std::max(h, h_min) / a).X11A;
  };
  const double h0 = 0.99 * h_max;
  const Stepping st = choose_stepping(R(h0), h0, R(h_min), F, 1e-3, 0.2);
  Body b;
  b.m = st.mass;
  b.I = 0.4 * b.m * a * a;
  b.x = {0.0, 0.0, a + h0};
  b.v = {0.0, 0.0, -F / R(h0)};
  const Vec3 k{0, 0, -1}, U{U_wall, 0, 0};
  auto forces = [&](Vec3& f, Vec3& t) {
    const LubricationWallForces out = lubrication_wall(c, k, b.x.z - a, b.v - U, b.w);
    f = out.force + Vec3{0, 0, -F};
    t = out.torque;
  };
  Vec3 f, t;
  forces(f, t);
  const int steps_per_sample = 200;
  const double dt = st.dt, dt_ode = steps_per_sample * dt;
  auto rate = [&](double h) { return -F / R(h); };
  double h_ode = h0, max_rel_err = 0.0;
  int samples = 0;
  for (long n = 1;; ++n) {
    b.v += (0.5 * dt / b.m) * f;
    b.w += (0.5 * dt / b.I) * t;
    b.x += dt * b.v;
    forces(f, t);
    b.v += (0.5 * dt / b.m) * f;
    b.w += (0.5 * dt / b.I) * t;
    if (n % steps_per_sample == 0) {
      h_ode = rk4_step(rate, h_ode, dt_ode);
      const double h_sim = b.x.z - a;
      if (h_sim <= h_min || h_ode <= h_min) break;
      max_rel_err = std::max(max_rel_err, std::abs(h_sim - h_ode) / h_ode);
      ++samples;
    }
  }
  std::printf("  wall: %d samples, max |h-h_ode|/h_ode = %.2e; final u_x/U = %.8f, |omega| a/U = %.1e\n",
              samples, max_rel_err, b.v.x / U_wall, norm(b.w) * a / U_wall);
  EXPECT_GT(samples, 100);
  EXPECT_LT(max_rel_err, 0.01);
  EXPECT_NEAR(b.v.x / U_wall, 1.0, 1e-3);
  EXPECT_LT(norm(b.w) * a / U_wall, 1e-3);
  EXPECT_NEAR(b.v.y, 0.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// A sphere spun up by a constant torque next to a fixed sphere.

TEST(LubricationDynamics, SphereSpunUpNextToAFixedSphere) {
  // r held in place (translation pinned), free to rotate, torque T_ext perpendicular to k;
  // s fixed. I domega/dt = T_ext - C11 omega with C11 = 8 pi eta a_r^3 Y11C, so
  // omega(t) = (T_ext/C11)(1 - exp(-t C11/I)). At the end, the force on r (held by the pin) is
  // 4 pi eta a_r^2 Y11B (omega x k) and the torque on s is -8 pi eta a_r^3 Y12C omega.
  const double a_r = 1.0, a_s = 1.6, eta = 1.0, beta = a_s / a_r;
  const double h = 0.004 * 0.5 * (a_r + a_s);
  const LubricationPairConstants c =
      make_lubrication_pair_constants(a_r, a_s, eta, 1e-3 * 0.5 * (a_r + a_s), default_outer_cutoff(a_r, a_s));
  const Vec3 k = Vec3{0.0, 0.6, 0.8};
  const Vec3 T_ext = cross(k, Vec3{1, 0, 0}) * 2.0;  // perpendicular to k
  const LubricationResistances Rs = lubrication_resistances(beta, 2 * h / (a_r + a_s));
  const double C11 = 8 * pi * eta * a_r * a_r * a_r * Rs.Y11C;
  const double I = 0.05, tau = I / C11, dt = 1e-3 * tau;
  Vec3 w{}, torque{};
  auto eval = [&]() { return lubrication_pair(c, k, h, {}, w, {}); };
  torque = eval().torque_r + T_ext;
  double max_err = 0.0;
  const Vec3 w_inf = T_ext / C11;
  for (long n = 1; n <= 20000; ++n) {  // 20 tau
    w += (0.5 * dt / I) * torque;
    torque = eval().torque_r + T_ext;
    w += (0.5 * dt / I) * torque;
    const double t = static_cast<double>(n) * dt;
    const Vec3 exact = (1.0 - std::exp(-t / tau)) * w_inf;
    max_err = std::max(max_err, norm(w - exact) / norm(w_inf));
  }
  const LubricationPairForces out = eval();
  const Vec3 F_expected = 4 * pi * eta * a_r * a_r * Rs.Y11B * cross(w, k);
  const Vec3 Ts_expected = -8 * pi * eta * a_r * a_r * a_r * Rs.Y12C * w;
  std::printf("  spin-up: max |omega - omega_exact|/omega_inf = %.2e over 20 tau; "
              "|omega_end - T/C11|/|T/C11| = %.1e\n",
              max_err, norm(w - w_inf) / norm(w_inf));
  EXPECT_LT(max_err, 0.01);
  EXPECT_LT(norm(w - w_inf) / norm(w_inf), 1e-6);
  EXPECT_LT(norm(out.force_r - F_expected), 1e-6 * norm(F_expected));
  EXPECT_LT(norm(out.torque_s - Ts_expected), 1e-6 * norm(Ts_expected));
  EXPECT_LT(norm(out.force_s + out.force_r), 1e-15 * norm(F_expected));
  // The force is tangential (along omega x k), the torque on s antiparallel to omega.
  EXPECT_LT(std::abs(dot(out.force_r, k)), 1e-12 * norm(out.force_r));
  EXPECT_LT(dot(out.torque_s, w), 0.0);  // Y12C > 0: s is dragged against r's spin
}

TEST(LubricationDynamics, SphereFreeToRollNextToAFixedSphere) {
  // As above but r also free to translate (geometry frozen: the displacement over the run is
  // negligible by assumption). Steady state, force-free and torque = -T_ext:
  //   -A u + B11 (omega x k) = 0,  -B11 (u x k) - C11 omega_t + T_ext = 0 (u, omega tangential)
  // gives omega = T_ext / (C11 - B11^2/A), u = (B11/A) omega x k.
  const double a_r = 1.0, a_s = 0.4, eta = 1.0, beta = a_s / a_r, mean = 0.5 * (a_r + a_s);
  const double h = 0.003 * mean;
  const LubricationPairConstants c =
      make_lubrication_pair_constants(a_r, a_s, eta, 1e-3 * mean, default_outer_cutoff(a_r, a_s));
  const Vec3 k{0, 0, 1}, T_ext{0, 1.5, 0};
  const LubricationResistances Rs = lubrication_resistances(beta, 2 * h / (a_r + a_s));
  const double A = 6 * pi * eta * a_r * Rs.Y11A, B11 = 4 * pi * eta * a_r * a_r * Rs.Y11B;
  const double C11 = 8 * pi * eta * a_r * a_r * a_r * Rs.Y11C;
  const Vec3 w_inf = T_ext / (C11 - B11 * B11 / A);
  const Vec3 u_inf = (B11 / A) * cross(w_inf, k);
  const double m = 0.1, I = 0.4 * m * a_r * a_r;
  // Relaxation rates: eigenvalues of M^-1/2 K M^-1/2, K = [[A, -B11], [-B11, C11]], M = diag(m, I).
  const double p11 = A / m, p22 = C11 / I, p12 = -B11 / std::sqrt(m * I);
  const double tr = p11 + p22, det = p11 * p22 - p12 * p12;
  const double rate_max = 0.5 * (tr + std::sqrt(tr * tr - 4 * det)), rate_min = det / rate_max;
  ASSERT_GT(rate_min, 0.0);
  const double dt = 0.1 / rate_max;  // velocity Verlet with damping is stable for dt < 2/rate
  Vec3 u{}, w{}, f{}, t{};
  auto eval = [&]() {
    const LubricationPairForces out = lubrication_pair(c, k, h, u, w, {});
    f = out.force_r;
    t = out.torque_r + T_ext;
  };
  eval();
  const long steps = static_cast<long>(35.0 / rate_min / dt);  // e^-35 of the slowest mode left
  for (long n = 0; n < steps; ++n) {
    u += (0.5 * dt / m) * f;
    w += (0.5 * dt / I) * t;
    eval();
    u += (0.5 * dt / m) * f;
    w += (0.5 * dt / I) * t;
  }
  std::printf("  rolling: omega %.9g (expected %.9g), u %.9g (expected %.9g)\n", w.y, w_inf.y,
              u.x, u_inf.x);
  EXPECT_LT(norm(w - w_inf), 1e-6 * norm(w_inf));
  EXPECT_LT(norm(u - u_inf), 1e-6 * norm(u_inf));
  EXPECT_LT(u_inf.x, 0.0);  // spinning about +y with s above, r rolls toward -x
}

}  // namespace
}  // namespace slurry
