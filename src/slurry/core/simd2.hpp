#pragma once
// Two doubles per register (GCC/Clang vector extensions; SSE2 on x86-64, which every x86-64 CPU
// has): the packed pair kernel's narrowest width (interactions/pair_forces.cpp, namespace lanes2;
// the AVX2 and AVX-512 widths define their helpers there; docs/performance.md "Issue 7, fourth
// pass" and "seventh pass").
//
// Why this is bit-identical to the scalar code: each lane of `a + b`, `a * b`, `a / b` and
// `sqrt2(a)` is the same IEEE-754 double operation, correctly rounded, as the scalar one (addpd,
// mulpd, divpd, sqrtpd against addsd, mulsd, divsd, sqrtsd; likewise their VEX and EVEX forms). As
// long as the packed code writes the same expression tree as the scalar code (no reassociation,
// no fused multiply-add: pair_forces.cpp is built with -ffp-contract=off), every lane gets the
// scalar result bit for bit.
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#else
#include <cmath>
#endif

namespace slurry::simd2 {

typedef double v2d __attribute__((vector_size(16)));
typedef std::int64_t v2i __attribute__((vector_size(16)));   // lane masks: all ones or zero
typedef std::uint64_t v2u __attribute__((vector_size(16)));

inline v2d load(const double* p) {  // p 16-byte aligned
  v2d v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, v2d v) { std::memcpy(p, &v, sizeof v); }

// {a[idx[0]], a[idx[1]]}: one scalar load and one load into the upper half (movsd + movhpd).
inline v2d gather(const double* __restrict a, const std::uint32_t* idx) { return v2d{a[idx[0]], a[idx[1]]}; }

// x where the mask is set, +0.0 elsewhere.
inline v2d keep(v2d x, v2i m) { return (v2d)((v2i)x & m); }

// Bit l set when lane l's mask is set.
inline int lanes(v2i m) {
#if defined(__SSE2__)
  return _mm_movemask_pd((__m128d)m);
#else
  return (m[0] ? 1 : 0) | (m[1] ? 2 : 0);
#endif
}

inline v2d sqrt2(v2d x) {
#if defined(__SSE2__)
  return (v2d)_mm_sqrt_pd((__m128d)x);
#else
  return v2d{std::sqrt(x[0]), std::sqrt(x[1])};
#endif
}

}  // namespace slurry::simd2
