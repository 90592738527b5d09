#include "slurry/core/parallel.hpp"
#include "slurry/interactions/pair_forces.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

// The four-lane kernel needs GCC's target pragma and x86-64 (core/simd2.hpp covers the rest).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SLURRY_PACKED_AVX2 1
#include <immintrin.h>
// GCC notes that a default-target copy of a function taking a four-lane vector would pass it
// differently from an AVX one: the kernel's helpers are inlined into the AVX2 kernel, no copy is
// called across that boundary.
#pragma GCC diagnostic ignored "-Wpsabi"
#else
#define SLURRY_PACKED_AVX2 0
#endif

#include "slurry/core/simd2.hpp"
#include "slurry/core/error.hpp"
#include "slurry/interactions/contact.hpp"
#include "slurry/interactions/lubrication.hpp"
#include "slurry/interactions/repulsion.hpp"

namespace slurry {
namespace {

inline void add_virial(Tensor3& t, const Vec3& d, const Vec3& f) {
  const double dv[3] = {d.x, d.y, d.z}, fv[3] = {f.x, f.y, f.z};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t(i, j) += dv[i] * fv[j];
}

// The list's per-pair contact history as raw pointers for the loop (see pair_pass).
struct PairHistory {
  double* __restrict sx;
  double* __restrict sy;
  double* __restrict sz;
  std::uint8_t* __restrict touching;
};

// A pair that is not in contact (any more): its tangential spring resets (Eq. 28's delta^t is
// incremental from the start of each contact).
inline void release_history(const PairHistory& hist, std::uint32_t q) {
  if (hist.touching[q]) {
    hist.sx[q] = hist.sy[q] = hist.sz[q] = 0.0;
    hist.touching[q] = 0;
  }
}

// ---------------------------------------------------------------------------------------------
// The packed pass: 2, 4 or 8 pairs at a time (docs/performance.md, "Issue 7, fourth pass" and
// "seventh pass").
//
// The one-loop pass below evaluates each pair in reach as soon as it is screened; since session 9
// only the sampled steps use it (their stress tallies), every other step the packed pass. For the
// lubricated, repulsive systems nearly every pair in reach needs Eqs. (15)-(16) and (35), a few
// hundred scalar operations with far more live doubles than the 16 SSE registers. The packed pass
// splits the work of a block of rows into stages:
//   1. screen the listed pairs, collecting the ones in reach (with d, |d|^2 and the image) into
//      a PairBlock;
//   2-4. packed, kW pairs per register (interactions/packed_block.inc, at the widest width the CPU
//      has): k = d/|d|, the gap h, the regularised gap hr and v_rel; ln(1/xi) (log_lanes); (4a)
//      lubrication (Eqs. 15-16), then (4b) contact (Eqs. 26-31, contact_lanes, the history of the
//      touching lanes gathered and written back) and repulsion (Eq. 35, exp_lanes), each added to
//      the pair's force where its lane's cut-off test holds, in the one loop's order;
//   5. scalar: the forces are summed into the particles in the original pair order, with each
//      row's sum added at the row's end, as the one-loop pass does.
// Every lane does the one-loop pass's operations in the same order (core/simd2.hpp; this file is
// built with -ffp-contract=off), and a contribution a lane does not have is added as +0.0, which
// leaves a sum unchanged: the sums start at +0.0 and a sum of doubles is -0.0 only if both terms
// are. So the forces, and with them the trajectories, are bit-identical to the one-loop pass (which
// the sampling steps, with their stress tallies, still use) at every width.

// The one-loop pass's software prefetch of the partners' positions pays once the positions
// outgrow a core's L2 cache (docs/performance.md, "Linear cost and memory": 10-30% of the pair
// pass at 1e6 particles); below that its check and three prefetches are 6 of the screening's ~50
// instructions per listed pair for nothing (granular, 4,000 particles). 3 x 8 B x 32,768 = 768 KiB.
inline bool prefetch_pays(std::size_t rows) { return rows > 32768; }

// The constants of the ordered species pairs as the packed stages read them: one array per
// constant, indexed by the pair's kind 2 r + s, so that a register of kW lanes' constants is one
// gather (SSE2) or one permutation of the array (AVX2). A pair without repulsion or lubrication
// gets the cut-off -inf, so that the cut-off test (h < cut) is also the switch.
struct KindTable {
  alignas(32) double contact_gap[4], k_n[4], gamma_n[4], k_t[4], friction[4];
  alignas(32) double rep_cut[4], rep_delta[4], rep_inv_debye[4], rep_F0[4];
  alignas(32) double lub_cut[4], inner[4], xi_per_gap[4], normal_inv_h[4], normal_log[4], tangential[4];
  alignas(32) double coupling_rr[4], coupling_rs[4], rotation_rr[4], rotation_rs[4], rotation_ss[4];
};

inline KindTable kind_table(const InteractionModel& model) {
  constexpr double kNever = -std::numeric_limits<double>::infinity();
  KindTable t;
  for (int r = 0; r < 2; ++r)
    for (int s = 0; s < 2; ++s) {
      const int k = 2 * r + s;
      const PairConstants& c = model.pair[r][s];
      const LubricationPairConstants& l = c.lub_pair;
      t.contact_gap[k] = c.contact_gap;
      t.k_n[k] = c.k_n;
      t.gamma_n[k] = c.gamma_n;
      t.k_t[k] = c.k_t;
      t.friction[k] = c.friction;
      t.rep_cut[k] = c.repulsion ? c.rep.h_cut : kNever;
      t.rep_delta[k] = c.rep.delta;
      t.rep_inv_debye[k] = c.rep.inv_debye_length;
      t.rep_F0[k] = c.rep.F0;
      t.lub_cut[k] = c.lubrication ? l.outer_cutoff : kNever;
      t.inner[k] = l.inner_cutoff;
      t.xi_per_gap[k] = l.xi_per_gap;
      t.normal_inv_h[k] = l.normal_inv_h;
      t.normal_log[k] = l.normal_log;
      t.tangential[k] = l.tangential;
      t.coupling_rr[k] = l.coupling_rr;
      t.coupling_rs[k] = l.coupling_rs;
      t.rotation_rr[k] = l.rotation_rr;
      t.rotation_rs[k] = l.rotation_rs;
      t.rotation_ss[k] = l.rotation_ss;
    }
  return t;
}

// The pairs in reach of a block of rows, structure of arrays (one pad lane for an odd count).
constexpr int kBlockPairs = 64;
struct PairBlock {
  static constexpr int kCap = kBlockPairs + 7;  // up to seven pad lanes (eight lanes per register)
  alignas(64) double dx[kCap], dy[kCap], dz[kCap], dist2[kCap], zs[kCap];
  alignas(64) double kx[kCap], ky[kCap], kz[kCap], vx[kCap], vy[kCap], vz[kCap];
  alignas(64) double h[kCap], hr[kCap], log_term[kCap];
  alignas(64) double f_x[kCap], f_y[kCap], f_z[kCap];
  alignas(64) double tr_x[kCap], tr_y[kCap], tr_z[kCap];
  alignas(64) double ts_x[kCap], ts_y[kCap], ts_z[kCap];
  std::uint32_t q[kCap], i[kCap], j[kCap], kind[kCap];
  std::uint32_t row_i[kBlockPairs], row_end[kBlockPairs];  // rows complete in this block
  int count = 0, rows = 0;
  Vec3 acc_f, acc_t;  // the sums of the row still open (a row may span two blocks)
};

// The thread's rows of p.f / p.t are zeroed just ahead of the first write to them, not all at
// the start of the pass: at 1e6 particles six arrays of 8 MB each, zeroed up front, were evicted
// to memory before the pass wrote them again, and read back from it (docs/performance.md,
// "Linear cost and memory", session 9). A row's force is written at the row's end and a partner's
// when a pair is in reach; both call `ready`, which zeroes the rows up to that index (at least
// kChunk at a time). Partners lie a few cell planes ahead in memory order (sorted by cell), so the
// zeroed lines are still cached when the pass reaches them. `finish` zeroes the rest before the
// other threads' shares and the walls are added. Every force still starts at +0.0 and takes the
// same additions in the same order: the same bits.
struct ForceZeroing {
  static constexpr std::size_t kChunk = 512;
  double* f[6];
  std::size_t next, end;  // [next, end): this thread's rows not zeroed yet
  void zero_to(std::size_t to) {
    for (double* a : f) std::fill(a + next, a + to, 0.0);
    next = to;
  }
  // Row or partner j (in [row_lo, end)) is about to be written.
  void ready(std::size_t j) {
    if (j >= next) [[unlikely]] zero_to(std::min(end, std::max(j + 1, next + kChunk)));
  }
  void finish() { zero_to(end); }
};

// Everything the packed stages read, once per pass and thread.
struct PackedPass {
  const double* __restrict px;
  const double* __restrict py;
  const double* __restrict pz;
  const double* __restrict pvx;
  const double* __restrict pvy;
  const double* __restrict pvz;
  const double* __restrict pwx;
  const double* __restrict pwy;
  const double* __restrict pwz;
  const double* __restrict radius;
  double* __restrict fx;
  double* __restrict fy;
  double* __restrict fz;
  double* __restrict tx;
  double* __restrict ty;
  double* __restrict tz;
  const std::int32_t* __restrict slot;  // team: the foreign slot of each pair (or null)
  double* __restrict ff;                // team: this thread's foreign buffer
  ForceZeroing* zero;                   // this thread's rows of p.f / p.t, zeroed on the way
  PairHistory hist;
  const KindTable* kinds;
  const InteractionModel* model;
  const Vec3* flow_u;                   // resolved fluid (null otherwise)
  const Vec3* flow_w;
  double le_velocity, lub_shear, omega_flow_y, dt;
  int lanes;                            // packed_pair_lanes(): 2 or 4 pairs per register
};

// Stages 2 to 4 (interactions/packed_block.inc), once per register width. The lane vocabulary
// the kernel is written in, for two lanes (SSE2, every x86-64 CPU) and four (AVX2, chosen at run
// time: packed_pair_lanes). Same operations lane by lane at both widths: the same bits.
namespace lanes2 {
constexpr int kW = 2, kAllLanes = 3;
using vd = simd2::v2d;
using vi = simd2::v2i;
using simd2::gather;
using simd2::keep;
using simd2::lanes;
using simd2::load;
using simd2::store;
inline vd sqrt_lanes(vd x) { return simd2::sqrt2(x); }
inline vd gather_member(const Vec3* a, const std::uint32_t* idx, double Vec3::*m) {
  return vd{a[idx[0]].*m, a[idx[1]].*m};
}
struct KindLanes {
  std::uint32_t k0, k1;
};
inline KindLanes kind_lanes(const std::uint32_t* kind) { return {kind[0], kind[1]}; }
inline vd kinds(const double* table, KindLanes k) { return vd{table[k.k0], table[k.k1]}; }
#include "slurry/interactions/packed_block.inc"
}  // namespace lanes2

#if SLURRY_PACKED_AVX2
#pragma GCC push_options
#pragma GCC target("avx2")  // not "fma": a fused multiply-add would round differently from SSE2
namespace lanes4 {
constexpr int kW = 4, kAllLanes = 15;
typedef double vd __attribute__((vector_size(32)));
typedef std::int64_t vi __attribute__((vector_size(32)));
inline vd load(const double* p) { return _mm256_load_pd(p); }  // p 32-byte aligned
inline void store(double* p, vd v) { _mm256_store_pd(p, v); }
inline vd keep(vd x, vi m) { return (vd)((vi)x & m); }
inline int lanes(vi m) { return _mm256_movemask_pd((__m256d)m); }
inline vd sqrt_lanes(vd x) { return _mm256_sqrt_pd(x); }
inline vd gather(const double* __restrict a, const std::uint32_t* idx) {
  return vd{a[idx[0]], a[idx[1]], a[idx[2]], a[idx[3]]};
}
inline vd gather_member(const Vec3* a, const std::uint32_t* idx, double Vec3::*m) {
  return vd{a[idx[0]].*m, a[idx[1]].*m, a[idx[2]].*m, a[idx[3]].*m};
}
// The permutation of a table's four doubles that picks each lane's kind: the 32-bit halves 2k
// and 2k + 1 of double k (one vpermd per constant).
using KindLanes = __m256i;
inline KindLanes kind_lanes(const std::uint32_t* kind) {
  const __m256i k = _mm256_cvtepu32_epi64(_mm_loadu_si128(reinterpret_cast<const __m128i*>(kind)));
  const __m256i lo = _mm256_add_epi64(k, k);
  return _mm256_or_si256(lo, _mm256_slli_epi64(_mm256_add_epi64(lo, _mm256_set1_epi64x(1)), 32));
}
inline vd kinds(const double* table, KindLanes k) {
  return (vd)_mm256_permutevar8x32_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(table)), k);
}
#include "slurry/interactions/packed_block.inc"
}  // namespace lanes4
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC diagnostic push
// GCC 12's AVX-512 intrinsics start their results from _mm512_undefined_*(), which
// -Wmaybe-uninitialized (and at -O1 -Wuninitialized) reports wherever they are inlined.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC target("avx512f,avx512dq")  // AVX-512F has fused multiply-adds: this file is built
                                        // with -ffp-contract=off (CMakeLists.txt), so none is formed
