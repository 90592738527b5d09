#include "slurry/core/parallel.hpp"
#include "slurry/interactions/pair_forces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "slurry/core/simd2.hpp"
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
// The packed pass: two pairs at a time (docs/performance.md, "Issue 7, fourth pass").
//
// The one-loop pass below evaluates each pair in reach as soon as it is screened. For the
// lubricated, repulsive systems nearly every pair in reach needs Eqs. (15)-(16) and (35), a few
// hundred scalar operations with far more live doubles than the 16 SSE registers, and a libm
// log call that (x86-64 ABI: no SSE register survives a call) spills the loop's state around
// it. The packed pass splits the work of a block of rows into stages:
//   1. screen the listed pairs, collecting the ones in reach (with d, |d|^2 and the image) into
//      a PairBlock;
//   2. packed, two pairs per register: k = d/|d|, the gap h, the regularised gap hr and v_rel;
//   3. scalar: ln(1/xi) of each lubricated pair (libm's log, in a loop with nothing else live);
//   4. packed: (4a) lubrication (Eqs. 15-16), then (4b) contact (per lane, only where a lane
//      touches: it is rare and carries the history) and repulsion (Eq. 35, exp_lanes), each
//      added to the pair's force where its lane's cut-off test holds, in the one loop's order;
//   5. scalar: the forces are summed into the particles in the original pair order, with each
//      row's sum added at the row's end, as the one-loop pass does.
// Every lane does the one-loop pass's operations in the same order (core/simd2.hpp), and a
// contribution a lane does not have is added as +0.0, which leaves a sum unchanged: the sums
// start at +0.0 and a sum of doubles is -0.0 only if both terms are. So the forces, and with
// them the trajectories, are bit-identical to the one-loop pass (which the sampling steps, with
// their stress tallies, still use).

using simd2::v2d;
using simd2::v2i;

// The one-loop pass's software prefetch of the partners' positions pays once the positions
// outgrow a core's L2 cache (docs/performance.md, "Linear cost and memory": 10-30% of the pair
// pass at 1e6 particles); below that its check and three prefetches are 6 of the screening's ~50
// instructions per listed pair for nothing (granular, 4,000 particles). 3 x 8 B x 32,768 = 768 KiB.
inline bool prefetch_pays(std::size_t rows) { return rows > 32768; }

// The constants of an ordered species pair as the packed stages read them, 2 r + s indexing a
// table of four. A pair without repulsion or lubrication gets the cut-off -inf, so that the cut-
// off test (h < cut) is also the switch.
struct LaneConstants {
  double contact_gap;
  double rep_cut, rep_delta, rep_inv_debye, rep_F0;
  double lub_cut, inner, xi_per_gap, normal_inv_h, normal_log, tangential;
  double coupling_rr, coupling_rs, rotation_rr, rotation_rs, rotation_ss;
};

inline LaneConstants lane_constants(const PairConstants& c) {
  constexpr double kNever = -std::numeric_limits<double>::infinity();
  const LubricationPairConstants& l = c.lub_pair;
  return {c.contact_gap,
          c.repulsion ? c.rep.h_cut : kNever, c.rep.delta, c.rep.inv_debye_length, c.rep.F0,
          c.lubrication ? l.outer_cutoff : kNever, l.inner_cutoff, l.xi_per_gap, l.normal_inv_h, l.normal_log,
          l.tangential, l.coupling_rr, l.coupling_rs, l.rotation_rr, l.rotation_rs, l.rotation_ss};
}

// The pairs in reach of a block of rows, structure of arrays (one pad lane for an odd count).
constexpr int kBlockPairs = 64;
struct PairBlock {
  static constexpr int kCap = kBlockPairs + 1;
  alignas(16) double dx[kCap], dy[kCap], dz[kCap], dist2[kCap], zs[kCap];
  alignas(16) double kx[kCap], ky[kCap], kz[kCap], vx[kCap], vy[kCap], vz[kCap];
  alignas(16) double h[kCap], hr[kCap], log_term[kCap];
  alignas(16) double f_x[kCap], f_y[kCap], f_z[kCap];
  alignas(16) double tr_x[kCap], tr_y[kCap], tr_z[kCap];
  alignas(16) double ts_x[kCap], ts_y[kCap], ts_z[kCap];
  std::uint32_t q[kCap], i[kCap], j[kCap], kind[kCap];
  std::uint32_t row_i[kBlockPairs], row_end[kBlockPairs];  // rows complete in this block
  int count = 0, rows = 0;
  Vec3 acc_f, acc_t;  // the sums of the row still open (a row may span two blocks)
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
  PairHistory hist;
  const LaneConstants* lc;              // [2 r + s]
  const InteractionModel* model;
  const Vec3* flow_u;                   // resolved fluid (null otherwise)
  const Vec3* flow_w;
  double le_velocity, lub_shear, omega_flow_y, dt;
};

