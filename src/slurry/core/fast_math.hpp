#pragma once
// Inline exp and log for the pair kernel: Eq. (35)'s exp(-(h - delta)/lambda_D), once per
// repelling pair per step, and Eqs. (15)-(16)'s ln(1/xi), once per lubricated pair per step.
//
// Why not libm: the call itself is cheap, but the x86-64 ABI keeps no SSE register across a
// call, so every live double of the pair loop is stored before and reloaded after each call
// (about 25-30 instructions per call in the pair pass), and a call is one lane at a time where
// the packed kernel has two or four. exp is the textbook table-driven reduction (P. T. P. Tang,
// ACM TOMS 15 (1989) 144): a short table, a small polynomial, no division, and no data-dependent
// branch for the arguments the kernel passes (anything outside the fast path goes to libm).
// Accuracy: within 2 ulp of the correctly rounded result (tests/unit/test_repulsion.cpp compares
// against libm over the kernel's range and beyond). log is the classic reduction to
// [sqrt(1/2), sqrt(2)) with the atanh series in s = f / (2 + f) (fdlibm's e_log.c, Sun
// Microsystems 1993: its minimax coefficients Lg1-Lg7, our code): no table, one division, under
// 1 ulp (tests/unit/test_lubrication.cpp). The scalar log had fewer instructions but was slower
// in wall time than glibc's FMA log one lane at a time (docs/performance.md, issue 7, second
// pass); four lanes per division pay (seventh pass). The results can differ from glibc's in the
// last bit, so a run is reproducible, but not bit-identical to one made with libm.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>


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

// The reduction's constants (shared by exp and exp_lanes, which must do the same operations).
inline constexpr double kInvLn2N = 0x1.71547652b82fep0 * kExpN;  // 32 / ln 2
inline constexpr double kShift = 0x1.8p52;                       // rounds to an integer in the low bits
// ln2/32 in two parts; the first has 17 trailing zero bits, so k * kLn2HiN is exact for
// |k| < 2^17 (|x| <= 700 gives |k| < 32,400).
inline constexpr double kLn2HiN = 0x1.62e42fefa0000p-1 / kExpN;
inline constexpr double kLn2LoN = 0x1.cf79abc9e3b3ap-40 / kExpN;

// The integer vectors beside kW doubles (a vector_size that depends on a template parameter is
// not one GCC accepts in a typedef).
template <int kW>
struct LaneInts;
template <>
struct LaneInts<2> {
  typedef std::uint64_t U __attribute__((vector_size(16)));
  typedef std::int64_t I __attribute__((vector_size(16)));
};
template <>
struct LaneInts<4> {
  typedef std::uint64_t U __attribute__((vector_size(32)));
  typedef std::int64_t I __attribute__((vector_size(32)));
};
template <>
struct LaneInts<8> {
  typedef std::uint64_t U __attribute__((vector_size(64)));
  typedef std::int64_t I __attribute__((vector_size(64)));
};

// log: x = 2^k m, m in [sqrt(1/2), sqrt(2)), f = m - 1 (exact), s = f / (2 + f);
// ln(1 + f) = f - f^2/2 + s (f^2/2 + R(s^2)), R the minimax polynomial of fdlibm's e_log.c.
// k comes from the bits of x less those of sqrt(1/2), biased by 1024 in the exponent field so that
// a logical shift gives it (AVX2 has no 64-bit arithmetic shift); the double of an integer kb <
// 2^52 is the bits of 2^52 + kb less 2^52.
inline constexpr std::uint64_t kSqrtHalfBits = 0x3fe6a09e667f3bcdull;  // sqrt(1/2)
inline constexpr std::uint64_t kBias = 1024ull << 52;
inline constexpr std::uint64_t kTwo52Bits = 0x4330000000000000ull;  // 2^52
inline constexpr double kTwo52Bias = 0x1p52 + 1024.0;
inline constexpr double kLg1 = 6.666666666666735130e-01, kLg2 = 3.999999999940941908e-01,
                        kLg3 = 2.857142874366239149e-01, kLg4 = 2.222219843214978396e-01,
                        kLg5 = 1.818357216161805012e-01, kLg6 = 1.531383769920937332e-01,
                        kLg7 = 1.479819860511658591e-01;
// ln 2 in two parts; the first has 32 trailing zero bits, so k * kLn2Hi is exact (|k| < 1100).
inline constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
inline constexpr double kMinNormal = 0x1p-1022;

}  // namespace detail