namespace lanes8 {
constexpr int kW = 8, kAllLanes = 255;
typedef double vd __attribute__((vector_size(64)));
typedef std::int64_t vi __attribute__((vector_size(64)));
inline vd load(const double* p) { return _mm512_load_pd(p); }  // p 64-byte aligned
inline void store(double* p, vd v) { _mm512_store_pd(p, v); }
inline vd keep(vd x, vi m) { return (vd)((vi)x & m); }
inline int lanes(vi m) { return _mm512_movepi64_mask((__m512i)m); }
inline vd sqrt_lanes(vd x) { return _mm512_sqrt_pd(x); }
// Eight scalar loads and inserts: faster here than vgatherdpd (suspension-le 7.2-8.2e6 against
// 6.9-7.5e6 particle-steps/s, alternated on one CPU).
inline vd gather(const double* __restrict a, const std::uint32_t* idx) {
  return vd{a[idx[0]], a[idx[1]], a[idx[2]], a[idx[3]], a[idx[4]], a[idx[5]], a[idx[6]], a[idx[7]]};
}
inline vd gather_member(const Vec3* a, const std::uint32_t* idx, double Vec3::*m) {
  return vd{a[idx[0]].*m, a[idx[1]].*m, a[idx[2]].*m, a[idx[3]].*m,
            a[idx[4]].*m, a[idx[5]].*m, a[idx[6]].*m, a[idx[7]].*m};
}
// The lanes' kinds as 64-bit indices into a table's four doubles (vpermpd).
using KindLanes = __m512i;
inline KindLanes kind_lanes(const std::uint32_t* kind) {
  return _mm512_cvtepu32_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(kind)));
}
inline vd kinds(const double* table, KindLanes k) {
  return _mm512_permutexvar_pd(k, _mm512_zextpd256_pd512(_mm256_load_pd(table)));
}
#include "slurry/interactions/packed_block.inc"
}  // namespace lanes8
#pragma GCC diagnostic pop
#pragma GCC pop_options
#endif