// Stages 2 to 4 on the block's pairs; results in f_*, tr_*, ts_*. Each stage is its own loop
// with few live values: one loop for the whole model needs far more than 16 registers and
// spills (about a third of its instructions in a first version of this pass).
inline void evaluate_block(PairBlock& b, const PackedPass& s) {
  const int n = b.count;
  if (n & 1) {  // pad lane: a copy of the last pair (its results are not used, its history not touched)
    b.dx[n] = b.dx[n - 1]; b.dy[n] = b.dy[n - 1]; b.dz[n] = b.dz[n - 1];
    b.dist2[n] = b.dist2[n - 1]; b.zs[n] = b.zs[n - 1];
    b.q[n] = b.q[n - 1]; b.i[n] = b.i[n - 1]; b.j[n] = b.j[n - 1]; b.kind[n] = b.kind[n - 1];
  }
  const int n2 = n + (n & 1);
  const LaneConstants* lc = s.lc;
  const double* __restrict radius = s.radius;
// One constant of the two lanes' species pairs (c0, c1 below).
#define SLURRY_LANES(field) (v2d{c0.field, c1.field})
  // Stage 2: the unit vector k (r to s), the gap h = |d| - a_r - a_s, the regularised gap
  // max(h, h_min) of Eq. (15)'s resistances, xi = 2 hr / (a_r + a_s) (to log_term for stage 3),
  // and v_rel = u_r - u_s with the Lees-Edwards image's velocity.
  for (int p = 0; p < n2; p += 2) {
    const LaneConstants &c0 = lc[b.kind[p]], &c1 = lc[b.kind[p + 1]];
    const std::uint32_t i0 = b.i[p], i1 = b.i[p + 1], j0 = b.j[p], j1 = b.j[p + 1];
    const v2d dist = simd2::sqrt2(simd2::load(b.dist2 + p));
    const v2d one{1.0, 1.0};
    const v2d inv = one / dist;  // one division, not three
    simd2::store(b.kx + p, simd2::load(b.dx + p) * inv);
    simd2::store(b.ky + p, simd2::load(b.dy + p) * inv);
    simd2::store(b.kz + p, simd2::load(b.dz + p) * inv);
    const v2d h = dist - simd2::gather(radius, i0, i1) - simd2::gather(radius, j0, j1);
    const v2d inner = SLURRY_LANES(inner);
    const v2d hr = h < inner ? inner : h;  // std::max(h, inner)
    simd2::store(b.h + p, h);
    simd2::store(b.hr + p, hr);
    simd2::store(b.log_term + p, hr * SLURRY_LANES(xi_per_gap));
    v2d vsx = simd2::gather(s.pvx, j0, j1);
    vsx += simd2::load(b.zs + p) * s.le_velocity;  // the velocity of the Lees-Edwards image of s
    simd2::store(b.vx + p, simd2::gather(s.pvx, i0, i1) - vsx);
    simd2::store(b.vy + p, simd2::gather(s.pvy, i0, i1) - simd2::gather(s.pvy, j0, j1));
    simd2::store(b.vz + p, simd2::gather(s.pvz, i0, i1) - simd2::gather(s.pvz, j0, j1));
  }
  // Stage 3: L = ln(1/xi) (lubrication_pair's log_term) for the lubricated pairs: libm's log in a
  // loop with nothing else live.
  for (int p = 0; p < n; ++p)
    b.log_term[p] = b.h[p] < lc[b.kind[p]].lub_cut ? -std::log(b.log_term[p]) : 0.0;
  // Stage 4a: lubrication, Eqs. (15)-(16), as lubrication_pair<true> (see there for the
  // expansion): the pair's force and torques start as these (+0.0 in a lane without).
  for (int p = 0; p < n2; p += 2) {
    const LaneConstants &c0 = lc[b.kind[p]], &c1 = lc[b.kind[p + 1]];
    const v2i lubricated = simd2::load(b.h + p) < SLURRY_LANES(lub_cut);
    if (!simd2::lanes(lubricated)) {
      const v2d zero{0.0, 0.0};
      for (double* a : {b.f_x, b.f_y, b.f_z, b.tr_x, b.tr_y, b.tr_z, b.ts_x, b.ts_y, b.ts_z}) simd2::store(a + p, zero);
      continue;
    }
    const std::uint32_t i0 = b.i[p], i1 = b.i[p + 1], j0 = b.j[p], j1 = b.j[p + 1];
    const v2d kx = simd2::load(b.kx + p), ky = simd2::load(b.ky + p), kz = simd2::load(b.kz + p);
    const v2d L = simd2::load(b.log_term + p);
    // du = u_r - u_s and the rotations relative to the undisturbed flow (pair_pass, frame).
    v2d dux = simd2::load(b.vx + p), duy = simd2::load(b.vy + p), duz = simd2::load(b.vz + p);
    v2d rx = simd2::gather(s.pwx, i0, i1), ry = simd2::gather(s.pwy, i0, i1), rz = simd2::gather(s.pwz, i0, i1);
    v2d sx = simd2::gather(s.pwx, j0, j1), sy = simd2::gather(s.pwy, j0, j1), sz = simd2::gather(s.pwz, j0, j1);
    if (s.flow_u) {
      const Vec3 *ui0 = s.flow_u + i0, *ui1 = s.flow_u + i1, *uj0 = s.flow_u + j0, *uj1 = s.flow_u + j1;
      dux -= v2d{ui0->x, ui1->x} - v2d{uj0->x, uj1->x};
      duy -= v2d{ui0->y, ui1->y} - v2d{uj0->y, uj1->y};
      duz -= v2d{ui0->z, ui1->z} - v2d{uj0->z, uj1->z};
      const Vec3 *wi0 = s.flow_w + i0, *wi1 = s.flow_w + i1, *wj0 = s.flow_w + j0, *wj1 = s.flow_w + j1;
      rx -= v2d{wi0->x, wi1->x}; ry -= v2d{wi0->y, wi1->y}; rz -= v2d{wi0->z, wi1->z};
      sx -= v2d{wj0->x, wj1->x}; sy -= v2d{wj0->y, wj1->y}; sz -= v2d{wj0->z, wj1->z};
    } else {
      dux += s.lub_shear * simd2::load(b.dz + p);
      rx -= 0.0; ry -= s.omega_flow_y; rz -= 0.0;  // omega - omega_flow, as the one loop
      sx -= 0.0; sy -= s.omega_flow_y; sz -= 0.0;
    }
    {  // F_r = (YA - XA) du_n k - YA du + (B11 omega_r + B21 omega_s) x k
      const v2d XA = SLURRY_LANES(normal_inv_h) / simd2::load(b.hr + p) + SLURRY_LANES(normal_log) * L;
      const v2d YA = SLURRY_LANES(tangential) * L;
      const v2d B11 = SLURRY_LANES(coupling_rr) * L, B21 = SLURRY_LANES(coupling_rs) * L;
      const v2d spx = B11 * rx + B21 * sx, spy = B11 * ry + B21 * sy, spz = B11 * rz + B21 * sz;
      const v2d tn = (YA - XA) * (dux * kx + duy * ky + duz * kz);
      simd2::store(b.f_x + p, simd2::keep(tn * kx - YA * dux + (spy * kz - spz * ky), lubricated));
      simd2::store(b.f_y + p, simd2::keep(tn * ky - YA * duy + (spz * kx - spx * kz), lubricated));
      simd2::store(b.f_z + p, simd2::keep(tn * kz - YA * duz + (spx * ky - spy * kx), lubricated));
    }
    const v2d wr_n = rx * kx + ry * ky + rz * kz;
    const v2d ws_n = sx * kx + sy * ky + sz * kz;
    const v2d dkx = duy * kz - duz * ky, dky = duz * kx - dux * kz, dkz = dux * ky - duy * kx;  // du x k
    const v2d C12 = SLURRY_LANES(rotation_rs) * L;
    {  // T_r = (C11 omega_r.k + C12 omega_s.k) k - B11 du x k - (C11 omega_r + C12 omega_s)
      const v2d B11 = SLURRY_LANES(coupling_rr) * L, C11 = SLURRY_LANES(rotation_rr) * L;
      const v2d t = C11 * wr_n + C12 * ws_n;
      simd2::store(b.tr_x + p, simd2::keep(t * kx - B11 * dkx - (C11 * rx + C12 * sx), lubricated));
      simd2::store(b.tr_y + p, simd2::keep(t * ky - B11 * dky - (C11 * ry + C12 * sy), lubricated));
      simd2::store(b.tr_z + p, simd2::keep(t * kz - B11 * dkz - (C11 * rz + C12 * sz), lubricated));
    }
    {  // T_s = (C22 omega_s.k + C12 omega_r.k) k - B21 du x k - (C22 omega_s + C12 omega_r)
      const v2d B21 = SLURRY_LANES(coupling_rs) * L, C22 = SLURRY_LANES(rotation_ss) * L;
      const v2d t = C22 * ws_n + C12 * wr_n;
      simd2::store(b.ts_x + p, simd2::keep(t * kx - B21 * dkx - (C22 * sx + C12 * rx), lubricated));
      simd2::store(b.ts_y + p, simd2::keep(t * ky - B21 * dky - (C22 * sy + C12 * ry), lubricated));
      simd2::store(b.ts_z + p, simd2::keep(t * kz - B21 * dkz - (C22 * sz + C12 * rz), lubricated));
    }
  }
  // Stage 4b: contact and repulsion. The one loop sums f = ((0 + F_contact) + F_repulsion) +
  // F_lubrication and T = (0 + T_contact) + T_lubrication; here F_lubrication is already in f_*,
  // and base = (0 + F_contact) + F_repulsion is added to it last (x + y = y + x exactly).
  const double* __restrict pwx = s.pwx;
  const double* __restrict pwy = s.pwy;
  const double* __restrict pwz = s.pwz;
  for (int p = 0; p < n2; p += 2) {
    const LaneConstants &c0 = lc[b.kind[p]], &c1 = lc[b.kind[p + 1]];
    const v2d h = simd2::load(b.h + p);
    const int touching = simd2::lanes(h < SLURRY_LANES(contact_gap));
    const v2i repels = h < SLURRY_LANES(rep_cut);
    const int live = p + 1 < n ? 3 : 1;  // the pad lane is not a pair
    if (!touching) {
      release_history(s.hist, b.q[p]);
      if (live & 2) release_history(s.hist, b.q[p + 1]);
      if (!simd2::lanes(repels)) continue;  // f = 0 + F_lubrication: already there
    }
    const v2d zero{0.0, 0.0};
    v2d bx = zero, by = zero, bz = zero;
    if (touching) {
      // Contact, Eqs. (26)-(31): the scalar evaluator per touching lane (it carries the
      // history; rare in a suspension). T = (0 + T_contact) + T_lubrication straight away.
      for (int l = 0; l < 2; ++l) {
        if (!(live >> l & 1)) continue;
        const int k = p + l;
        const std::uint32_t q = b.q[k];
        if (!(touching >> l & 1)) {
          release_history(s.hist, q);
          continue;
        }
        const std::uint32_t kd = b.kind[k];
        const PairConstants& c = s.model->pair[kd >> 1][kd & 1];
        const std::uint32_t ir = b.i[k], is = b.j[k];
        Vec3 shear{s.hist.sx[q], s.hist.sy[q], s.hist.sz[q]};
        const ContactForce cf = contact_force(c, Vec3{b.kx[k], b.ky[k], b.kz[k]}, b.h[k], radius[ir], radius[is],
                                              Vec3{b.vx[k], b.vy[k], b.vz[k]}, Vec3{pwx[ir], pwy[ir], pwz[ir]},
                                              Vec3{pwx[is], pwy[is], pwz[is]}, shear, s.dt);
        s.hist.sx[q] = shear.x;
        s.hist.sy[q] = shear.y;
        s.hist.sz[q] = shear.z;
        s.hist.touching[q] = 1;
        bx[l] = 0.0 + cf.force_r.x;
        by[l] = 0.0 + cf.force_r.y;
        bz[l] = 0.0 + cf.force_r.z;
        b.tr_x[k] = (0.0 + cf.torque_r.x) + b.tr_x[k];
        b.tr_y[k] = (0.0 + cf.torque_r.y) + b.tr_y[k];
        b.tr_z[k] = (0.0 + cf.torque_r.z) + b.tr_z[k];
        b.ts_x[k] = (0.0 + cf.torque_s.x) + b.ts_x[k];
        b.ts_y[k] = (0.0 + cf.torque_s.y) + b.ts_y[k];
        b.ts_z[k] = (0.0 + cf.torque_s.z) + b.ts_z[k];
      }
    }
    if (simd2::lanes(repels)) {
      // Repulsion, Eq. (35) (repulsive_force): F0 up to the asperity contact, then F0 exp(-(h -
      // delta)/lambda_D); the force on r is -|F| k.
      const v2d delta = SLURRY_LANES(rep_delta), F0 = SLURRY_LANES(rep_F0);
      const v2d x = simd2::keep((delta - h) * SLURRY_LANES(rep_inv_debye), repels);  // 0 in a lane without
      const v2d rf = h <= delta ? F0 : F0 * fast_math::exp_lanes(x);
      const v2d m = -rf;
      bx += simd2::keep(m * simd2::load(b.kx + p), repels);
      by += simd2::keep(m * simd2::load(b.ky + p), repels);
      bz += simd2::keep(m * simd2::load(b.kz + p), repels);
    }
    simd2::store(b.f_x + p, bx + simd2::load(b.f_x + p));
    simd2::store(b.f_y + p, by + simd2::load(b.f_y + p));
    simd2::store(b.f_z + p, bz + simd2::load(b.f_z + p));
  }
#undef SLURRY_LANES
}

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
      fx[j] -= b.f_x[p]; fy[j] -= b.f_y[p]; fz[j] -= b.f_z[p];
      tx[j] += b.ts_x[p]; ty[j] += b.ts_y[p]; tz[j] += b.ts_z[p];
    }
    if (r == b.rows) break;
    const std::uint32_t i = b.row_i[r];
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
  evaluate_block(b, s);
  scatter_block(b, s);
}

