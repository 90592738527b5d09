// Unit tests of the lubrication resistances and evaluators (Eqs. 15-16; see
// docs/physics_lubrication.md). Exact values: the two-sphere tables of
// shared/reference/lubrication.md (Townsend's corrected tables); wall limits: Goldman, Cox &
// Brenner (1967) and Cox & Brenner (1967).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>

#include "slurry/core/fast_math.hpp"
#include "slurry/core/simd2.hpp"
#include "slurry/interactions/lubrication.hpp"

namespace slurry {
namespace {

constexpr double pi = std::numbers::pi;

double max_abs(const Vec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

void expect_vec_near(const Vec3& a, const Vec3& b, double tol, const char* what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

Vec3 random_vec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {scale * u(rng), scale * u(rng), scale * u(rng)};
}

Vec3 random_unit(std::mt19937_64& rng) {
  for (;;) {
    const Vec3 v = random_vec(rng, 1.0);
    const double n = norm(v);
    if (n > 0.1 && n < 1.0) return v / n;
  }
}

// ---------------------------------------------------------------------------------------------
// Exact two-sphere values (reference tables). The singular forms omit O(1) constants, so
// compare the DIFFERENCE between s' = 2.0001 and s' = 2.001.

struct TableRow {
  double X11A, Y11A, Y11B, Y11C, Y12C;
};

void check_table_differences(double beta, const TableRow& at_1e4, const TableRow& at_1e3,
                             LubricationExpansion expansion, double rel_tol) {
  const LubricationResistances r4 = lubrication_resistances(beta, 1e-4, expansion);
  const LubricationResistances r3 = lubrication_resistances(beta, 1e-3, expansion);
  const struct {
    const char* name;
    double model, exact;
  } rows[] = {
      {"X11A", r4.X11A - r3.X11A, at_1e4.X11A - at_1e3.X11A},
      {"Y11A", r4.Y11A - r3.Y11A, at_1e4.Y11A - at_1e3.Y11A},
      {"Y11B", r4.Y11B - r3.Y11B, at_1e4.Y11B - at_1e3.Y11B},
      {"Y11C", r4.Y11C - r3.Y11C, at_1e4.Y11C - at_1e3.Y11C},
      {"Y12C", r4.Y12C - r3.Y12C, at_1e4.Y12C - at_1e3.Y12C},
  };
  for (const auto& row : rows) {
    const double rel = (row.model - row.exact) / std::abs(row.exact);
    std::printf("  beta=%-4g %-16s %s: exact diff %.9g model %.9g rel err %+.2e\n", beta,
                expansion == LubricationExpansion::with_xi_log ? "with_xi_log" : "leading_and_log",
                row.name, row.exact, row.model, rel);
    EXPECT_LE(std::abs(rel), rel_tol) << row.name << " beta=" << beta;
  }
}

const TableRow kEqual_2_0001{2.50306777e3, 2.53337384, -2.06378065, 2.54507545, 0.433110156};
const TableRow kEqual_2_001{252.549849, 2.14960966, -1.48888271, 2.08568393, 0.318352078};
const TableRow kBeta01_2_0001{151.539402, 1.37818880, -0.583497522, 1.30331193, 5.64508127e-3};
const TableRow kBeta01_2_001{16.2438433, 1.28067678, -0.428039839, 1.21997037, 3.59648303e-3};

TEST(LubricationTables, EqualSpheresDifferencesWithXiLogTermsWithin1e6) {
  check_table_differences(1.0, kEqual_2_0001, kEqual_2_001, LubricationExpansion::with_xi_log,
                          1e-6);
}

TEST(LubricationTables, BetaPoint1DifferencesWithXiLogTermsWithin1e6) {
  // The beta = 0.1 table is normalised by a_r (Y12C by 8 pi eta a_r^3, Townsend's scaling),
  // as the reference says; J&O's own pi (a_r + a_s)^3 scaling of Y12C would differ by
  // (1 + beta)^3 / 8 = 0.166.
  check_table_differences(0.1, kBeta01_2_0001, kBeta01_2_001, LubricationExpansion::with_xi_log,
                          1e-6);
}

TEST(LubricationTables, LeadingAndLogAloneMissTheTablesByTheXiLogTerm) {
  // The reference claims the singular (leading + log) forms reproduce these differences to
  // ~1e-8. They do for X11A and equal-sphere Y11A (whose xi-log coefficient vanishes), but not
  // for Y11B, Y11C, Y12C or any beta = 0.1 tangential scalar: the O(xi ln 1/xi) term is
  // 1e-3..2e-2 of the difference. Pin that: each leading+log error equals the xi-log term.
  for (double beta : {1.0, 0.1}) {
    const LubricationCoefficients g = lubrication_coefficients(beta);
    const double xl = 1e-4 * std::log(1e4) - 1e-3 * std::log(1e3);  // xi ln(1/xi) difference
    const TableRow& a = beta == 1.0 ? kEqual_2_0001 : kBeta01_2_0001;
    const TableRow& b = beta == 1.0 ? kEqual_2_001 : kBeta01_2_001;
    const LubricationResistances r4 = lubrication_resistances(beta, 1e-4);
    const LubricationResistances r3 = lubrication_resistances(beta, 1e-3);
    const struct {
      double model, exact, xi_log;
    } rows[] = {{r4.X11A - r3.X11A, a.X11A - b.X11A, g.X11A.xi_log},
                {r4.Y11A - r3.Y11A, a.Y11A - b.Y11A, g.Y11A.xi_log},
                {r4.Y11B - r3.Y11B, a.Y11B - b.Y11B, g.Y11B.xi_log},
                {r4.Y11C - r3.Y11C, a.Y11C - b.Y11C, g.Y11C.xi_log},
                {r4.Y12C - r3.Y12C, a.Y12C - b.Y12C, g.Y12C.xi_log}};
    for (const auto& row : rows) {
      EXPECT_NEAR(row.exact - row.model, row.xi_log * xl, 1e-6 * std::abs(row.exact));
    }
  }
  check_table_differences(1.0, kEqual_2_0001, kEqual_2_001,
                          LubricationExpansion::leading_and_log, 1.0);
  check_table_differences(0.1, kBeta01_2_0001, kBeta01_2_001,
                          LubricationExpansion::leading_and_log, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Exact coefficients.

TEST(LubricationCoefficients, EqualSphereLogCoefficientsExactly) {
  const LubricationCoefficients g = lubrication_coefficients(1.0);
  EXPECT_DOUBLE_EQ(g.X11A.inv_xi, 1.0 / 4.0);
  EXPECT_DOUBLE_EQ(g.X11A.log, 9.0 / 40.0);
  EXPECT_DOUBLE_EQ(g.Y11A.log, 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(g.Y11B.log, -1.0 / 4.0);
  EXPECT_DOUBLE_EQ(g.Y21B.log, -1.0 / 4.0);
  EXPECT_DOUBLE_EQ(g.Y11C.log, 1.0 / 5.0);
  EXPECT_DOUBLE_EQ(g.Y12C.log, 1.0 / 20.0);
  // Equal-sphere xi-log terms (Kim & Karrila / Townsend): 3/112, 0, -1/8, 47/250, 31/500.
  EXPECT_DOUBLE_EQ(g.X11A.xi_log, 3.0 / 112.0);
  EXPECT_DOUBLE_EQ(g.Y11A.xi_log, 0.0);
  EXPECT_DOUBLE_EQ(g.Y11B.xi_log, -1.0 / 8.0);
  EXPECT_DOUBLE_EQ(g.Y11C.xi_log, 47.0 / 250.0);
  EXPECT_DOUBLE_EQ(g.Y12C.xi_log, 31.0 / 500.0);
}

TEST(LubricationCoefficients, ReynoldsLimit) {
  // 6 pi eta a_r g1 / xi = 6 pi eta (a_r a_s/(a_r + a_s))^2 / h for any size ratio.
  const double eta = 1.3e-3;
  for (double a_r : {1e-6, 5e-6}) {
    for (double beta : {0.1, 0.5, 1.0, 1.4, 7.0}) {
      const double a_s = beta * a_r;
      for (double h : {1e-10, 5e-9, 1e-7}) {
        const double xi = 2.0 * h / (a_r + a_s);
        const double g1 = lubrication_coefficients(beta).X11A.inv_xi;
        const double reduced = a_r * a_s / (a_r + a_s);
        const double expected = 6.0 * pi * eta * reduced * reduced / h;
        EXPECT_NEAR(6.0 * pi * eta * a_r * g1 / xi, expected, 1e-13 * expected);
        EXPECT_NEAR(reynolds_normal_coefficient(a_r, a_s, eta, h), expected, 1e-14 * expected);
      }
    }
  }
  // Eq. (A9)'s (3/2) pi a^2 eta / delta is the equal-sphere case.
  const double a = 5e-6, delta = 5e-9;
  EXPECT_NEAR(reynolds_normal_coefficient(a, a, eta, delta), 1.5 * pi * a * a * eta / delta,
              1e-14 * 1.5 * pi * a * a * eta / delta);
}

TEST(LubricationCoefficients, SwapIdentitiesOfTheExpansion) {
  // The torque/force on s written with a_s and 1/beta equals the a_r-normalised terms:
  // a_s X11A(1/b) = a_r X11A(b), a_s^2 Y21B(1/b) = a_r^2 Y11B(b), a_s^3 Y12C(1/b) = a_r^3 Y12C(b),
  // term by term (so Newton's third law holds for the singular forces, and C12 is symmetric).
  for (double b : {0.1, 0.37, 1.0, 2.5, 10.0}) {
    const LubricationCoefficients g = lubrication_coefficients(b);
    const LubricationCoefficients s = lubrication_coefficients(1.0 / b);
    auto same = [](const ResistanceExpansion& x, const ResistanceExpansion& y, double f) {
      EXPECT_NEAR(x.inv_xi * f, y.inv_xi, 1e-14);
      EXPECT_NEAR(x.log * f, y.log, 1e-14);
      EXPECT_NEAR(x.xi_log * f, y.xi_log, 1e-14);
    };
    same(s.X11A, g.X11A, b);
    same(s.Y11A, g.Y11A, b);
    same(s.Y21B, g.Y11B, b * b);
    same(s.Y11B, g.Y21B, b * b);
    same(s.Y12C, g.Y12C, b * b * b);
  }
}

// ---------------------------------------------------------------------------------------------
// The pair evaluator.

struct PairCase {
  double a_r, a_s, eta, h_min, h_max;
};

LubricationPairConstants constants(const PairCase& p) {
  return make_lubrication_pair_constants(p.a_r, p.a_s, p.eta, p.h_min, p.h_max);
}

LubricationPairConstants swapped_constants(const PairCase& p) {
  return make_lubrication_pair_constants(p.a_s, p.a_r, p.eta, p.h_min, p.h_max);
}

TEST(LubricationPair, MatchesTheReferenceFormulaTermByTerm) {
  // Independent evaluation of F_r, T_r (reference) and T_s (formula with r <-> s) from the
  // dimensionless scalars, against the evaluator's precomputed constants.
  std::mt19937_64 rng(7);
  const PairCase p{3e-6, 5e-6, 1e-3, 5e-9, 0.2e-6};
  const LubricationPairConstants c = constants(p);
  const double beta = p.a_s / p.a_r;
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 k = random_unit(rng);
    std::uniform_real_distribution<double> gap(p.h_min, p.h_max);
    const double h = gap(rng);
    const Vec3 du = random_vec(rng, 1e-3), w_r = random_vec(rng, 300.0), w_s = random_vec(rng, 300.0);
    const double xi = 2.0 * h / (p.a_r + p.a_s);
    const LubricationResistances R = lubrication_resistances(beta, xi);
    const LubricationResistances S = lubrication_resistances(1.0 / beta, xi);
    const double A = 6 * pi * p.eta * p.a_r, B = 4 * pi * p.eta * p.a_r * p.a_r,
                 C = 8 * pi * p.eta * p.a_r * p.a_r * p.a_r;
    const double Bs = 4 * pi * p.eta * p.a_s * p.a_s, Cs = 8 * pi * p.eta * p.a_s * p.a_s * p.a_s;
    auto tang = [](const Vec3& v, const Vec3& n) { return v - dot(v, n) * n; };
    const Vec3 F_r = -A * (R.X11A * dot(du, k) * k + R.Y11A * tang(du, k)) +
                     B * (R.Y11B * cross(w_r, k) + R.Y21B * cross(w_s, k));
    const Vec3 T_r = -B * R.Y11B * cross(du, k) - C * (R.Y11C * tang(w_r, k) + R.Y12C * tang(w_s, k));
    const Vec3 ks = -k, du_s = -du;
    const Vec3 F_s = -6 * pi * p.eta * p.a_s * (S.X11A * dot(du_s, ks) * ks + S.Y11A * tang(du_s, ks)) +
                     Bs * (S.Y11B * cross(w_s, ks) + S.Y21B * cross(w_r, ks));
    const Vec3 T_s = -Bs * S.Y11B * cross(du_s, ks) - Cs * (S.Y11C * tang(w_s, ks) + S.Y12C * tang(w_r, ks));
    const LubricationPairForces out = lubrication_pair(c, k, h, du, w_r, w_s);
    expect_vec_near(out.force_r, F_r, 1e-12 * max_abs(F_r), "F_r");
    expect_vec_near(out.force_s, F_s, 1e-12 * max_abs(F_s), "F_s from swapped formula");
    expect_vec_near(out.torque_r, T_r, 1e-12 * max_abs(T_r), "T_r");
    expect_vec_near(out.torque_s, T_s, 1e-12 * max_abs(T_s), "T_s from swapped formula");
  }
}

TEST(LubricationPair, NewtonsThirdLawForUnequalRadii) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> radius(1e-6, 10e-6);
  for (int trial = 0; trial < 200; ++trial) {
    const PairCase p{radius(rng), radius(rng), 1e-3, 3e-9, 0.1e-6};
    const LubricationPairConstants c = constants(p);
    const LubricationPairConstants cs = swapped_constants(p);
    std::uniform_real_distribution<double> gap(-1e-9, 0.12e-6);
    const double h = gap(rng);
    const Vec3 k = random_unit(rng), du = random_vec(rng, 1e-3);
    const Vec3 w_r = random_vec(rng, 1e3), w_s = random_vec(rng, 1e3);
    const LubricationPairForces out = lubrication_pair(c, k, h, du, w_r, w_s);
    EXPECT_EQ(out.force_s.x, -out.force_r.x);
    EXPECT_EQ(out.force_s.y, -out.force_r.y);
    EXPECT_EQ(out.force_s.z, -out.force_r.z);
    // The same physics evaluated with s as "r": its force on s must be -F_r to round-off.
    const LubricationPairForces sw = lubrication_pair(cs, -k, h, -du, w_s, w_r);
    expect_vec_near(sw.force_r, -out.force_r, 1e-12 * (max_abs(out.force_r) + 1e-300), "F");
  }
}

TEST(LubricationPair, SwapSymmetry) {
  // Relabel r <-> s: constants built with (a_s, a_r), k -> -k, du -> -du, omegas exchanged.
  // Every output must map onto the other label's output.
  std::mt19937_64 rng(13);
  for (double beta : {0.1, 0.5, 1.0, 3.0}) {
    const PairCase p{2e-6, 2e-6 * beta, 8e-4, 4e-9, 0.05e-6};
    const LubricationPairConstants c = constants(p), cs = swapped_constants(p);
    for (int trial = 0; trial < 50; ++trial) {
      const Vec3 k = random_unit(rng), du = random_vec(rng, 1e-4);
      const Vec3 w_r = random_vec(rng, 100.0), w_s = random_vec(rng, 100.0);
      const double h = 1e-8 * (1 + trial % 4);
      const LubricationPairForces a = lubrication_pair(c, k, h, du, w_r, w_s);
      const LubricationPairForces b = lubrication_pair(cs, -k, h, -du, w_s, w_r);
      expect_vec_near(b.force_r, a.force_s, 1e-12 * max_abs(a.force_s), "force");
      expect_vec_near(b.force_s, a.force_r, 1e-12 * max_abs(a.force_r), "force");
      expect_vec_near(b.torque_r, a.torque_s, 1e-12 * max_abs(a.torque_s), "torque on s");
      expect_vec_near(b.torque_s, a.torque_r, 1e-12 * max_abs(a.torque_r), "torque on r");
    }
  }
}

TEST(LubricationPair, SignChecksOfTheReference) {
  const PairCase p{1e-6, 1.5e-6, 1e-3, 1e-9, 0.1e-6};
  const LubricationPairConstants c = constants(p);
  const Vec3 k{0, 0, 1}, zero{};
  // r moving +x relative to s: torque on r along -y, and the force resists (-x).
  {
    const LubricationPairForces out = lubrication_pair(c, k, 1e-8, {1e-3, 0, 0}, zero, zero);
    EXPECT_LT(out.torque_r.y, 0.0);
    EXPECT_LT(out.force_r.x, 0.0);
    EXPECT_EQ(out.torque_r.x, 0.0);
    EXPECT_EQ(out.torque_r.z, 0.0);
    EXPECT_LT(out.torque_s.y, 0.0);  // s's facing surface is dragged +x, at -z from its centre
  }
  // omega_r = +y: force on r along -x.
  {
    const LubricationPairForces out = lubrication_pair(c, k, 1e-8, zero, {0, 100, 0}, zero);
    EXPECT_LT(out.force_r.x, 0.0);
    EXPECT_LT(out.torque_r.y, 0.0);  // the rotation is resisted
    EXPECT_LT(out.torque_s.y, 0.0);  // and drags s's facing surface the other way
  }
  // Approach (u_r - u_s along +k): repelled; separation: attracted.
  {
    const LubricationPairForces in = lubrication_pair(c, k, 1e-8, {0, 0, 1e-3}, zero, zero);
    const LubricationPairForces out = lubrication_pair(c, k, 1e-8, {0, 0, -1e-3}, zero, zero);
    EXPECT_LT(in.force_r.z, 0.0);
    EXPECT_GT(out.force_r.z, 0.0);
  }
  // Spin about the line of centres: no singular torque (X^C is not singular) and no force.
  {
    const LubricationPairForces out = lubrication_pair(c, k, 1e-8, zero, {0, 0, 50}, {0, 0, -50});
    EXPECT_EQ(max_abs(out.force_r), 0.0);
    EXPECT_EQ(max_abs(out.torque_r), 0.0);
    EXPECT_EQ(max_abs(out.torque_s), 0.0);
  }
}

TEST(LubricationPair, RigidRotationOfThePairIsFree) {
  // Both spheres rotating with Omega and moving as one rigid body about the contact (centres a
  // distance a_r + a_s apart): no relative surface motion, so every singular term cancels.
  // This pins Y21B and Y12C against Y11A, Y11B, Y11C.
  std::mt19937_64 rng(17);
  for (double beta : {0.1, 0.3, 1.0, 2.0, 9.0}) {
    const PairCase p{1e-6, beta * 1e-6, 1e-3, 1e-9, 0.05e-6};
    const LubricationPairConstants c = constants(p);
    for (int trial = 0; trial < 20; ++trial) {
      const Vec3 k = random_unit(rng), Omega = random_vec(rng, 100.0);
      const Vec3 du = -(p.a_r + p.a_s) * cross(Omega, k);
      const LubricationPairForces out = lubrication_pair(c, k, 2e-9, du, Omega, Omega);
      // Scale: the force of the translation alone.
      const LubricationPairForces ref = lubrication_pair(c, k, 2e-9, du, {}, {});
      const double f = max_abs(ref.force_r), t = max_abs(ref.torque_r) + max_abs(ref.torque_s);
      EXPECT_LE(max_abs(out.force_r), 1e-12 * f) << beta;
      EXPECT_LE(max_abs(out.torque_r), 1e-12 * t) << beta;
      EXPECT_LE(max_abs(out.torque_s), 1e-12 * t) << beta;
    }
  }
}

TEST(LubricationPair, EqualSpheresTangentialForceIsTheSlidingVelocity) {
  // For equal spheres F_r,t = -pi eta a L [du_t + a (omega_r + omega_s) x k]: only the
  // relative surface velocity at the gap matters (rolling over each other costs no force).
  std::mt19937_64 rng(19);
  const double a = 2e-6, eta = 1e-3, h = 1e-9;
  const LubricationPairConstants c = make_lubrication_pair_constants(a, a, eta, 1e-10, 0.1e-6);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 k = random_unit(rng), w_r = random_vec(rng, 100.0), w_s = random_vec(rng, 100.0);
    const Vec3 du_t = -a * cross(w_r + w_s, k);  // zero sliding velocity, purely tangential
    const LubricationPairForces out = lubrication_pair(c, k, h, du_t, w_r, w_s);
    const LubricationPairForces ref = lubrication_pair(c, k, h, du_t, {}, {});
    EXPECT_LE(max_abs(out.force_r), 1e-12 * max_abs(ref.force_r));
  }
}

TEST(LubricationPair, OnlyDissipates) {
  // Power taken from the particles, -(F_r.u_r + F_s.u_s + T_r.w_r + T_s.w_s), is >= 0 for any
  // motion: the leading+log resistance matrix is positive semi-definite for xi <= 1.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> radius(1e-6, 10e-6), unit(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const double a_r = radius(rng), a_s = radius(rng), mean = 0.5 * (a_r + a_s);
    const LubricationPairConstants c =
        make_lubrication_pair_constants(a_r, a_s, 1e-3, 1e-5 * mean, mean);
    const double h = mean * std::pow(10.0, -5.0 * unit(rng));  // xi in (1e-5, 1]
    const Vec3 k = random_unit(rng), u_r = random_vec(rng, 1e-3), u_s = random_vec(rng, 1e-3);
    const Vec3 w_r = random_vec(rng, 1e-3 / a_r), w_s = random_vec(rng, 1e-3 / a_s);
    const LubricationPairForces out = lubrication_pair(c, k, std::min(h, 0.999 * mean), u_r - u_s, w_r, w_s);
    const double power = -(dot(out.force_r, u_r) + dot(out.force_s, u_s) +
                           dot(out.torque_r, w_r) + dot(out.torque_s, w_s));
    const double scale = max_abs(out.force_r) * 1e-3 + max_abs(out.torque_r) * 1e-3 / a_r +
                         max_abs(out.torque_s) * 1e-3 / a_s;
    EXPECT_GE(power, -1e-12 * scale);
  }
}

TEST(LubricationPair, XiLogTermsWouldMakeTheTangentialMatrixIndefinite) {
  // Why the evaluator keeps leading + log only: adding the O(xi ln 1/xi) terms without the
  // O(1) constants gives the tangential (du_x, omega_r_y, omega_s_y) resistance matrix a
  // negative eigenvalue (det < 0 with a positive trace), i.e. it could feed energy in.
  const double beta = 1.0, xi = 0.05;
  auto det_of = [&](LubricationExpansion e) {
    const LubricationResistances R = lubrication_resistances(beta, xi, e);
    const LubricationResistances S = lubrication_resistances(1.0 / beta, xi, e);
    const double A = 6 * pi * R.Y11A, B11 = 4 * pi * R.Y11B, B21 = 4 * pi * R.Y21B;
    const double C11 = 8 * pi * R.Y11C, C12 = 8 * pi * R.Y12C, C22 = 8 * pi * beta * beta * beta * S.Y11C;
    // [[A, -B11, -B21], [-B11, C11, C12], [-B21, C12, C22]]
    return A * (C11 * C22 - C12 * C12) + B11 * (-B11 * C22 + C12 * B21) - B21 * (-B11 * C12 + C11 * B21);
  };
  const double scale = std::pow(8 * pi * lubrication_resistances(beta, xi).Y11C, 3);
  EXPECT_NEAR(det_of(LubricationExpansion::leading_and_log), 0.0, 1e-12 * scale);  // null mode
  EXPECT_LT(det_of(LubricationExpansion::with_xi_log), -1e-6 * scale);
}

TEST(LubricationPair, RegularisationAndOuterCutoff) {
  const PairCase p{1e-6, 2e-6, 1e-3, 5e-9, 0.075e-6};
  const LubricationPairConstants c = constants(p);
  const Vec3 k{0.6, 0.0, 0.8}, du{1e-3, -2e-3, 3e-3}, w_r{10, 20, -30}, w_s{-5, 0, 7};
  const LubricationPairForces at_min = lubrication_pair(c, k, p.h_min, du, w_r, w_s);
  for (double h : {4.99e-9, 1e-9, 0.0, -2e-9}) {  // inside the regularisation, overlap included
    const LubricationPairForces out = lubrication_pair(c, k, h, du, w_r, w_s);
    expect_vec_near(out.force_r, at_min.force_r, 0.0, "force at h < h_min");
    expect_vec_near(out.torque_r, at_min.torque_r, 0.0, "torque at h < h_min");
    expect_vec_near(out.torque_s, at_min.torque_s, 0.0, "torque at h < h_min");
  }
  // Linear in the velocities at h_min (the force stays a damping).
  const LubricationPairForces twice = lubrication_pair(c, k, 1e-9, 2.0 * du, 2.0 * w_r, 2.0 * w_s);
  expect_vec_near(twice.force_r, 2.0 * at_min.force_r, 1e-15 * max_abs(at_min.force_r), "linear");
  // Beyond h_max: nothing. Just inside: the full value (the resistances drop to zero at h_max).
  for (double h : {p.h_max, 1.01 * p.h_max, 1e-3}) {
    const LubricationPairForces out = lubrication_pair(c, k, h, du, w_r, w_s);
    EXPECT_EQ(max_abs(out.force_r) + max_abs(out.torque_r) + max_abs(out.torque_s), 0.0) << h;
  }
  const double h_in = 0.999999 * p.h_max;
  const LubricationPairForces in = lubrication_pair(c, k, h_in, du, {}, {});
  const LubricationResistances R = lubrication_resistances(p.a_s / p.a_r, 2 * h_in / (p.a_r + p.a_s));
  EXPECT_NEAR(-dot(in.force_r, k), 6 * pi * p.eta * p.a_r * R.X11A * dot(du, k),
              1e-12 * 6 * pi * p.eta * p.a_r * R.X11A * std::abs(dot(du, k)));
}

TEST(LubricationPair, RejectsUnphysicalConstants) {
  EXPECT_THROW(make_lubrication_pair_constants(0.0, 1e-6, 1e-3, 1e-9, 1e-8), std::invalid_argument);
  EXPECT_THROW(make_lubrication_pair_constants(1e-6, 1e-6, 0.0, 1e-9, 1e-8), std::invalid_argument);
  EXPECT_THROW(make_lubrication_pair_constants(1e-6, 1e-6, 1e-3, 0.0, 1e-8), std::invalid_argument);
  EXPECT_THROW(make_lubrication_pair_constants(1e-6, 1e-6, 1e-3, 1e-8, 1e-8), std::invalid_argument);
  EXPECT_THROW(make_lubrication_pair_constants(1e-6, 1e-6, 1e-3, 1e-9, 1.01e-6), std::invalid_argument);
  EXPECT_NO_THROW(make_lubrication_pair_constants(1e-6, 1e-6, 1e-3, 1e-9, 1e-6));
  EXPECT_THROW(make_lubrication_wall_constants(1e-6, 1e-3, 1e-9, 1.01e-6), std::invalid_argument);
  EXPECT_DOUBLE_EQ(default_outer_cutoff(4e-6, 6e-6), 0.25e-6);
  EXPECT_DOUBLE_EQ(default_wall_outer_cutoff(4e-6), 0.2e-6);
}

// ---------------------------------------------------------------------------------------------
// Sphere-wall limit.

TEST(LubricationWall, LogCoefficientsMatchGoldmanCoxBrenner) {
  // Cox & Brenner (1967): normal F = 6 pi eta a u (a/h + (1/5) ln(a/h) + O(1)).
  // Goldman, Cox & Brenner (1967), delta/a -> 0, translation U parallel to the wall:
  //   F = -6 pi eta a U [(8/15) ln(a/h) + O(1)], |T| = 8 pi eta a^2 U [(1/10) ln(a/h) + O(1)];
  // rotation Omega about an axis parallel to the wall:
  //   |F| = 6 pi eta a^2 Omega [(2/15) ln(a/h) + O(1)], T = -8 pi eta a^3 Omega [(2/5) ln(a/h) + O(1)].
  // Slopes in ln(1/xi) between two gaps remove the O(1) constants.
  const double x1 = 1e-4, x2 = 1e-2, dl = std::log(x2 / x1);
  const LubricationResistances r1 = wall_lubrication_resistances(x1);
  const LubricationResistances r2 = wall_lubrication_resistances(x2);
  EXPECT_NEAR((r1.X11A - 1.0 / x1) - (r2.X11A - 1.0 / x2), dl / 5.0, 1e-15 / x1);  // round-off of 1/x1
  EXPECT_NEAR((r1.Y11A - r2.Y11A) / dl, 8.0 / 15.0, 1e-14);
  EXPECT_NEAR(-(4.0 / 8.0) * (r1.Y11B - r2.Y11B) / dl, 1.0 / 10.0, 1e-14);  // 4 pi a^2 -> 8 pi a^2
  EXPECT_NEAR(-(4.0 / 6.0) * (r1.Y11B - r2.Y11B) / dl, 2.0 / 15.0, 1e-14);  // 4 pi a^2 -> 6 pi a^2
  EXPECT_NEAR((r1.Y11C - r2.Y11C) / dl, 2.0 / 5.0, 1e-14);

  // The evaluator, dimensional, with GCB's signs: sphere above a floor (k = -z), gap h.
  const double a = 3e-6, eta = 2e-3, h = 3e-9, U = 1e-3, Om = 200.0;
  const LubricationWallConstants c = make_lubrication_wall_constants(a, eta, 1e-9, 0.1e-6);
  const Vec3 k{0, 0, -1};
  const double L = std::log(a / h);
  const LubricationWallForces tr = lubrication_wall(c, k, h, {U, 0, 0}, {});
  EXPECT_NEAR(tr.force.x, -6 * pi * eta * a * U * (8.0 / 15.0) * L, 1e-13 * std::abs(tr.force.x));
  EXPECT_NEAR(tr.torque.y, 8 * pi * eta * a * a * U * (1.0 / 10.0) * L, 1e-13 * std::abs(tr.torque.y));
  const LubricationWallForces rot = lubrication_wall(c, k, h, {}, {0, Om, 0});
  EXPECT_NEAR(rot.force.x, 6 * pi * eta * a * a * Om * (2.0 / 15.0) * L, 1e-13 * std::abs(rot.force.x));
  EXPECT_NEAR(rot.torque.y, -8 * pi * eta * a * a * a * Om * (2.0 / 5.0) * L, 1e-13 * std::abs(rot.torque.y));
  // Physical signs: sliding over the floor in +x, the torque (+y) turns the sphere toward
  // rolling in +x; spinning as if rolling in +x (+y), the sphere is pushed along +x.
  EXPECT_GT(tr.torque.y, 0.0);
  EXPECT_GT(rot.force.x, 0.0);
  // Normal approach: Cox & Brenner's 1/xi + (1/5) ln(1/xi).
  const LubricationWallForces nrm = lubrication_wall(c, k, h, {0, 0, -U}, {});
  EXPECT_NEAR(nrm.force.z, 6 * pi * eta * a * U * (a / h + L / 5.0), 1e-13 * std::abs(nrm.force.z));
  // A sphere at rest under a wall moving +x is dragged along +x.
  const LubricationWallForces drag = lubrication_wall(c, k, h, {-U, 0, 0}, {});
  EXPECT_GT(drag.force.x, 0.0);
}

TEST(LubricationWall, IsTheLargeBetaLimitOfThePairForms) {
  // Pair evaluator with a_s = 1e8 a_r (s fixed, not rotating) against the wall evaluator, for
  // differences between two gaps (the pair forms carry an extra constant g2 ln((1+beta)/2),
  // divergent with beta, which the exact O(1) term absorbs).
  const double a = 2e-6, eta = 1e-3, beta = 1e8;
  const LubricationPairConstants cp =
      make_lubrication_pair_constants(a, beta * a, eta, 1e-10, 0.1e-6);
  const LubricationWallConstants cw = make_lubrication_wall_constants(a, eta, 1e-10, 0.1e-6);
  const Vec3 k{0, 0, 1}, du{3e-4, -1e-4, 2e-4}, w{50, -70, 30};
  const double h1 = 1e-9, h2 = 3e-8;
  const LubricationPairForces p1 = lubrication_pair(cp, k, h1, du, w, {});
  const LubricationPairForces p2 = lubrication_pair(cp, k, h2, du, w, {});
  const LubricationWallForces w1 = lubrication_wall(cw, k, h1, du, w);
  const LubricationWallForces w2 = lubrication_wall(cw, k, h2, du, w);
  const Vec3 dFp = p1.force_r - p2.force_r, dFw = w1.force - w2.force;
  const Vec3 dTp = p1.torque_r - p2.torque_r, dTw = w1.torque - w2.torque;
  expect_vec_near(dFp, dFw, 1e-7 * max_abs(dFw), "force difference");
  expect_vec_near(dTp, dTw, 1e-7 * max_abs(dTw), "torque difference");
}

TEST(LubricationWall, RegularisationCutoffAndDissipation) {
  const double a = 1e-6;
  const LubricationWallConstants c = make_lubrication_wall_constants(a, 1e-3, 2e-9, 0.05e-6);
  const Vec3 k{0, 0, 1}, du{1e-3, 2e-3, -3e-3}, w{100, -50, 20};
  const LubricationWallForces at_min = lubrication_wall(c, k, 2e-9, du, w);
  const LubricationWallForces inside = lubrication_wall(c, k, -1e-9, du, w);
  expect_vec_near(inside.force, at_min.force, 0.0, "regularised");
  const LubricationWallForces beyond = lubrication_wall(c, k, 0.05e-6, du, w);
  EXPECT_EQ(max_abs(beyond.force) + max_abs(beyond.torque), 0.0);
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 u = random_vec(rng, 1e-3), om = random_vec(rng, 1e3), kk = random_unit(rng);
    const LubricationWallForces out = lubrication_wall(c, kk, 1e-8, u, om);
    const double power = -(dot(out.force, u) + dot(out.torque, om));
    EXPECT_GE(power, -1e-12 * (max_abs(out.force) * 1e-3 + max_abs(out.torque) * 1e3));
  }
}

}  // namespace
}  // namespace slurry