// Stage 5: the block's forces into the particles, in the one-loop pass's order. (Local
// pointers and sums: through `b` and `s` the compiler would store the row's sums back and reload
// the arrays' pointers after every store to a force array, which might alias them.)
inline void scatter_block(PairBlock& b, const PackedPass& s) {
  double* __restrict fx = s.fx;
  double* __restrict fy = s.fy;
  double* __restrict fz = s.fz;
  double* __restrict tx = s.tx;
  double* __restrict ty = s.ty;
  double* __restrict tz = s.tz;
  const std::int32_t* __restrict slot = s.slot;
  double* __restrict ff = s.ff;
  ForceZeroing& zero = *s.zero;
  double afx = b.acc_f.x, afy = b.acc_f.y, afz = b.acc_f.z, atx = b.acc_t.x, aty = b.acc_t.y, atz = b.acc_t.z;
  int p = 0;
  const int n = b.count;
  for (int r = 0; r <= b.rows; ++r) {
    const int end = r < b.rows ? static_cast<int>(b.row_end[r]) : n;  // past the last row: the open one
    for (; p < end; ++p) {
      afx += b.f_x[p]; afy += b.f_y[p]; afz += b.f_z[p];
      atx += b.tr_x[p]; aty += b.tr_y[p]; atz += b.tr_z[p];
      if (slot && slot[b.q[p]] >= 0) {  // a partner of another thread's block
        double* f6 = ff + 6 * static_cast<std::size_t>(slot[b.q[p]]);
        f6[0] -= b.f_x[p]; f6[1] -= b.f_y[p]; f6[2] -= b.f_z[p];
        f6[3] += b.ts_x[p]; f6[4] += b.ts_y[p]; f6[5] += b.ts_z[p];
        continue;
      }
      const std::uint32_t j = b.j[p];
      zero.ready(j);
      fx[j] -= b.f_x[p]; fy[j] -= b.f_y[p]; fz[j] -= b.f_z[p];
      tx[j] += b.ts_x[p]; ty[j] += b.ts_y[p]; tz[j] += b.ts_z[p];
    }
    if (r == b.rows) break;
    const std::uint32_t i = b.row_i[r];
    zero.ready(i);
    fx[i] += afx; fy[i] += afy; fz[i] += afz;
    tx[i] += atx; ty[i] += aty; tz[i] += atz;
    afx = afy = afz = atx = aty = atz = 0.0;
  }
  b.acc_f = {afx, afy, afz};  // the open row's sums, for the next block
  b.acc_t = {atx, aty, atz};
  b.count = 0;
  b.rows = 0;
}

// Not inlined: inside the screening loop, the evaluation's and the scatter's registers made the
// compiler spill the loop's own (partner, positions, bounds) for every listed pair.
__attribute__((noinline)) void flush_block(PairBlock& b, const PackedPass& s) {
  if (b.count == 0) return;
#if SLURRY_PACKED_AVX2
  if (s.lanes == 8) lanes8::evaluate_block(b, s);
  else if (s.lanes == 4) lanes4::evaluate_block(b, s);
  else lanes2::evaluate_block(b, s);
#else
  lanes2::evaluate_block(b, s);
#endif
  scatter_block(b, s);
}

// The cache lines of row r in every array the pass reads or writes at a partner (one line holds
// eight rows' doubles), r = i + NeighborList::row_ahead: the partners of a row lie up to a cell
// plane ahead of it in memory order, and a line first touched as a partner's was a miss from
// memory, in no order the hardware's prefetcher follows; ahead of the pass in row order it is a
// stream (docs/performance.md, "Linear cost and memory", session 9).
inline void prefetch_row_lines(const PackedPass& s, std::size_t r) {
  for (const double* a : {s.px, s.py, s.pz, s.radius, s.pvx, s.pvy, s.pvz, s.pwx, s.pwy, s.pwz})
    __builtin_prefetch(a + r);
  for (double* a : {s.fx, s.fy, s.fz, s.tx, s.ty, s.tz}) __builtin_prefetch(a + r, 1);  // for writing
}

