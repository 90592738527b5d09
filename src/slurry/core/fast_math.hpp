#pragma once
// Inline exp for the pair kernel: Eq. (35)'s exp(-(h - delta)/lambda_D), once per repelling pair
// per step.
//
// Why not libm: the call itself is cheap, but the x86-64 ABI keeps no SSE register across a
// call, so every live double of the pair loop is stored before and reloaded after each call
// (about 25-30 instructions per call in the pair pass). This is the textbook table-driven
// reduction (P. T. P. Tang, ACM TOMS 15 (1989) 144): a short table, a small polynomial, no
// division, and no data-dependent branch for the arguments the kernel passes (anything outside
// the fast path goes to libm). Accuracy: within 2 ulp of the correctly rounded result
// (tests/unit/test_repulsion.cpp compares against libm over the kernel's range and beyond). The
// results can differ from glibc's in the last bit, so a run is reproducible, but not
// bit-identical to one made with libm's exp. (A table-driven log of the same kind, for
// lubrication's ln(1/xi), cut instructions but was slower than glibc's FMA log in wall time:
// docs/performance.md, issue 7, second pass.)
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

}  // namespace detail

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

// exp() of the lanes of a GCC vector of doubles (two for SSE2, four for the AVX2 kernel) for the
// packed pair kernel: the same operations in the same order, lane by lane, so each lane is bit-
// identical to exp() (tests/unit/test_repulsion.cpp). If a lane is outside the fast path, every
// lane goes through exp(). Always inlined, so that it is compiled for its caller's instruction set
// (interactions/packed_block.inc under the AVX2 target).
//
// (-Wpsabi: a four-lane V is passed in a YMM register only where AVX is on, which changes the ABI
// of an out-of-line copy; there is none, the function is always inlined.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
template <class V>
[[gnu::always_inline]] inline V exp_lanes(V x) {
  using namespace detail;
  constexpr int kW = sizeof(V) / sizeof(double);
  using U = typename LaneInts<kW>::U;
  using I = typename LaneInts<kW>::I;
  const V ax = (V)((U)x & 0x7fffffffffffffffull);  // |x|: the sign bit cleared
  const I fast = ax <= 700.0;                       // NaN compares false
  std::int64_t all = -1;
  for (int l = 0; l < kW; ++l) all &= fast[l];
  if (!all) {
    V e;
    for (int l = 0; l < kW; ++l) e[l] = exp(x[l]);
    return e;
  }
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
#pragma GCC diagnostic pop

}  // namespace slurry::fast_math
