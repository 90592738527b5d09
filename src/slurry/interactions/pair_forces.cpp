#include "slurry/core/parallel.hpp"
#include "slurry/interactions/pair_forces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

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

// The hot loop. kTally: accumulate stresses (sampling steps only, so other steps stay lean).
template <bool kTally>
void pair_pass(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
               const AmbientShear& flow, double dt, ForceBuffers& buf, PairTally* tally) {
  const std::size_t n = p.size(), n_owned = p.owned();
  const int ns = static_cast<int>(model.species.size());
  // The undisturbed flow's rotation rate, omega = curl(u)/2 = (0, gamma-dot/2, 0).
  // Used only with lubrication.frame = "flow"; the default takes the particles' own velocities.
  const double lub_shear = flow.lubrication_relative_to_flow ? flow.shear_rate : 0.0;
  const Vec3 omega_flow{0.0, 0.5 * lub_shear, 0.0};
  const Vec3* const flow_u = flow.flow_velocity;  // resolved fluid (null otherwise)
  const Vec3* const flow_w = flow.flow_rotation;
  // The pairs' squared reach, once per neighbour rebuild (NeighborList::reach2): the same
  // product (a_r + a_s + reach) * (a_r + a_s + reach) that the loop compared against before.
  const bool rebuilt = list.reach2.size() != list.partner.size();
  if (rebuilt) {
    list.reach2.resize(list.partner.size());
    for (std::size_t i = 0; i + 1 < list.first.size(); ++i)
      for (std::uint32_t q = list.first[i]; q < list.first[i + 1]; ++q) {
        const std::uint32_t j = list.partner[q];
        const double reach_dist = p.radius[i] + p.radius[j] + model.pair[p.species[i]][p.species[j]].reach;
        list.reach2[q] = reach_dist * reach_dist;
      }
  }
  if (rebuilt) buf.team = 0;  // the split (below) is the list's
#pragma omp parallel if (n >= kParallelThreshold)
  {
    const int t = omp_get_thread_num();
    const int team = omp_get_num_threads();
    // One thread walks every row and sums straight into p.f / p.t. A team splits the rows into
    // static blocks (ForceBuffers): each thread sums its own particles' forces into p.f / p.t
    // and a partner in another block into its foreign buffer (`slot`), added after the loop.
    const bool direct = team == 1;
    if (!direct) {
      const bool stale = !buf.fits(team, n, list.partner.size());
#pragma omp barrier
      if (stale) {
#pragma omp single
        buf.build(team, list.first, list.partner);
      }
    }
    const std::size_t row_lo = direct ? 0 : buf.row_begin[t];
    const std::size_t row_hi = direct ? n : buf.row_begin[t + 1];
    const std::int32_t* __restrict slot = direct ? nullptr : buf.slot.data();
    double* __restrict ff = direct ? nullptr : buf.f[t].data();
    if (!direct) std::fill(buf.f[t].begin(), buf.f[t].end(), 0.0);
    double* __restrict fx = p.fx.data();
    double* __restrict fy = p.fy.data();
    double* __restrict fz = p.fz.data();
    double* __restrict tx = p.tx.data();
    double* __restrict ty = p.ty.data();
    double* __restrict tz = p.tz.data();
    // This thread's rows are its to zero: nobody else writes them before the loop's end.
    for (double* a : {fx, fy, fz, tx, ty, tz}) std::fill(a + row_lo, a + row_hi, 0.0);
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
    for (std::size_t i = row_lo; i < row_hi; ++i) {
      const Vec3 xr{px[i], py[i], pz[i]};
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
      for (std::uint32_t q = first[i]; q < first[i + 1]; ++q) {
        const std::uint32_t j = partner[q];
        if (q + kPrefetchAhead < n_pairs) {
          // The partner a few pairs ahead: its position loads are the screening's cache misses
          // once the arrays outgrow the caches (docs/performance.md, "Linear cost and memory").
          const std::uint32_t ja = partner[q + kPrefetchAhead];
          __builtin_prefetch(px + ja);
          __builtin_prefetch(py + ja);
          __builtin_prefetch(pz + ja);
        }
        int zs;
        const Vec3 d = bx.minimum_image(Vec3{px[j] - xr.x, py[j] - xr.y, pz[j] - xr.z}, zs);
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
    // The other threads' shares of this block's particles, in thread order. (`direct` is the
    // same for the whole team, so every thread meets the same barriers.)
    if (!direct) {
#pragma omp barrier
      for (int u = 0; u < team; ++u) {
        if (u == t) continue;
        const std::vector<std::uint32_t>& js = buf.foreign[u];
        const double* b = buf.f[u].data();
        const auto k0 = std::lower_bound(js.begin(), js.end(), static_cast<std::uint32_t>(row_lo)) - js.begin();
        const auto k1 = std::lower_bound(js.begin(), js.end(), static_cast<std::uint32_t>(row_hi)) - js.begin();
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
  }
  (void)ns;
}

}  // namespace

void set_pair_forces(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                     const AmbientShear& flow, double dt, ForceBuffers& buffers, PairTally* tally) {
  if (tally) pair_pass<true>(p, list, model, box, flow, dt, buffers, tally);
  else pair_pass<false>(p, list, model, box, flow, dt, buffers, nullptr);
}

void wall_candidates(const ParticleSet& p, const InteractionModel& model, const Box& box, double skin,
                     std::vector<std::uint32_t>& out) {
  out.clear();
  for (std::size_t i = 0; i < p.owned(); ++i) {
    const double lim = model.wall[p.species[i]].reach + p.radius[i] + skin;
    if (p.z[i] < lim || box.L.z - p.z[i] < lim) out.push_back(static_cast<std::uint32_t>(i));
  }
}

void add_wall_forces(ParticleSet& p, const InteractionModel& model, const Box& box, double wall_velocity,
                     const AmbientShear& flow, double dt, const std::vector<std::uint32_t>& candidates,
                     WallTally* tally) {
  (void)flow;  // sphere-wall lubrication uses the velocity relative to the wall (docs/physics.md)
  const std::size_t n = candidates.size();
  const double Lz = box.L.z;
  double fbx = 0, fby = 0, fbz = 0, ftx = 0, fty = 0, ftz = 0;
  long contacts = 0;
#pragma omp parallel for schedule(static) reduction(+ : fbx, fby, fbz, ftx, fty, ftz, contacts) if (n >= kParallelThreshold)
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t i = candidates[q];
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
  if (tally) {
    tally->force_bottom = {fbx, fby, fbz};
    tally->force_top = {ftx, fty, ftz};
    tally->contacts = contacts;
  }
}

}  // namespace slurry