// Stage 1 and the blocks' evaluation for rows [row_lo, row_hi). (The screening stays scalar:
// packing it two listed pairs at a time, with the gathers as scalar loads and a branch per lane
// to collect or release, took 29 instructions per particle-step more on suspension-d0.005.)
// kKindReach: the squared reach of a pair is its kind's (NeighborList::kind_reach2), so the
// screening streams one byte per listed pair (pair_kind, which also gives a pair in reach its
// constants without a load of the partner's species) instead of that byte and reach2's eight.
template <bool kLeesEdwards, bool kKindReach>
void packed_rows(std::size_t row_lo, std::size_t row_hi, const PackedPass& s, const Box& box,
                 const std::uint32_t* __restrict first, const std::uint32_t* __restrict partner,
                 const std::uint8_t* __restrict pair_kind, const double* __restrict reach2,
                 const double* kind_reach2_in, std::size_t n_pairs, const std::uint8_t* __restrict row_image,
                 std::size_t ahead) {
  PairBlock b;
  const double kind_reach2[4] = {kind_reach2_in[0], kind_reach2_in[1], kind_reach2_in[2], kind_reach2_in[3]};
  // Locals, so that the stores into the block do not make the compiler reload them per pair.
  const double* __restrict px = s.px;
  const double* __restrict py = s.py;
  const double* __restrict pz = s.pz;
  const PairHistory hist = s.hist;
  const Box bx = box;
  constexpr std::size_t kPrefetchAhead = 8;
  int count = 0;  // b.count, kept in a register
  for (std::size_t i = row_lo; i < row_hi; ++i) {
    // Not past this thread's block: its force lines are another thread's to write.
    if (ahead != 0 && (i & 7) == 0 && i + ahead < row_hi) prefetch_row_lines(s, i + ahead);
    const double xr = px[i], yr = py[i], zr = pz[i];
    const std::uint32_t q_end = first[i + 1];  // a local: the stores below cannot change it
    const bool image = row_image[i];  // NeighborList::row_image
    bool any = false;
    for (std::uint32_t q = first[i]; q < q_end; ++q) {
      const std::uint32_t j = partner[q];
      if (q + kPrefetchAhead < n_pairs) {  // as in pair_pass (here always: the lubricated
                                            // systems' step is slower with the check, measured)
        const std::uint32_t ja = partner[q + kPrefetchAhead];
        __builtin_prefetch(px + ja);
        __builtin_prefetch(py + ja);
        __builtin_prefetch(pz + ja);
      }
      int zs = 0;
      Vec3 d{px[j] - xr, py[j] - yr, pz[j] - zr};
      if constexpr (kLeesEdwards) d = bx.minimum_image(d, zs);
      else if (image) d = bx.minimum_image_xy(d);  // no per-pair Lees-Edwards test; interior rows none
      const double dist2 = norm2(d);
      if (dist2 >= (kKindReach ? kind_reach2[pair_kind[q]] : reach2[q])) {
        release_history(hist, q);
        continue;
      }
      if (count == kBlockPairs) {
        b.count = count;
        flush_block(b, s);
        count = 0;
      }
      const int k = count++;
      b.dx[k] = d.x; b.dy[k] = d.y; b.dz[k] = d.z;
      b.dist2[k] = dist2;
      b.zs[k] = zs;
      b.q[k] = q; b.i[k] = static_cast<std::uint32_t>(i); b.j[k] = j;
      b.kind[k] = pair_kind[q];
      any = true;
    }
    if (any) {
      b.row_i[b.rows] = static_cast<std::uint32_t>(i);
      b.row_end[b.rows] = static_cast<std::uint32_t>(count);
      ++b.rows;
    }
  }
  b.count = count;
  flush_block(b, s);
}

// How far ahead of a row (in rows) the packed pass fetches the lines of its partners
// (prefetch_row_lines): past nearly all of the rows' partners further on in memory order, the 99th
// percentile of (partner - row) over every eighth listed pair with partner > row, plus an eighth.
// (Granular, one cell plane plus a cell row: 700 rows at 1e4, 3,100 at 1e5, 13,900 at 1e6 particles,
// where 10,000 was slower than no prefetch and 14,000 to 28,000 faster.)
inline std::uint32_t forward_span(const NeighborList& list) {
  std::vector<std::uint32_t> off;
  for (std::size_t i = 0; i + 1 < list.first.size(); ++i)
    for (std::uint32_t q = (list.first[i] + 7) & ~7u; q < list.first[i + 1]; q += 8)
      if (list.partner[q] > i) off.push_back(list.partner[q] - static_cast<std::uint32_t>(i));
  if (off.empty()) return 0;
  const auto at = off.begin() + static_cast<std::ptrdiff_t>(off.size() * 99 / 100);
  std::nth_element(off.begin(), at, off.end());
  return *at + *at / 8 + 64;
}

// The hot loop. kTally: accumulate stresses (sampling steps only, so other steps stay lean).
// Shared by both passes: the pairs' squared reach, once per neighbour rebuild
// (NeighborList::reach2): the same product (a_r + a_s + reach) * (a_r + a_s + reach) that the
// loop compared against before.
inline void refresh_reach2(const ParticleSet& p, NeighborList& list, const InteractionModel& model, ForceBuffers& buf,
                           const Box& box) {
  const bool rebuilt = list.reach2.size() != list.partner.size() || list.row_image.size() + 1 != list.first.size();
  if (!rebuilt) return;
  list.reach2.resize(list.partner.size());
  list.pair_kind.resize(list.partner.size());
  // The squared reach of each kind, from its first pair; kind_reach2_exact stays true while every
  // later pair of the kind has the same bits (every particle of a species has the species' radius).
  bool seen[4] = {false, false, false, false};
  list.kind_reach2_exact = true;
  for (std::size_t i = 0; i + 1 < list.first.size(); ++i)
    for (std::uint32_t q = list.first[i]; q < list.first[i + 1]; ++q) {
      const std::uint32_t j = list.partner[q];
      const double reach_dist = p.radius[i] + p.radius[j] + model.pair[p.species[i]][p.species[j]].reach;
      const double r2 = reach_dist * reach_dist;
      list.reach2[q] = r2;
      const int k = 2 * p.species[i] + p.species[j];  // KindTable's index
      list.pair_kind[q] = static_cast<std::uint8_t>(k);
      if (!seen[k]) {
        seen[k] = true;
        list.kind_reach2[k] = r2;
      } else if (list.kind_reach2[k] != r2) {
        list.kind_reach2_exact = false;
      }
    }
  mark_image_rows(p, list, box);
  list.row_ahead = prefetch_pays(p.size()) ? forward_span(list) : 0;
  buf.team = 0;  // the split (below) is the list's
}

