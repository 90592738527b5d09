#pragma once
// Inline natural log and exp for the pair kernel: lubrication needs one ln(1/xi) and repulsion
// one exp(-(h - delta)/lambda_D) per pair per step, and libm's versions are out-of-line calls
// of about 50 instructions each (callgrind, glibc 2.36), a tenth of a lubricated pair's cost.
// These are plain range reduction + truncated Taylor series, written for the arguments the
// kernels give them (positive normal numbers for the log, |x| < 700 for exp); no special
// values (0, inf, NaN, subnormals) are handled. Accuracy: a few ulp, relative error below 1e-15
// (tests/unit/test_fast_math.cpp checks them against std::log and std::exp over and beyond the
// kernels' ranges). Same results on every x86-64 build without FMA contraction.
#include <bit>
#include <cstdint>

namespace slurry {

// ln x for a positive normal x. x = 2^e m with m in [sqrt(1/2), sqrt(2)); ln x = e ln 2 + ln m,
// ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| <= 3 - 2 sqrt(2) = 0.1716, so s^2 <= 0.0295 and the
// odd series 2 (s + s^3/3 + ... + s^19/19) is truncated at 2 s^21/21 < 3e-17 of ln m.
inline double fast_log(double x) {
  constexpr std::uint64_t kSqrtHalfBits = 0x3FE6A09E667F3BCDull;  // the bits of sqrt(1/2)
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  // For positive doubles the bit pattern grows with the value, one exponent step per 2^52, so
  // this is e = floor(log2(x / sqrt(1/2))) (arithmetic shift of a signed difference).
  const std::int64_t e = static_cast<std::int64_t>(bits - kSqrtHalfBits) >> 52;
  const double m = std::bit_cast<double>(bits - (static_cast<std::uint64_t>(e) << 52));
  const double f = m - 1.0;  // exact (Sterbenz: m within a factor 2 of 1)
  const double s = f / (2.0 + f);
  const double z = s * s;
  // 1 + z/3 + z^2/5 + ... + z^9/19 (Horner).
  double p = 1.0 / 19;
  p = p * z + 1.0 / 17;
  p = p * z + 1.0 / 15;
  p = p * z + 1.0 / 13;
  p = p * z + 1.0 / 11;
  p = p * z + 1.0 / 9;
  p = p * z + 1.0 / 7;
  p = p * z + 1.0 / 5;
  p = p * z + 1.0 / 3;
  const double log_m = 2.0 * s + 2.0 * s * (z * p);  // 2 s (1 + z p(z)), the small part added last
  // ln 2 split so that e * kLn2Hi is exact for |e| < 2^11 (kLn2Hi has 11 trailing zero bits).
  constexpr double kLn2Hi = 0x1.62e42fefa3800p-1, kLn2Lo = 0x1.ef35793c76730p-45;
  const double ed = static_cast<double>(e);
  return ed * kLn2Hi + (log_m + ed * kLn2Lo);
}

// e^x for |x| < 700. x = n ln 2 + r with n = round(x / ln 2), |r| <= ln2/2 = 0.347; e^r by its
// Taylor series to r^13/13! (truncation r^14/14! < 5e-18); e^x = 2^n e^r by adding n to the
// exponent bits.
inline double fast_exp(double x) {
  constexpr double kInvLn2 = 0x1.71547652b82fep0;
  constexpr double kLn2Hi = 0x1.62e42fefa3800p-1, kLn2Lo = 0x1.ef35793c76730p-45;
  // Round to nearest by the 1.5 * 2^52 shifter: its ulp is 1, so the sum's low bits are n.
  constexpr double kShifter = 0x1.8p52;
  const double t = x * kInvLn2 + kShifter;
  const double nd = t - kShifter;  // n as a double, exact
  const std::int64_t n = static_cast<std::int64_t>(std::bit_cast<std::uint64_t>(t) - std::bit_cast<std::uint64_t>(kShifter));
  const double r = (x - nd * kLn2Hi) - nd * kLn2Lo;  // nd * kLn2Hi exact for |n| < 2^11
  // 1 + r + r^2/2! + ... + r^13/13! (Horner), the 1 added last.
  double p = 1.0 / 6227020800.0;           // 1/13!
  p = p * r + 1.0 / 479001600.0;           // 1/12!
  p = p * r + 1.0 / 39916800.0;            // 1/11!
  p = p * r + 1.0 / 3628800.0;             // 1/10!
  p = p * r + 1.0 / 362880.0;              // 1/9!
  p = p * r + 1.0 / 40320.0;               // 1/8!
  p = p * r + 1.0 / 5040.0;                // 1/7!
  p = p * r + 1.0 / 720.0;                 // 1/6!
  p = p * r + 1.0 / 120.0;                 // 1/5!
  p = p * r + 1.0 / 24.0;                  // 1/4!
  p = p * r + 1.0 / 6.0;                   // 1/3!
  p = p * r + 0.5;                         // 1/2!
  const double er = 1.0 + (r + r * (r * p));
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(er) + (static_cast<std::uint64_t>(n) << 52));
}

}  // namespace slurry
