// fast_log and fast_exp (core/fast_math.hpp), used by the pair kernel for lubrication's ln(1/xi)
// and repulsion's exp(-(h - delta)/lambda_D): relative accuracy against libm over the kernels'
// ranges and well beyond them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "slurry/core/fast_math.hpp"

using namespace slurry;

namespace {
double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }
}  // namespace

TEST(FastMath, LogMatchesLibmToRoundOff) {
  // Lubrication evaluates ln(xi) for xi = 2 max(h, h_min)/(a_r + a_s) in about [1e-6, 1]; the
  // sweep covers 1e-300 .. 1e300, log-uniformly, plus the neighbourhood of 1 (where ln x -> 0
  // and only the e = 0 branch contributes).
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> decade(-300.0, 300.0);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = std::pow(10.0, decade(rng));
    worst = std::max(worst, rel(fast_log(x), std::log(x)));
  }
  std::uniform_real_distribution<double> near_one(0.99, 1.01);
  for (int i = 0; i < 200000; ++i) {
    const double x = near_one(rng);
    if (x != 1.0) worst = std::max(worst, rel(fast_log(x), std::log(x)));
  }
  EXPECT_LT(worst, 1e-15);
  // Exact at powers of two up to the split ln 2, and at 1.
  EXPECT_EQ(fast_log(1.0), 0.0);
  for (int e = -1000; e <= 1000; e += 37) EXPECT_LT(rel(fast_log(std::ldexp(1.0, e)), e * std::log(2.0)), 1e-15) << e;
  // Around the mantissa's reduction boundary sqrt(1/2) (and its binade neighbours).
  for (int e = -20; e <= 20; ++e)
    for (double x : {std::nextafter(std::sqrt(0.5), 0.0), std::sqrt(0.5), std::nextafter(std::sqrt(0.5), 1.0)})
      EXPECT_LT(rel(fast_log(std::ldexp(x, e)), std::log(std::ldexp(x, e))), 1e-15) << e;
}

TEST(FastMath, ExpMatchesLibmToRoundOff) {
  // Repulsion evaluates exp(-x) for x = (h - delta)/lambda_D in [0, ln(1/tolerance)]; the sweep
  // covers [-700, 700] and the rounding boundaries of n = round(x / ln 2).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> arg(-700.0, 700.0), small(-40.0, 0.0);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double a = arg(rng), b = small(rng);
    worst = std::max({worst, rel(fast_exp(a), std::exp(a)), rel(fast_exp(b), std::exp(b))});
  }
  for (int n = -1000; n <= 1000; ++n) {
    const double x = (n + 0.5) * std::log(2.0);
    if (std::abs(x) < 700)
      for (double y : {std::nextafter(x, -1e9), x, std::nextafter(x, 1e9)}) worst = std::max(worst, rel(fast_exp(y), std::exp(y)));
  }
  EXPECT_LT(worst, 1e-15);
  EXPECT_EQ(fast_exp(0.0), 1.0);
}