// This thread's rows, inside a pass's parallel region. One thread walks every row and sums
// straight into p.f / p.t. A team splits the rows into static blocks (ForceBuffers): each thread
// sums its own particles' forces into p.f / p.t and a partner in another block into its foreign
// buffer (`slot`), added after the loop (add_foreign_shares). The thread's rows of p.f / p.t are
// zeroed by the pass on the way (ForceZeroing): nobody else writes them before the loop's end.
//
// The split is made before the region (plan_team_rows) for the team the region is expected to
// get, so that the region needs no barrier to agree on it; only a team of another size (the
// region nested in another one) makes it again, inside, behind `omp single`. Every thread
// compares its team with the same `planned` value, so all of them take the same branch.
inline int plan_team_rows(const NeighborList& list, ForceBuffers& buf, std::size_t n) {
  const int team = n >= kParallelThreshold && !omp_in_parallel() ? omp_get_max_threads() : 1;
  if (team > 1 && !buf.fits(team, n, list.partner.size())) buf.build(team, list.first, list.partner);
  return team > 1 ? team : 0;
}
struct TeamRows {
  int t = 0, team = 1;
  bool direct = true;
  std::size_t row_lo = 0, row_hi = 0;
  const std::int32_t* slot = nullptr;
  double* ff = nullptr;
  ForceZeroing zero{};  // p.f / p.t of [row_lo, row_hi), zeroed by the pass on the way
};
inline TeamRows begin_team_rows(ParticleSet& p, const NeighborList& list, ForceBuffers& buf, std::size_t n,
                                int planned) {
  TeamRows r;
  r.t = omp_get_thread_num();
  r.team = omp_get_num_threads();
  r.direct = r.team == 1;
  if (!r.direct && r.team != planned) {
#pragma omp single
    buf.build(r.team, list.first, list.partner);
  }
  r.row_lo = r.direct ? 0 : buf.row_begin[r.t];
  r.row_hi = r.direct ? n : buf.row_begin[r.t + 1];
  r.slot = r.direct ? nullptr : buf.slot.data();
  r.ff = r.direct ? nullptr : buf.f[r.t].data();
  if (!r.direct) std::fill(buf.f[r.t].begin(), buf.f[r.t].end(), 0.0);
  r.zero = {{p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data()}, r.row_lo, r.row_hi};
  return r;
}

// The other threads' shares of this block's particles, in thread order. (`direct` is the same
// for the whole team, so every thread meets the same barriers.)
inline void add_foreign_shares(ParticleSet& p, ForceBuffers& buf, const TeamRows& r) {
  if (r.direct) return;
  buf.barrier.arrive_and_wait(r.team);  // every thread's foreign shares are written
  for (int u = 0; u < r.team; ++u) {
    if (u == r.t) continue;
    const std::vector<std::uint32_t>& js = buf.foreign[u];
    const double* b = buf.f[u].data();
    const auto k0 = std::lower_bound(js.begin(), js.end(), static_cast<std::uint32_t>(r.row_lo)) - js.begin();
    const auto k1 = std::lower_bound(js.begin(), js.end(), static_cast<std::uint32_t>(r.row_hi)) - js.begin();
    for (auto k = k0; k < k1; ++k) {
      const std::uint32_t j = js[k];
      const double* s6 = b + 6 * k;
      p.fx[j] += s6[0];
      p.fy[j] += s6[1];
      p.fz[j] += s6[2];
      p.tx[j] += s6[3];
      p.ty[j] += s6[4];
      p.tz[j] += s6[5];
    }
  }
}

// The packed pass (above) over this thread's rows: no stress tallies.
template <bool kLeesEdwards>
void packed_pass_rows(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                      const AmbientShear& flow, double dt, ForceBuffers& buf, const TeamRows& rows) {
  const double lub_shear = flow.lubrication_relative_to_flow ? flow.shear_rate : 0.0;  // as pair_pass
  const KindTable kinds = kind_table(model);
  ForceZeroing zero = rows.zero;
  {
    const PackedPass pass{p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(),
                          p.wx.data(), p.wy.data(), p.wz.data(), p.radius.data(),
                          p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data(),
                          rows.slot, rows.ff, &zero,
                          PairHistory{list.shear_x.data(), list.shear_y.data(), list.shear_z.data(), list.touching.data()},
                          &kinds, &model, flow.flow_velocity, flow.flow_rotation, box.le_velocity, lub_shear,
                          0.5 * lub_shear, dt, packed_pair_lanes()};
    const auto run = [&]<bool kKindReach>() {
      packed_rows<kLeesEdwards, kKindReach>(rows.row_lo, rows.row_hi, pass, box, list.first.data(), list.partner.data(),
                                            list.pair_kind.data(), list.reach2.data(), list.kind_reach2,
                                            list.partner.size(), list.row_image.data(), list.row_ahead);
    };
    if (list.kind_reach2_exact) run.template operator()<true>();
    else run.template operator()<false>();
    zero.finish();
    add_foreign_shares(p, buf, rows);
  }
}

