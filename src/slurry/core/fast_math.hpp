#pragma once
// Inline exp and log for the pair kernel: Eq. (35)'s exp(-(h - delta)/lambda_D) and the
// ln(1/xi) of Eqs. (15)-(16), once per pair per step.
//
// Why not libm: the call itself is cheap, but the x86-64 ABI keeps no SSE register across a
// call, so every live double of the pair loop is stored before and reloaded after each call
// (about 25-30 instructions per call in the pair pass), and glibc's log costs about 100
// instructions per call in the portable build (its wrapper plus the FMA variant). These are
// the textbook table-driven reductions (P. T. P. Tang, ACM TOMS 15 (1989) 144 for exp and
// 16 (1990) 378 for log): a short table, a small polynomial, no division, and no data-dependent
// branch for the arguments the kernels pass (anything outside the fast path goes to libm).
// Accuracy: within 2 ulp of the correctly rounded result (tests/unit/test_repulsion.cpp and
// test_lubrication.cpp compare against libm over the kernels' ranges and beyond). The results
// can differ from glibc's in the last bit, so a run is reproducible, but not bit-identical
// to one made with libm's exp and log.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

namespace slurry::fast_math {

namespace detail {

// exp: x = (32 m + j) ln2/32 + r, |r| <= ln2/64; exp(x) = 2^m 2^(j/32) exp(r).
inline constexpr int kExpBits = 5;
inline constexpr int kExpN = 1 << kExpBits;
// bits of 2^(j/32), less j << 47 so that adding the rounded k << 47 lands 2^m in the exponent.
struct ExpTable {
  std::array<std::uint64_t, kExpN> scale_bits{};
};
inline ExpTable make_exp_table() {
  ExpTable t;
  for (int j = 0; j < kExpN; ++j)
    t.scale_bits[j] = std::bit_cast<std::uint64_t>(std::exp2(static_cast<double>(j) / kExpN)) -
                      (static_cast<std::uint64_t>(j) << (52 - kExpBits));
  return t;
}
inline const ExpTable kExpTable = make_exp_table();

// log: x = 2^k z, z in [0.7070, 1.4142) split into 128 intervals of equal width in the bits
// (offset so that the interval boundaries include 1.0); z = c (1 + r) with c the interval's
// centre (c = 1 for the two intervals next to 1, so that log(x) near 1 is r's series alone),
// |r| < 2^-7: log(x) = k ln2 + ln c + log1p(r).
inline constexpr int kLogBits = 7;
inline constexpr std::uint64_t kLogOffset = 0x3fe6a00000000000ULL;  // about 0.70703
struct LogTable {
  std::array<double, 1 << kLogBits> c{}, inv_c{}, log_c{};
};
inline LogTable make_log_table() {
  LogTable t;
  for (int i = 0; i < (1 << kLogBits); ++i) {
    const std::uint64_t lo = kLogOffset + (static_cast<std::uint64_t>(i) << (52 - kLogBits));
    const std::uint64_t hi = lo + (std::uint64_t{1} << (52 - kLogBits));
    const double a = std::bit_cast<double>(lo), b = std::bit_cast<double>(hi);
    double c = 0.5 * (a + b);
    if (a == 1.0 || b == 1.0) c = 1.0;
    t.c[i] = c;
    t.inv_c[i] = 1.0 / c;
    t.log_c[i] = std::log(c);
  }
  return t;
}
inline const LogTable kLogTable = make_log_table();

}  // namespace detail

// e^x. Arguments beyond |x| = 700 (overflow, underflow, subnormal results), NaN and infinities
// go to std::exp.
inline double exp(double x) {
  if (!(std::abs(x) <= 700.0)) return std::exp(x);
  using namespace detail;
  constexpr double kInvLn2N = 0x1.71547652b82fep0 * kExpN;  // 32 / ln 2
  constexpr double kShift = 0x1.8p52;                       // rounds to an integer in the low bits
  // ln2/32 in two parts; the first has 17 trailing zero bits, so k * kLn2HiN is exact for
  // |k| < 2^17 (|x| <= 700 gives |k| < 32,400).
  constexpr double kLn2HiN = 0x1.62e42fefa0000p-1 / kExpN;
  constexpr double kLn2LoN = 0x1.cf79abc9e3b3ap-40 / kExpN;
  const double kd_shifted = x * kInvLn2N + kShift;
  const std::uint64_t ki = std::bit_cast<std::uint64_t>(kd_shifted);
  const double kd = kd_shifted - kShift;  // k = round(32 x / ln2), exactly
  const double r = (x - kd * kLn2HiN) - kd * kLn2LoN;
  // exp(r) - 1 to r^6/720 (|r| <= 0.0109: the next term is below 4e-18), in Estrin form.
  const double r2 = r * r;
  const double p = r + r2 * ((0.5 + r * (1.0 / 6.0)) + r2 * ((1.0 / 24.0 + r * (1.0 / 120.0)) + r2 * (1.0 / 720.0)));
  const std::uint64_t sbits = kExpTable.scale_bits[ki % kExpN] + (ki << (52 - kExpBits));
  const double scale = std::bit_cast<double>(sbits);  // 2^m 2^(j/32)
  return scale + scale * p;
}

// ln x. Zero, negative, subnormal, infinite and NaN arguments go to std::log.
inline double log(double x) {
  using namespace detail;
  const std::uint64_t ix = std::bit_cast<std::uint64_t>(x);
  // Positive, normal and finite: 0x0010... <= ix < 0x7ff0...
  if (ix - 0x0010000000000000ULL >= 0x7fe0000000000000ULL) return std::log(x);
  constexpr double kLn2Hi = 0x1.62e42fefa3800p-1;  // 11 trailing zeros: k * kLn2Hi is exact (|k| < 1100)
  constexpr double kLn2Lo = 0x1.ef35793c76730p-45;
  const std::uint64_t tmp = ix - kLogOffset;
  const std::int64_t k = static_cast<std::int64_t>(tmp) >> 52;  // arithmetic shift: the exponent of x / z
  const int i = static_cast<int>((tmp >> (52 - kLogBits)) % (1u << kLogBits));
  const double z = std::bit_cast<double>(ix - (tmp & (0xfffULL << 52)));
  // z - c is exact (z and c within a factor 2, Sterbenz); one rounding in the product.
  const double r = (z - kLogTable.c[i]) * kLogTable.inv_c[i];
  // log1p(r) to r^8/8 (|r| < 2^-7: the next term is below 2e-18 r).
  const double r2 = r * r;
  const double p = r + r2 * ((-0.5 + r * (1.0 / 3.0)) + r2 * ((-0.25 + r * 0.2) +
                                                               r2 * ((-1.0 / 6.0 + r * (1.0 / 7.0)) + r2 * -0.125)));
  const double kd = static_cast<double>(k);
  return (kd * kLn2Hi + kLogTable.log_c[i]) + (kd * kLn2Lo + p);
}

}  // namespace slurry::fast_math