// Stage 1 and the blocks' evaluation for rows [row_lo, row_hi). (The screening stays scalar:
// packing it two listed pairs at a time, with the gathers as scalar loads and a branch per lane
// to collect or release, took 29 instructions per particle-step more on suspension-d0.005.)
template <bool kLeesEdwards>
void packed_rows(std::size_t row_lo, std::size_t row_hi, const PackedPass& s, const Box& box,
                 const int* __restrict species, const std::uint32_t* __restrict first,
                 const std::uint32_t* __restrict partner, const double* __restrict reach2, std::size_t n_pairs,
                 const std::uint8_t* __restrict row_image) {
  PairBlock b;
  // Locals, so that the stores into the block do not make the compiler reload them per pair.
  const double* __restrict px = s.px;
  const double* __restrict py = s.py;
  const double* __restrict pz = s.pz;
  const PairHistory hist = s.hist;
  const Box bx = box;
  constexpr std::size_t kPrefetchAhead = 8;
  int count = 0;  // b.count, kept in a register
  for (std::size_t i = row_lo; i < row_hi; ++i) {
    const double xr = px[i], yr = py[i], zr = pz[i];
    const std::uint32_t q_end = first[i + 1];  // a local: the stores below cannot change it
    const std::uint32_t kind_r = 2 * static_cast<std::uint32_t>(species[i]);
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
      if (dist2 >= reach2[q]) {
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
      b.kind[k] = kind_r + static_cast<std::uint32_t>(species[j]);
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

// The hot loop. kTally: accumulate stresses (sampling steps only, so other steps stay lean).
// Shared by both passes: the pairs' squared reach, once per neighbour rebuild
// (NeighborList::reach2): the same product (a_r + a_s + reach) * (a_r + a_s + reach) that the
// loop compared against before.
inline void refresh_reach2(const ParticleSet& p, NeighborList& list, const InteractionModel& model, ForceBuffers& buf,
                           const Box& box) {
  const bool rebuilt = list.reach2.size() != list.partner.size() || list.row_image.size() + 1 != list.first.size();
  if (!rebuilt) return;
  list.reach2.resize(list.partner.size());
  for (std::size_t i = 0; i + 1 < list.first.size(); ++i)
    for (std::uint32_t q = list.first[i]; q < list.first[i + 1]; ++q) {
      const std::uint32_t j = list.partner[q];
      const double reach_dist = p.radius[i] + p.radius[j] + model.pair[p.species[i]][p.species[j]].reach;
      list.reach2[q] = reach_dist * reach_dist;
    }
  mark_image_rows(p, list, box);
  buf.team = 0;  // the split (below) is the list's
}

// This thread's rows, inside a pass's parallel region. One thread walks every row and sums
// straight into p.f / p.t. A team splits the rows into static blocks (ForceBuffers): each thread
// sums its own particles' forces into p.f / p.t and a partner in another block into its foreign
// buffer (`slot`), added after the loop (add_foreign_shares). The thread's rows of p.f / p.t are
// zeroed here: nobody else writes them before the loop's end.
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
  for (std::vector<double>* a : {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz})
    std::fill(a->begin() + static_cast<std::ptrdiff_t>(r.row_lo), a->begin() + static_cast<std::ptrdiff_t>(r.row_hi), 0.0);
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

// True when the packed pass pays: some species pair has repulsion or lubrication, so that most
// pairs in reach need Eqs. (15)-(16) and (35). A dry packing (granular: 4% of the listed pairs in
// reach, all of them contacts) keeps the one loop.
inline bool packed_pays(const InteractionModel& model) {
  const int ns = static_cast<int>(model.species.size());
  for (int r = 0; r < ns && r < 2; ++r)
    for (int s = 0; s < ns && s < 2; ++s)
      if (model.pair[r][s].repulsion || model.pair[r][s].lubrication) return true;
  return false;
}

// The packed pass (above) over this thread's rows: no stress tallies.
template <bool kLeesEdwards>
void packed_pass_rows(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                      const AmbientShear& flow, double dt, ForceBuffers& buf, const TeamRows& rows) {
  const double lub_shear = flow.lubrication_relative_to_flow ? flow.shear_rate : 0.0;  // as pair_pass
  LaneConstants lanes[4];
  for (int r = 0; r < 2; ++r)
    for (int s = 0; s < 2; ++s) lanes[2 * r + s] = lane_constants(model.pair[r][s]);
  {
    const PackedPass pass{p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(),
                          p.wx.data(), p.wy.data(), p.wz.data(), p.radius.data(),
                          p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data(),
                          rows.slot, rows.ff,
                          PairHistory{list.shear_x.data(), list.shear_y.data(), list.shear_z.data(), list.touching.data()},
                          lanes, &model, flow.flow_velocity, flow.flow_rotation, box.le_velocity, lub_shear,
                          0.5 * lub_shear, dt};
    packed_rows<kLeesEdwards>(rows.row_lo, rows.row_hi, pass, box, p.species.data(), list.first.data(),
                              list.partner.data(), list.reach2.data(), list.partner.size(), list.row_image.data());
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
        fx[j] -= f.x;
        fy[j] -= f.y;
        fz[j] -= f.z;
        tx[j] += torque_s.x;
        ty[j] += torque_s.y;
        tz[j] += torque_s.z;
      }
      if (!in_reach) continue;  // fr_sum, tr_sum are zero: p.f / p.t unchanged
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

// The pass of a step without tallies, over this thread's rows: the packed pass where it pays,
// the one loop otherwise; the box kind chosen at compile time.
void untallied_pass_rows(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                         const AmbientShear& flow, double dt, ForceBuffers& buf, const TeamRows& rows) {
  const bool packed = packed_pays(model);
  if (box.lees_edwards) {
    if (packed) packed_pass_rows<true>(p, list, model, box, flow, dt, buf, rows);
    else pair_pass_rows<false, true>(p, list, model, box, flow, dt, buf, nullptr, rows);
  } else {
    if (packed) packed_pass_rows<false>(p, list, model, box, flow, dt, buf, rows);
    else pair_pass_rows<false, false>(p, list, model, box, flow, dt, buf, nullptr, rows);
  }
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
  double fbx = 0, fby = 0, fbz = 0, ftx = 0, fty = 0, ftz = 0;
  long contacts = 0;
#pragma omp parallel for schedule(static) reduction(+ : fbx, fby, fbz, ftx, fty, ftz, contacts) if (n >= kParallelThreshold)
  for (std::size_t q = 0; q < n; ++q)
    wall_forces_on(p, model, Lz, wall_velocity, dt, candidates[q], fbx, fby, fbz, ftx, fty, ftz, contacts);
  if (tally) {
    tally->force_bottom = {fbx, fby, fbz};
    tally->force_top = {ftx, fty, ftz};
    tally->contacts = contacts;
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