// kLeesEdwards: the box has Lees-Edwards images (set_pair_forces picks at run time), so that
// the minimum image of a pair without them has no per-pair test of the box kind.
template <bool kTally, bool kLeesEdwards>
void pair_pass_rows(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                    const AmbientShear& flow, double dt, ForceBuffers& buf, PairTally* tally, const TeamRows& rows) {
  const std::size_t n_owned = p.owned();
  // The undisturbed flow's rotation rate, omega = curl(u)/2 = (0, gamma-dot/2, 0).
  // Used only with lubrication.frame = "flow"; the default takes the particles' own velocities.
  const double lub_shear = flow.lubrication_relative_to_flow ? flow.shear_rate : 0.0;
  const Vec3 omega_flow{0.0, 0.5 * lub_shear, 0.0};
  const Vec3* const flow_u = flow.flow_velocity;  // resolved fluid (null otherwise)
  const Vec3* const flow_w = flow.flow_rotation;
  {
    const int t = rows.t, team = rows.team;
    const std::size_t row_lo = rows.row_lo, row_hi = rows.row_hi;
    const std::int32_t* __restrict slot = rows.slot;
    double* __restrict ff = rows.ff;
    ForceZeroing zero = rows.zero;
    double* __restrict fx = p.fx.data();
    double* __restrict fy = p.fy.data();
    double* __restrict fz = p.fz.data();
    double* __restrict tx = p.tx.data();
    double* __restrict ty = p.ty.data();
    double* __restrict tz = p.tz.data();
    // Raw, non-aliasing pointers for the loop: through the vectors, every store to a force array
    // could (for the compiler) change the vectors' own data pointers, which it would then reload
    // for every partner. Likewise a local copy of the box.
    const double* __restrict px = p.x.data();
    const double* __restrict py = p.y.data();
    const double* __restrict pz = p.z.data();
    const double* __restrict pvx = p.vx.data();
    const double* __restrict pvy = p.vy.data();
    const double* __restrict pvz = p.vz.data();
    const double* __restrict pwx = p.wx.data();
    const double* __restrict pwy = p.wy.data();
    const double* __restrict pwz = p.wz.data();
    const double* __restrict radius = p.radius.data();
    const int* __restrict species = p.species.data();
    const std::uint32_t* __restrict first = list.first.data();
    const std::uint32_t* __restrict partner = list.partner.data();
    const std::size_t n_pairs = list.partner.size();
    constexpr std::size_t kPrefetchAhead = 8;
    const std::size_t prefetch_end = prefetch_pays(p.size()) ? n_pairs : 0;  // none in a small system
    const double* __restrict reach2 = list.reach2.data();
    const PairHistory hist{list.shear_x.data(), list.shear_y.data(), list.shear_z.data(), list.touching.data()};
    const Box bx = box;
    PairTally local;
    if constexpr (kTally) {
      if (tally->bins > 0) local.resize_bins(tally->bins, tally->bin_height);
      if (!tally->cell_virial.empty()) local.resize_cells(tally->cell_dims, tally->cell_size);
      local.separation_range = tally->separation_range;
    }
    const double sep_scale =
        kTally && local.separation_range > 0 ? PairTally::kSeparationBins / local.separation_range : 0.0;
    const int nbins = kTally ? local.bins : 0;
    const double Lz = box.L.z;
    const std::uint8_t* __restrict row_image = list.row_image.data();
    for (std::size_t i = row_lo; i < row_hi; ++i) {
      const Vec3 xr{px[i], py[i], pz[i]};
      const bool image = row_image[i];
      // Most listed pairs are out of reach (granular: 96%; the skin is wider than every cut-off),
      // and most particles of a dry packing have no pair in reach at all: the particle's own
      // velocities and radius are loaded, and its force sums added, only once a pair of it is
      // found in reach (`in_reach`), so such a particle costs the screening of its pairs only.
      bool in_reach = false;
      Vec3 vr, wr, wr_flow;
      double ar = 0;
      int sr = 0;
      // A pair listed under a ghost is tallied by the rank owning that ghost: each pair counts once.
      [[maybe_unused]] const bool counted = i < n_owned;
      Vec3 fr_sum, tr_sum;
      const std::uint32_t q_end = first[i + 1];  // a local: the force stores cannot change it
      for (std::uint32_t q = first[i]; q < q_end; ++q) {
        const std::uint32_t j = partner[q];
        if (q + kPrefetchAhead < prefetch_end) {
          // The partner a few pairs ahead: its position loads are the screening's cache misses
          // once the arrays outgrow the caches (docs/performance.md, "Linear cost and memory").
          const std::uint32_t ja = partner[q + kPrefetchAhead];
          __builtin_prefetch(px + ja);
          __builtin_prefetch(py + ja);
          __builtin_prefetch(pz + ja);
        }
        int zs = 0;
        Vec3 d{px[j] - xr.x, py[j] - xr.y, pz[j] - xr.z};
        if constexpr (kLeesEdwards) d = bx.minimum_image(d, zs);
        else if (image) d = bx.minimum_image_xy(d);  // interior rows need none (NeighborList::row_image)
        const double dist2 = norm2(d);
        if (dist2 >= reach2[q]) {  // (a_r + a_s + reach)^2, per pair (NeighborList::reach2)
          release_history(hist, q);
          continue;
        }
        if (!in_reach) {
          in_reach = true;
          vr = {pvx[i], pvy[i], pvz[i]};
          wr = {pwx[i], pwy[i], pwz[i]};
          wr_flow = wr - omega_flow;  // lubrication's rotation of r relative to the undisturbed flow
          ar = radius[i];
          sr = species[i];
        }
        const double as = radius[j];
        const PairConstants& c = model.pair[sr][species[j]];
        const double dist = std::sqrt(dist2);
        const Vec3 k = d * (1.0 / dist);  // from r to s (one division, not three)
        const double h = dist - ar - as;  // surface gap
        Vec3 vs{pvx[j], pvy[j], pvz[j]};
        vs.x += zs * bx.le_velocity;      // the velocity of the Lees-Edwards image of s
        const Vec3 v_rel = vr - vs;
        const Vec3 ws{pwx[j], pwy[j], pwz[j]};
        Vec3 f, torque_r, torque_s;
        [[maybe_unused]] Vec3 contact_f, repulsion_f, lubrication_f;
        if (h < c.contact_gap) {
          Vec3 shear{hist.sx[q], hist.sy[q], hist.sz[q]};
          const ContactForce cf = contact_force(c, k, h, ar, as, v_rel, wr, ws, shear, dt);
          hist.sx[q] = shear.x;
          hist.sy[q] = shear.y;
          hist.sz[q] = shear.z;
          hist.touching[q] = 1;
          f += cf.force_r;
          torque_r += cf.torque_r;
          torque_s += cf.torque_s;
          if constexpr (kTally) if (counted) {
            contact_f = cf.force_r;
            add_virial(local.virial[kContact], d, cf.force_r);
            ++local.contacts;
            local.max_overlap = std::max(local.max_overlap, (c.contact_gap - h) / std::min(ar, as));
          }
        } else {
          release_history(hist, q);
        }
        if (c.repulsion && h < c.rep.h_cut) {
          const Vec3 fi = -repulsive_force(c.rep, h) * k;  // Eq. (35): pushes r away from s
          f += fi;
          if constexpr (kTally) if (counted) {
            repulsion_f = fi;
            add_virial(local.virial[kRepulsion], d, fi);
            const double fm = norm(fi);
            local.hbar_num += h * fm;  // Eq. (61)
            local.hbar_den += fm;
            if (sep_scale > 0 && h >= 0) {
              const int b = static_cast<int>(h * sep_scale);
              if (b < PairTally::kSeparationBins) {
                local.separation_count[b] += 1.0;
                local.separation_force[b] += fm;
              }
            }
          }
        }
        if (c.lubrication && h < c.lub_pair.outer_cutoff) {  // = lub_h_max (make_interaction_model)
          // Eqs. (15)-(16). With frame = "flow", relative to the undisturbed simple shear: minus
          // the affine difference u(x_r) - u(x_s) = gamma-dot (z_r - z_s) e_x = -gamma-dot d_z e_x.
          Vec3 du = v_rel;
          Vec3 wr_rel = wr_flow, ws_rel = ws - omega_flow;
          if (flow_u) {  // the resolved fluid's local velocity and rotation instead
            du -= flow_u[i] - flow_u[j];
            wr_rel = wr - flow_w[i];
            ws_rel = ws - flow_w[j];
          } else {
            du.x += lub_shear * d.z;
          }
          const LubricationPairForces lf = lubrication_pair<true>(c.lub_pair, k, h, du, wr_rel, ws_rel);  // h tested above
          f += lf.force_r;
          torque_r += lf.torque_r;
          torque_s += lf.torque_s;
          if constexpr (kTally) if (counted) {
            lubrication_f = lf.force_r;
            add_virial(local.virial[kLubrication], d, lf.force_r);
          }
        }
        if constexpr (kTally) if (counted) {
          if (nbins > 0) {
            // Pair midpoint's z-bin (wrapped for Lees-Edwards images).
            double zm = xr.z + 0.5 * d.z;
            zm -= Lz * std::floor(zm / Lz);
            const int b = std::min(nbins - 1, static_cast<int>(zm / local.bin_height));
            double* row = &local.bin_shear[static_cast<std::size_t>(b) * kPairContributions];
            row[kContact] += d.z * (contact_f.x);
            row[kRepulsion] += d.z * (repulsion_f.x);
            row[kLubrication] += d.z * (lubrication_f.x);
          }
          if (!local.cell_virial.empty()) {
            // Pair midpoint's fluid cell (periodic x, y; z clamped into the walls).
            const double m[3] = {xr.x + 0.5 * d.x, xr.y + 0.5 * d.y, xr.z + 0.5 * d.z};
            const double Lc[3] = {box.L.x, box.L.y, Lz};
            int ci[3];
            for (int a = 0; a < 3; ++a) {
              const double w = m[a] - Lc[a] * std::floor(m[a] / Lc[a]);
              ci[a] = std::min(local.cell_dims[a] - 1, static_cast<int>(w / local.cell_size[a]));
            }
            const std::size_t cell =
                static_cast<std::size_t>(ci[0]) +
                static_cast<std::size_t>(local.cell_dims[0]) * (static_cast<std::size_t>(ci[1]) + static_cast<std::size_t>(local.cell_dims[1]) * ci[2]);
            double* cv = &local.cell_virial[9 * cell];
            const double dv[3] = {d.x, d.y, d.z}, fv[3] = {f.x, f.y, f.z};
            for (int a = 0; a < 3; ++a)
              for (int b = 0; b < 3; ++b) cv[3 * a + b] += dv[a] * fv[b];
          }
        }
        fr_sum += f;
        tr_sum += torque_r;
        if (slot && slot[q] >= 0) {  // a partner of another thread's block
          double* b = ff + 6 * static_cast<std::size_t>(slot[q]);
          b[0] -= f.x;
          b[1] -= f.y;
          b[2] -= f.z;
          b[3] += torque_s.x;
          b[4] += torque_s.y;
          b[5] += torque_s.z;
          continue;
        }
        zero.ready(j);
        fx[j] -= f.x;
        fy[j] -= f.y;
        fz[j] -= f.z;
        tx[j] += torque_s.x;
        ty[j] += torque_s.y;
        tz[j] += torque_s.z;
      }
      if (!in_reach) continue;  // fr_sum, tr_sum are zero: p.f / p.t unchanged
      zero.ready(i);
      fx[i] += fr_sum.x;
      fy[i] += fr_sum.y;
      fz[i] += fr_sum.z;
      tx[i] += tr_sum.x;
      ty[i] += tr_sum.y;
      tz[i] += tr_sum.z;
    }
    if constexpr (kTally) {
      // In thread order, so that a team's sums are the same every run.
      for (int u = 0; u < team; ++u) {
        if (u == t) *tally += local;
#pragma omp barrier
      }
    }
    zero.finish();
    add_foreign_shares(p, buf, rows);
  }
}

