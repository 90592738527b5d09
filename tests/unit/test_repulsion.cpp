// Repulsion, Eq. (35), with the asperity plateau; through the evaluator and the pair loop.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "slurry/core/fast_math.hpp"
#include "slurry/core/simd2.hpp"
#include "slurry/interactions/repulsion.hpp"
#include "support/two_body.hpp"

using namespace slurry;
using slurry::test::Body;

TEST(Repulsion, EquationThirtyFiveAtSeveralGaps) {
  const double F0 = 1e-9, lambda = 25e-9, delta = 6e-9;
  const auto p = RepulsionParameters::make(F0, lambda, delta, 1e-4);
  EXPECT_NEAR(p.h_cut, delta + lambda * std::log(1e4), 1e-20);
  for (double h : {0.0, 2e-9, delta}) EXPECT_DOUBLE_EQ(repulsive_force(p, h), F0) << "plateau at h = " << h;
  for (double x : {0.5, 1.0, 3.0, 9.0}) {
    const double h = delta + x * lambda;
    EXPECT_NEAR(repulsive_force(p, h), F0 * std::exp(-x), 1e-15 * F0) << "h - delta = " << x << " lambda";
  }
  EXPECT_EQ(repulsive_force(p, p.h_cut * 1.0001), 0.0);
  EXPECT_LT(repulsive_force(p, p.h_cut * 0.9999), 1.001e-4 * F0);
}

// The pair kernel's inline exp (core/fast_math.hpp) against libm: within 2 ulp over Eq. (35)'s
// arguments (-ln(1/tolerance) .. 0) and the whole fast range; libm's special values beyond it.
TEST(Repulsion, InlineExpWithinTwoUlpOfLibm) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> kernel(-12.0, 0.0), wide(-700.0, 700.0);
  const auto ulps = [](double a, double b) {
    return std::abs(a - b) / (std::nextafter(b, std::numeric_limits<double>::infinity()) - b);
  };
  double worst = 0;
  for (int k = 0; k < 200000; ++k) {
    const double x = k % 2 ? kernel(rng) : wide(rng);
    worst = std::max(worst, ulps(fast_math::exp(x), std::exp(x)));
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(fast_math::exp(0.0), 1.0);
  EXPECT_EQ(fast_math::exp(-800.0), std::exp(-800.0));
  EXPECT_EQ(fast_math::exp(800.0), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(fast_math::exp(std::numeric_limits<double>::quiet_NaN())));
}

// The packed pair pass's two-lane exp: each lane bit-identical to the scalar fast_math::exp
// (the same operations), also when a lane leaves the fast path.
TEST(Repulsion, TwoLaneExpBitIdenticalToScalar) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> kernel(-12.0, 2.0), wide(-720.0, 720.0);
  const double special[] = {0.0, -0.0, 700.0, -700.0, 700.5, -745.0, 800.0, -800.0,
                            std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity()};
  const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (int k = 0; k < 200000; ++k) {
    const double x0 = k % 3 ? kernel(rng) : wide(rng);
    const double x1 = k % 1000 == 0 ? special[(k / 1000) % 11] : (k % 2 ? kernel(rng) : wide(rng));
    const simd2::v2d e = fast_math::exp_lanes(simd2::v2d{x0, x1});
    ASSERT_TRUE(same(e[0], fast_math::exp(x0))) << x0;
    ASSERT_TRUE(same(e[1], fast_math::exp(x1))) << x1;
  }
}

TEST(Repulsion, PairLoopGivesEquationThirtyFive) {
  Case c = slurry::test::dry_case();
  c.particles.friction = 0;
  c.repulsion.enabled = true;
  c.repulsion.force = 2e-9;
  c.repulsion.debye_length = 50e-9;
  const double a1 = 5e-6, a2 = 7e-6, delta = c.particles.asperities[0] + c.particles.asperities[1];
  const Vec3 mid{30e-6, 30e-6, 30e-6};
  // Gaps beyond the asperity contact (below it the contact force adds; the plateau itself is
  // checked on the evaluator above).
  for (double h : {delta + 1e-9, 20e-9, 100e-9, 300e-9}) {
    // The pair on a diagonal, r = species 1 (7 um), s = species 0 (5 um): roles swapped too.
    const Vec3 k = Vec3{1, 2, -2} / 3.0;
    Simulation sim = slurry::test::make_sim(c, {Body{mid, {}, {}, 1}, Body{mid + (a1 + a2 + h) * k, {}, {}, 0}});
    const auto& p = sim.particles();
    const std::size_t r = slurry::test::index_of(sim, 0), s = slurry::test::index_of(sim, 1);
    const auto rp = RepulsionParameters::make(2e-9, 50e-9, delta, 1e-4);
    const double expect = repulsive_force(rp, h);
    // Force on r points away from s (along -k), force on s = -force on r.
    EXPECT_NEAR(dot(p.force(r), k), -expect, 1e-12 * expect) << "h = " << h;
    EXPECT_NEAR(p.fx[r] + p.fx[s], 0.0, 1e-25);
    EXPECT_NEAR(p.fy[r] + p.fy[s], 0.0, 1e-25);
    EXPECT_NEAR(p.fz[r] + p.fz[s], 0.0, 1e-25);
  }
}

TEST(Repulsion, ForceWeightedMeanGapEquationSixtyOne) {
  // Two pairs at rest at gaps 30 and 90 nm: h-bar = sum h |f| / sum |f| (Eq. 61).
  Case c = slurry::test::dry_case();
  c.particles.friction = 0;
  c.repulsion.enabled = true;
  c.repulsion.force = 1e-9;
  c.repulsion.debye_length = 40e-9;
  const double a = 5e-6;
  const Vec3 k{1, 0, 0};
  Simulation sim = slurry::test::make_sim(
      c, {Body{{15e-6, 15e-6, 20e-6}, {}, {}, 0}, Body{Vec3{15e-6, 15e-6, 20e-6} + (2 * a + 30e-9) * k, {}, {}, 0},
          Body{{15e-6, 45e-6, 40e-6}, {}, {}, 0}, Body{Vec3{15e-6, 45e-6, 40e-6} + (2 * a + 90e-9) * k, {}, {}, 0}});
  const StressSample s = sim.step_sampled();
  const auto rp = RepulsionParameters::make(1e-9, 40e-9, 2 * c.particles.asperities[0], 1e-4);
  const double f1 = repulsive_force(rp, 30e-9), f2 = repulsive_force(rp, 90e-9);
  const double expected = (30e-9 * f1 + 90e-9 * f2) / (f1 + f2);
  EXPECT_NEAR(s.hbar_num / s.hbar_den, expected, 1e-6 * expected);
  // Both pairs land in the histogram, once each.
  double n = 0;
  for (double v : s.separation_count) n += v;
  EXPECT_EQ(n, 2.0);
}