// ln x. Zero, negative, subnormal, infinite and NaN arguments go to std::log.
inline double log(double x) {
  if (!(x >= detail::kMinNormal && x <= std::numeric_limits<double>::max())) return std::log(x);
  using namespace detail;
  const std::uint64_t u = std::bit_cast<std::uint64_t>(x);
  const std::uint64_t kb = (u - kSqrtHalfBits + kBias) >> 52;  // k + 1024: x / 2^k in [sqrt(1/2), sqrt(2))
  const double m = std::bit_cast<double>(u - ((kb << 52) - kBias));
  const double kd = std::bit_cast<double>(kTwo52Bits + kb) - kTwo52Bias;
  const double f = m - 1.0;
  const double s = f / (2.0 + f);
  const double z = s * s, w = z * z;
  const double r = z * (kLg1 + w * (kLg3 + w * (kLg5 + w * kLg7))) + w * (kLg2 + w * (kLg4 + w * kLg6));
  const double hfsq = 0.5 * f * f;
  return kd * kLn2Hi - ((hfsq - (s * (hfsq + r) + kd * kLn2Lo)) - f);
}

// e^x. Arguments beyond |x| = 700 (overflow, underflow, subnormal results), NaN and infinities
// go to std::exp.
inline double exp(double x) {
  if (!(std::abs(x) <= 700.0)) return std::exp(x);
  using namespace detail;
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

// exp() of the lanes of a GCC vector of doubles (two for SSE2, four for AVX2, eight for AVX-512)
// for the packed pair kernel: the same operations in the same order, lane by lane, so each lane is bit-
// identical to exp() (tests/unit/test_repulsion.cpp). If a lane is outside the fast path, every
// lane goes through exp(). Always inlined, so that it is compiled for its caller's instruction set
// (interactions/packed_block.inc under the AVX2 or AVX-512 target).
//
// (-Wpsabi: a four-lane V is passed in a YMM register only where AVX is on, which changes the ABI
// of an out-of-line copy; there is none, the function is always inlined.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
namespace detail {
// The lanes' shared way off the fast path: unless every lane of `fast` is set, out = scalar(x)
// lane by lane and true (the caller returns it).
template <class I, class V, class F>
[[gnu::always_inline]] inline bool scalar_unless_all(I fast, V x, F scalar, V& out) {
  constexpr int kW = sizeof(V) / sizeof(double);
  std::int64_t all = -1;
  for (int l = 0; l < kW; ++l) all &= fast[l];
  if (all) return false;
  for (int l = 0; l < kW; ++l) out[l] = scalar(x[l]);
  return true;
}
}  // namespace detail

template <class V>
[[gnu::always_inline]] inline V exp_lanes(V x) {
  using namespace detail;
  constexpr int kW = sizeof(V) / sizeof(double);
  using U = typename LaneInts<kW>::U;
  const V ax = (V)((U)x & 0x7fffffffffffffffull);  // |x|: the sign bit cleared
  V slow;
  if (detail::scalar_unless_all(ax <= 700.0, x, [](double v) { return exp(v); }, slow)) return slow;  // NaN: false
  const V kd_shifted = x * kInvLn2N + kShift;
  const U ki = (U)kd_shifted;
  const V kd = kd_shifted - kShift;
  const V r = (x - kd * kLn2HiN) - kd * kLn2LoN;
  const V r2 = r * r;
  const V p = r + r2 * ((0.5 + r * (1.0 / 6.0)) + r2 * ((1.0 / 24.0 + r * (1.0 / 120.0)) + r2 * (1.0 / 720.0)));
  U sbits;
  for (int l = 0; l < kW; ++l) sbits[l] = kExpTable.scale_bits[ki[l] % kExpN];
  sbits += ki << (52 - kExpBits);
  const V scale = (V)sbits;
  return scale + scale * p;
}

// log() of the lanes, as exp_lanes: the same operations lane by lane (bit-identical to log()).
template <class V>
[[gnu::always_inline]] inline V log_lanes(V x) {
  using namespace detail;
  constexpr int kW = sizeof(V) / sizeof(double);
  using U = typename LaneInts<kW>::U;
  using I = typename LaneInts<kW>::I;
  const I fast = (x >= kMinNormal) & (x <= std::numeric_limits<double>::max());  // NaN compares false
  V slow;
  if (detail::scalar_unless_all(fast, x, [](double v) { return log(v); }, slow)) return slow;
  const U u = (U)x;
  const U kb = (u - kSqrtHalfBits + kBias) >> 52;
  const V m = (V)(u - ((kb << 52) - kBias));
  const V kd = (V)(kTwo52Bits + kb) - kTwo52Bias;
  const V f = m - 1.0;
  const V s = f / (2.0 + f);
  const V z = s * s, w = z * z;
  const V r = z * (kLg1 + w * (kLg3 + w * (kLg5 + w * kLg7))) + w * (kLg2 + w * (kLg4 + w * kLg6));
  const V hfsq = 0.5 * f * f;
  return kd * kLn2Hi - ((hfsq - (s * (hfsq + r) + kd * kLn2Lo)) - f);
}
#pragma GCC diagnostic pop

}  // namespace slurry::fast_math