template <bool kTally, bool kLeesEdwards>
void pair_pass(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
               const AmbientShear& flow, double dt, ForceBuffers& buf, PairTally* tally) {
  const std::size_t n = p.size();
  refresh_reach2(p, list, model, buf, box);
  const int planned = plan_team_rows(list, buf, n);
#pragma omp parallel if (n >= kParallelThreshold)
  pair_pass_rows<kTally, kLeesEdwards>(p, list, model, box, flow, dt, buf, tally, begin_team_rows(p, list, buf, n, planned));
}

// The pass of a step without tallies, over this thread's rows: the packed pass, the box kind
// chosen at compile time. Also for a dry packing (granular: 4% of the listed pairs in reach, all of
// them contacts), which kept the one loop until session 9: its screening loop, free of the
// evaluation's registers, is the faster one there too (granular, 1 thread, 3000 steps, one binary
// alternating: 4,000 particles 4.1e7 -> 5.6e7, 1e4 3.2e7 -> 4.1e7, 1e6 0.9-1.1e7 -> 1.8-1.9e7
// particle-steps/s; docs/performance.md, "Linear cost and memory").
void untallied_pass_rows(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                         const AmbientShear& flow, double dt, ForceBuffers& buf, const TeamRows& rows) {
  if (box.lees_edwards) packed_pass_rows<true>(p, list, model, box, flow, dt, buf, rows);
  else packed_pass_rows<false>(p, list, model, box, flow, dt, buf, rows);
}

}  // namespace

void set_pair_forces(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                     const AmbientShear& flow, double dt, ForceBuffers& buffers, PairTally* tally) {
  if (tally) {
    if (box.lees_edwards) pair_pass<true, true>(p, list, model, box, flow, dt, buffers, tally);
    else pair_pass<true, false>(p, list, model, box, flow, dt, buffers, tally);
    return;
  }
  const std::size_t n = p.size();
  refresh_reach2(p, list, model, buffers, box);
  const int planned = plan_team_rows(list, buffers, n);
#pragma omp parallel if (n >= kParallelThreshold)
  untallied_pass_rows(p, list, model, box, flow, dt, buffers, begin_team_rows(p, list, buffers, n, planned));
}

void prepare_team_pair_forces(const ParticleSet& p, NeighborList& list, const InteractionModel& model,
                              const Box& box, ForceBuffers& buffers, int team) {
  refresh_reach2(p, list, model, buffers, box);
  if (team > 1 && !buffers.fits(team, p.size(), list.partner.size())) buffers.build(team, list.first, list.partner);
}

void set_pair_forces_in_team(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                             const AmbientShear& flow, double dt, ForceBuffers& buffers) {
  untallied_pass_rows(p, list, model, box, flow, dt, buffers, begin_team_rows(p, list, buffers, p.size(), buffers.team));
}