namespace slurry {
namespace {

// The ulps between a and the reference b (both finite, same sign).
double ulps(double a, double b) {
  const double gap = std::nextafter(std::abs(b), std::numeric_limits<double>::infinity()) - std::abs(b);
  return std::abs(a - b) / gap;
}

}  // namespace

// ln(1/xi) of Eqs. (15)-(16): fast_math::log within 1 ulp of glibc's (itself correctly rounded in
// nearly all cases) over the gaps the kernel sees (xi from 1e-6 to 1) and far beyond, and libm's
// answer outside the normal positive numbers.
TEST(FastLog, WithinOneUlpOfLibm) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> decades(-300.0, 300.0), kernel(-6.0, 0.5);
  double worst = 0;
  for (int k = 0; k < 400000; ++k) {
    const double x = std::pow(10.0, k % 2 ? kernel(rng) : decades(rng));
    worst = std::max(worst, ulps(fast_math::log(x), std::log(x)));
  }
  EXPECT_LE(worst, 1.0);
  for (double x : {1.0, 2.0, 0.5, std::sqrt(0.5), std::nextafter(std::sqrt(0.5), 1.0), std::sqrt(2.0), 0x1p-1022,
                   std::numeric_limits<double>::max()})
    EXPECT_LE(ulps(fast_math::log(x), std::log(x)), 1.0) << x;
  EXPECT_EQ(fast_math::log(1.0), 0.0);
  EXPECT_EQ(fast_math::log(0.0), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(fast_math::log(-1.0)));
  EXPECT_TRUE(std::isnan(fast_math::log(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_EQ(fast_math::log(std::numeric_limits<double>::infinity()), std::numeric_limits<double>::infinity());
  EXPECT_EQ(fast_math::log(0x1p-1074), std::log(0x1p-1074));  // subnormal: libm's
}

// (-Wpsabi: a four-lane vector in a test compiled without AVX; nothing passes it across TUs.)
#pragma GCC diagnostic ignored "-Wpsabi"

// The packed kernel's log_lanes (two and four lanes): each lane bit-identical to the scalar log,
// also when a lane leaves the fast path (then every lane takes the scalar one).
TEST(FastLog, LanesBitIdenticalToScalar) {
  typedef double v4d __attribute__((vector_size(32)));
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> kernel(-6.0, 0.5);
  const double special[] = {0.0, -1.0, 0x1p-1074, std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::quiet_NaN()};
  const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (int k = 0; k < 100000; ++k) {
    double x[4];
    for (double& v : x) v = std::pow(10.0, kernel(rng));
    if (k % 1000 == 0) x[k / 1000 % 4] = special[k / 4000 % 5];
    const simd2::v2d e2 = fast_math::log_lanes(simd2::v2d{x[0], x[1]});
    const v4d e4 = fast_math::log_lanes(v4d{x[0], x[1], x[2], x[3]});
    for (int l = 0; l < 2; ++l) ASSERT_TRUE(same(e2[l], fast_math::log(x[l]))) << x[l];
    for (int l = 0; l < 4; ++l) ASSERT_TRUE(same(e4[l], fast_math::log(x[l]))) << x[l];
  }
}

}  // namespace slurry
