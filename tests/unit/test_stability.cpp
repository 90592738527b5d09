// Appendix A: velocity Verlet with a spring k_n and the lubrication-scale damper
// c = 1.5 pi a^2 eta / delta, forces from the half-step velocity (the paper's algorithm),
// integrated by the project's own step functions. Eq. (A19) with the pair's effective mass is
// the stability limit: stable at 0.9 dt_c, unstable at 1.1 dt_c.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "slurry/interactions/contact_parameters.hpp"
#include "slurry/particles/integrator.hpp"

using namespace slurry;

namespace {

// Largest |relative displacement| over the last 200 of `steps` steps, relative to the start.
// free_pair: two free particles (m* = m/2); otherwise one particle against an immovable wall.
double growth(double dt_factor, bool free_pair) {
  const double a = 5e-6, delta = 5e-9, eta = 1e-3;
  const double m = 1e3 * 4.0 / 3.0 * std::numbers::pi * a * a * a;
  const double kn = free_pair ? hooke_stiffness(a / 2, m / 2, effective_youngs_modulus(3e8, 0.3), 100)
                              : hooke_stiffness(a, m, effective_youngs_modulus(3e8, 0.3), 100);
  const double c = 1.5 * std::numbers::pi * a * a * eta / delta;  // the paper's (3/2) pi a^2 eta / delta
  const double m_eff = free_pair ? m / 2 : m;
  const double dt = dt_factor * critical_time_step_A19(m_eff, kn, c);

  ParticleSet p;
  p.resize(free_pair ? 2 : 1);
  for (std::size_t i = 0; i < p.size(); ++i) p.inv_mass[i] = 1.0 / m;
  const double x0 = 1e-9;  // initial relative overlap
  p.x[0] = 0.5 + x0 / (free_pair ? 2 : 1);
  if (free_pair) p.x[1] = 0.5 - x0 / 2;
  auto forces = [&] {
    // relative coordinate: particle 0 relative to particle 1 (or to the wall at x = 0.5)
    const double xr = p.x[0] - (free_pair ? p.x[1] : 0.5);
    const double vr = p.vx[0] - (free_pair ? p.vx[1] : 0.0);
    const double f = -kn * xr - c * vr;  // spring + damper, from the half-step velocity
    p.fx[0] = f;
    if (free_pair) p.fx[1] = -f;
  };
  forces();
  double peak = 0;
  const int steps = 4000;
  for (int s = 0; s < steps; ++s) {
    kick_drift(p, dt, p.x, p.y, p.z);  // half kick and drift (the displacement it returns is unused)
    forces();
    half_kick(p, dt);
    const double xr = p.x[0] - (free_pair ? p.x[1] : 0.5);
    if (!std::isfinite(xr)) return HUGE_VAL;  // grew without bound: unstable
    if (s >= steps - 200) peak = std::max(peak, std::abs(xr));
  }
  return peak / x0;
}

}  // namespace

TEST(AppendixA, FreePairStableBelowAndUnstableAboveA19) {
  EXPECT_LT(growth(0.9, true), 1.0);
  EXPECT_GT(growth(1.1, true), 1e3);
}

TEST(AppendixA, ParticleAgainstWallStableBelowAndUnstableAboveA19) {
  EXPECT_LT(growth(0.9, false), 1.0);
  EXPECT_GT(growth(1.1, false), 1e3);
}

TEST(AppendixA, EffectiveMassLowersTheLimit) {
  // The reference numbers for the 5-5 pair (delta_rs = 5 nm): about 1.9e-8 s with
  // m* = m/2 against 3.4e-8 s with the particle mass m.
  const double a = 5e-6, m = 1e3 * 4.0 / 3.0 * std::numbers::pi * a * a * a;
  const double kn = hooke_stiffness(a / 2, m / 2, effective_youngs_modulus(3e8, 0.3), 100);
  const double c = 1.5 * std::numbers::pi * a * a * 1e-3 / 5e-9;
  EXPECT_NEAR(critical_time_step_A19(m / 2, kn, c), 1.9e-8, 0.05e-8);
  EXPECT_NEAR(critical_time_step_A19(m, kn, c), 3.4e-8, 0.05e-8);
  // Eq. (A19) as printed: (sqrt(c^2 + 4 m k) - c) / k.
  EXPECT_NEAR(critical_time_step_A19(m, kn, c), (std::sqrt(c * c + 4 * m * kn) - c) / kn, 1e-20);
}