namespace {
bool cpu_has_avx2() {
#if SLURRY_PACKED_AVX2
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}
bool cpu_has_avx512() {
#if SLURRY_PACKED_AVX2
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
#else
  return false;
#endif
}
int lanes_from_environment() {
  const char* e = std::getenv("SLURRY_SIMD");
  const std::string v = e ? e : "auto";
  if (v == "auto" || v.empty()) return cpu_has_avx512() ? 8 : cpu_has_avx2() ? 4 : 2;  // the widest
  if (v == "sse2") return 2;
  if (v == "avx2" || v == "avx512") {
    const bool four = v == "avx2";
    if (!(four ? cpu_has_avx2() : cpu_has_avx512()))
      throw InputError("SLURRY_SIMD", v, "this CPU (or build) does not have it: use sse2, avx2 or auto");
    return four ? 4 : 8;
  }
  throw InputError("SLURRY_SIMD", v, "one of auto (the widest this CPU has), avx512, avx2, sse2");
}
// 0: not chosen yet. Atomic because threads read it (the fluid's stress divergence on a team,
// FluidGrid::for_components); two first calls at once would both store the same choice.
std::atomic<int> g_packed_lanes{0};
}  // namespace

int packed_pair_lanes() {
  int lanes = g_packed_lanes.load(std::memory_order_relaxed);
  if (lanes == 0) {
    lanes = lanes_from_environment();
    g_packed_lanes.store(lanes, std::memory_order_relaxed);
  }
  return lanes;
}

void set_packed_pair_lanes(int lanes) {
  if (!packed_pair_lanes_available(lanes))
    throw InputError("packed pair lanes", std::to_string(lanes),
                     "2, or 4 where the CPU has AVX2, or 8 where it has AVX-512F and DQ");
  g_packed_lanes.store(lanes, std::memory_order_relaxed);
}

bool packed_pair_lanes_available(int lanes) {
  return lanes == 2 || (lanes == 4 && cpu_has_avx2()) || (lanes == 8 && cpu_has_avx512());
}

void wall_candidates(const ParticleSet& p, const InteractionModel& model, const Box& box, double skin,
                     std::vector<std::uint32_t>& out) {
  out.clear();
  for (std::size_t i = 0; i < p.owned(); ++i) {
    const double lim = model.wall[p.species[i]].reach + p.radius[i] + skin;
    if (p.z[i] < lim || box.L.z - p.z[i] < lim) out.push_back(static_cast<std::uint32_t>(i));
  }
}

namespace {
// Particle i against both walls: its forces and torques added, the walls' forces summed into
// fb (bottom) and ft (top), its contacts counted.
inline void wall_forces_on(ParticleSet& p, const InteractionModel& model, double Lz, double wall_velocity, double dt,
                           std::size_t i, double& fbx, double& fby, double& fbz, double& ftx, double& fty, double& ftz,
                           long& contacts) {
  {
    const PairConstants& c = model.wall[p.species[i]];
    const double a = p.radius[i];
    const Vec3 v = p.velocity(i), w = p.angular_velocity(i);
    for (int top = 0; top < 2; ++top) {
      // k points from the particle to the wall; the wall moves at (U, 0, 0) (top) or rests.
      const double h = top ? Lz - p.z[i] - a : p.z[i] - a;
      double* sx = top ? &p.wt_x[i] : &p.wb_x[i];
      double* sy = top ? &p.wt_y[i] : &p.wb_y[i];
      double* sz = top ? &p.wt_z[i] : &p.wb_z[i];
      if (h >= c.reach) {
        *sx = *sy = *sz = 0.0;
        continue;
      }
      const Vec3 k{0.0, 0.0, top ? 1.0 : -1.0};
      const Vec3 v_rel{v.x - (top ? wall_velocity : 0.0), v.y, v.z};
      Vec3 f, torque;
      if (h < c.contact_gap) {
        Vec3 shear{*sx, *sy, *sz};
        const ContactForce cf = contact_force(c, k, h, a, 0.0, v_rel, w, Vec3{}, shear, dt);
        *sx = shear.x;
        *sy = shear.y;
        *sz = shear.z;
        f += cf.force_r;
        torque += cf.torque_r;
        ++contacts;
      } else {
        *sx = *sy = *sz = 0.0;
      }
      if (c.repulsion && h < c.rep.h_cut) f += -repulsive_force(c.rep, h) * k;
      if (c.lubrication && h < c.lub_h_max) {
        const LubricationWallForces lw = lubrication_wall(c.lub_wall, k, h, v_rel, w);
        f += lw.force;
        torque += lw.torque;
      }
      p.fx[i] += f.x;
      p.fy[i] += f.y;
      p.fz[i] += f.z;
      p.tx[i] += torque.x;
      p.ty[i] += torque.y;
      p.tz[i] += torque.z;
      if (top) { ftx += f.x; fty += f.y; ftz += f.z; }
      else { fbx += f.x; fby += f.y; fbz += f.z; }
    }
  }
}
}  // namespace

void add_wall_forces(ParticleSet& p, const InteractionModel& model, const Box& box, double wall_velocity,
                     const AmbientShear& flow, double dt, const std::vector<std::uint32_t>& candidates,
                     WallTally* tally) {
  (void)flow;  // sphere-wall lubrication uses the velocity relative to the wall (docs/physics.md)
  const std::size_t n = candidates.size();
  const double Lz = box.L.z;
  // The walls' totals (the output's wall stress) in thread order: the same bits every run.
  const std::array<double, 7> t = ordered_totals<7>(n, [&](std::size_t q, double* acc) {
    long contacts = 0;
    wall_forces_on(p, model, Lz, wall_velocity, dt, candidates[q], acc[0], acc[1], acc[2], acc[3], acc[4], acc[5],
                   contacts);
    acc[6] += static_cast<double>(contacts);  // a count: exact in a double
  });
  if (tally) {
    tally->force_bottom = {t[0], t[1], t[2]};
    tally->force_top = {t[3], t[4], t[5]};
    tally->contacts = static_cast<long>(t[6]);
  }
}

void add_wall_forces_rows(ParticleSet& p, const InteractionModel& model, const Box& box, double wall_velocity, double dt,
                          const std::vector<std::uint32_t>& candidates, std::size_t row_lo, std::size_t row_hi) {
  const auto q0 = std::lower_bound(candidates.begin(), candidates.end(), static_cast<std::uint32_t>(row_lo));
  const auto q1 = std::lower_bound(q0, candidates.end(), static_cast<std::uint32_t>(row_hi));
  double fbx = 0, fby = 0, fbz = 0, ftx = 0, fty = 0, ftz = 0;
  long contacts = 0;
  for (auto q = q0; q != q1; ++q)
    wall_forces_on(p, model, box.L.z, wall_velocity, dt, *q, fbx, fby, fbz, ftx, fty, ftz, contacts);
}

}  // namespace slurry
