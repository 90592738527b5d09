#include "slurry/coupling/fluid_particle_coupling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>

#include <fmt/core.h>

#include "slurry/core/error.hpp"
#include "slurry/core/parallel.hpp"
#include "slurry/coupling/drag.hpp"
#include "slurry/coupling/coupling_lanes.hpp"
#include "slurry/coupling/fluid_stress_sampling.hpp"
#include "slurry/coupling/particle_chunks.hpp"

namespace slurry {

namespace {

double sphere_volume(double a) { return 4.0 / 3.0 * std::numbers::pi * a * a * a; }

// The re-sorts below run after every neighbour build: each fills a scratch array kept from call
// to call and swaps it in (a fresh array per call was a fresh mapping of pages for the kernel to
// fault in and zero, every time). The arrays trade blocks with the scratch: the same blocks, each
// still on its own line of the page (core/staggered_allocator.hpp).
template <class T, class A>
void permute(std::vector<T, A>& v, const std::vector<std::size_t>& from, std::vector<T, A>& scratch) {
  if (v.size() != from.size()) return;
  scratch.resize(v.size());
  for (std::size_t r = 0; r < from.size(); ++r) scratch[r] = v[from[r]];
  v.swap(scratch);
}

void permute3(std::array<ParticleArray, 3>& v, const std::vector<std::size_t>& from, ParticleArray& scratch) {
  for (ParticleArray& c : v) permute(c, from, scratch);
}

void permute_rows(ParticleCellShares& s, const std::vector<std::size_t>& from, ParticleCellShares& scratch) {
  if (s.particles() != from.size()) return;
  ParticleCellShares& out = scratch;
  out.offset.resize(from.size() + 1);
  out.offset[0] = 0;
  out.share.clear();
  out.share.reserve(s.share.size());
  for (std::size_t r = 0; r < from.size(); ++r) {
    for (const CellShare& c : s.of(from[r])) out.share.push_back(c);
    out.offset[r + 1] = out.share.size();
  }
  std::swap(s, out);
}

// The per-DEM-step rows: f += beta (u_e - v) + F_b (Eqs. 18, 14), and the drag into the interval's sum.
void add_drag_rows(std::size_t m, const double* __restrict beta, const double* __restrict uex,
                   const double* __restrict uey, const double* __restrict uez, const double* __restrict vx,
                   const double* __restrict vy, const double* __restrict vz, const double* __restrict fbx,
                   const double* __restrict fby, const double* __restrict fbz, double* __restrict fx,
                   double* __restrict fy, double* __restrict fz, double* __restrict ax, double* __restrict ay,
                   double* __restrict az) {
  for (std::size_t r = 0; r < m; ++r) {
    const double b = beta[r];
    const double fdx = b * (uex[r] - vx[r]), fdy = b * (uey[r] - vy[r]), fdz = b * (uez[r] - vz[r]);
    fx[r] += fdx + fbx[r];
    fy[r] += fdy + fby[r];
    fz[r] += fdz + fbz[r];
    ax[r] += fdx;
    ay[r] += fdy;
    az[r] += fdz;
  }
}

// Eq. (25) on particle r: 8 pi eta a^3 (omega_e - omega_r), torque_coeff = 8 pi eta.
inline void add_stokes_torque_on(ParticleSet& p, const std::vector<Vec3>& omega_fluid, double torque_coeff, std::size_t r) {
  const double a = p.radius[r];
  const Vec3 l = (torque_coeff * a * a * a) * (omega_fluid[r] - p.angular_velocity(r));
  p.tx[r] += l.x;
  p.ty[r] += l.y;
  p.tz[r] += l.z;
}

}  // namespace

FluidParticleCoupling::FluidParticleCoupling(const FluidGrid& grid, const FluidParams& fluid, CouplingParams params,
                                             const Comm& comm)
    : comm_(&comm), grid_(grid), rho_(fluid.density), eta_(fluid.viscosity), params_(params) {
  if (!(params_.min_void_fraction > 0.0 && params_.min_void_fraction < 1.0))
    throw InputError("coupling.min_void_fraction", fmt::format("{:g}", params_.min_void_fraction), "in (0, 1)");
  const std::size_t n = grid_.owned_cells();
  solid_volume_.assign(n, 0.0);
  eps_.assign(n, 1.0);
  n_beta_.assign(n, 0.0);
  u_p_.assign(n, Vec3{});
  body_force_.assign(n, Vec3{});
  drag_sum_cell_.assign(n, Vec3{});
}

// Per-particle data are stored in the order of the last call; if the caller re-sorted the
// particles since (neighbour-list rebuild), find each particle's old row through its id.
void FluidParticleCoupling::follow_ids(const ParticleSet& p) {
  const std::size_t n = p.owned();
  if (ids_.size() != n) return;  // a new set: nothing to carry over (checked by the callers)
  if (std::equal(ids_.begin(), ids_.end(), p.id.begin())) return;
  const auto not_unique = [] {
    return RuntimeFailure("fluid-particle coupling: particle ids are not unique, cannot follow a re-sort");
  };
  const auto unknown = [](std::int64_t id) {
    return RuntimeFailure(fmt::format("fluid-particle coupling: particle id {} unknown since the last coupling "
                                      "(call to_fluid after inserting particles)", id));
  };
  std::vector<std::size_t>& from = follow_from_;
  from.resize(n);
  const auto [lo, hi] = std::minmax_element(ids_.begin(), ids_.end());
  constexpr std::size_t kNone = ~std::size_t{0};
  const std::uint64_t id_span = static_cast<std::uint64_t>(*hi) - static_cast<std::uint64_t>(*lo);  // no overflow
  if (id_span < 4 * static_cast<std::uint64_t>(n)) {
    // Dense ids (0..N-1, or a rank's share of them): a table by id instead of a hash map; it
    // runs after every neighbour build of a resolved run.
    const std::int64_t base = *lo;
    std::vector<std::size_t>& row = follow_row_;
    row.assign(static_cast<std::size_t>(id_span) + 1, kNone);
    for (std::size_t r = 0; r < n; ++r) {
      std::size_t& slot = row[static_cast<std::size_t>(ids_[r] - base)];
      if (slot != kNone) throw not_unique();
      slot = r;
    }
    for (std::size_t r = 0; r < n; ++r) {
      const std::int64_t id = p.id[r];
      const std::size_t at = id >= base && id <= *hi ? row[static_cast<std::size_t>(id - base)] : kNone;
      if (at == kNone) throw unknown(id);
      from[r] = at;
    }
  } else {
    std::unordered_map<std::int64_t, std::size_t> row;
    row.reserve(n);
    for (std::size_t r = 0; r < n; ++r)
      if (!row.emplace(ids_[r], r).second) throw not_unique();
    for (std::size_t r = 0; r < n; ++r) {
      const auto it = row.find(p.id[r]);
      if (it == row.end()) throw unknown(p.id[r]);
      from[r] = it->second;
    }
  }
  ParticleArray& sd = permute_scratch_;
  std::vector<Vec3>& sv = permute_scratch3_;
  permute(beta_, from, sd);
  permute3(drag_sum_, from, sd);
  permute3(buoyancy_, from, sd);
  permute(omega_fluid_, from, sv);
  permute3(fluid_velocity_, from, sd);
  permute(share_bounds_, from, bounds_scratch_);
  permute(share_radius_, from, sd);
  permute_rows(shares_, from, shares_scratch_);  // to_fluid overwrites the scratch
  ids_.assign(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(n));
}

void FluidParticleCoupling::to_fluid(const ParticleSet& p, FluidSolver& fluid) {
  const FluidGrid& g = grid_;
  if (fluid.grid().nx() != g.nx() || fluid.grid().ny() != g.ny() || fluid.grid().nz() != g.nz() ||
      fluid.grid().length(0) != g.length(0) || fluid.grid().length(1) != g.length(1) ||
      fluid.grid().length(2) != g.length(2))
    throw InputError("fluid-particle coupling", "a fluid grid other than the coupling's", "the same FluidGrid");
  const std::size_t n = p.owned(), nc = g.owned_cells();
  const double vc = g.cell_volume();
  const bool distributed = comm_->distributed();
  follow_ids(p);

  // Steps 1-3's per-cell sums, in fixed chunks of rows (particle_chunks.hpp: the same bits for
  // any team); per chunk, one pass over its rows:
  // 1. The drag the particles received over the interval that ends now (Eq. 19): its mean per
  //    particle, given to the cells with the shares that were in force during the interval
  //    (the old row, read before the new one replaces it).
  // 2. Divided approach at the current positions: solid volume per cell, eps (clamped, below). A
  //    particle that moved less than its slack along each axis since its row was computed keeps
  //    its row (the same cells and fractions that recomputing would give).
  // 3 (sums). Solid momentum per cell, divided by the solid volume below.
  // The new rows go to the chunk's own buffer, then into place once every chunk's length is known.
  const bool have_interval = steps_accumulated_ > 0 && drag_sum_[0].size() == n && shares_.particles() == n;
  std::fill(drag_sum_cell_.begin(), drag_sum_cell_.end(), Vec3{});
  std::fill(solid_volume_.begin(), solid_volume_.end(), 0.0);
  std::fill(u_p_.begin(), u_p_.end(), Vec3{});
  Vec3 particle_total{};
  split_into_chunks(n, chunks_);
  const std::size_t n_chunks = chunks_.size();
  row_slot_.resize(n);
  {
    const double inv = have_interval ? 1.0 / static_cast<double>(steps_accumulated_) : 0.0;
    const bool known = shares_.particles() == n && share_bounds_.size() == n && share_radius_.size() == n;
    if (!known) {
      share_bounds_.assign(n, ShareBounds::none());
      share_radius_.assign(n, -1.0);
    }
    double* acc[3] = {drag_sum_[0].data(), drag_sum_[1].data(), drag_sum_[2].data()};
    constexpr std::size_t kW = 7;  // per cell: the drag (3), the solid volume, the solid momentum (3)
    ParticleCellShares& out = shares_scratch_;
    double* vsol = solid_volume_.data();
    Vec3* mom = u_p_.data();
    Vec3* dcell = drag_sum_cell_.data();
    // The table's radii as the last call left them, NaN where unused.
    std::array<double, kTabulatedRadii> radii;
    radii.fill(std::numeric_limits<double>::quiet_NaN());
    std::copy(radii_.begin(), radii_.begin() + n_radii_, radii.begin());
    static_assert(kTabulatedRadii == 4, "the slot selects below name four entries");
    const int n_radii = n_radii_;
    // One parallel region, three passes (a fork per pass costs a wake-up of the team under
    // OMP_WAIT_POLICY=passive, ./run's default).
#pragma omp parallel if (n >= kParallelThreshold)
    {
#pragma omp for schedule(static)
      for (std::size_t k = 0; k < n_chunks; ++k) {
        ParticleChunk& ch = chunks_[k];
        ch.share.clear();
        ch.row_end.resize(ch.end - ch.begin);
        ch.open_sums(nc, kW);
        ch.new_radius = false;
        Vec3 total{};
        for (std::size_t r = ch.begin; r < ch.end; ++r) {
          Vec3 f{};  // without an interval, adds of +0 leave the drag sums 0
          if (have_interval) {
            f = Vec3{acc[0][r], acc[1][r], acc[2][r]} * inv;
            acc[0][r] = acc[1][r] = acc[2][r] = 0.0;  // the sums of the interval that starts now
            total += f;
          }
          const Vec3 x = p.position(r);
          const double a = p.radius[r];
          // The row's slot in the beta table (selects, no branch: the radii alternate at random;
          // unused entries are NaN, equal to nothing).
          std::uint8_t slot = n_radii < kTabulatedRadii ? kNewSlot : kNoSlot;
          slot = a == radii[3] ? std::uint8_t{3} : slot;
          slot = a == radii[2] ? std::uint8_t{2} : slot;
          slot = a == radii[1] ? std::uint8_t{1} : slot;
          slot = a == radii[0] ? std::uint8_t{0} : slot;
          row_slot_[r] = slot;
          ch.new_radius |= slot == kNewSlot;
          const double vp = sphere_volume(a);
          const Vec3 u = p.velocity(r);
          auto add_drag = [&](const CellShare& c) {
            double* s = ch.at(c.cell, kW);
            s[0] += c.fraction() * f.x;
            s[1] += c.fraction() * f.y;
            s[2] += c.fraction() * f.z;
          };
          auto add_solid = [&](const CellShare& c) {
            const double w = c.fraction() * vp;
            double* s = ch.at(c.cell, kW);
            s[3] += w;  // as solid_volume_per_cell
            s[4] += w * u.x;  // Eq. (21)'s numerator
            s[5] += w * u.y;
            s[6] += w * u.z;
          };
          if (known && a == share_radius_[r] && share_bounds_[r].holds(x)) {
            // The row kept: one loop for the interval's drag and the new sums (each sum still
            // receives its terms in row order).
            for (const CellShare& c : shares_.of(r)) {
              add_drag(c);
              add_solid(c);
              ch.share.push_back(c);
            }
          } else {
            if (have_interval)
              for (const CellShare& c : shares_.of(r)) add_drag(c);
            const std::size_t before = ch.share.size();
            ShareReach reach;
            divided_shares(g, x, a, ch.share, reach);
            share_bounds_[r] = ShareBounds::around(x, reach);
            share_radius_[r] = a;
            for (std::size_t m = before; m < ch.share.size(); ++m) add_solid(ch.share[m]);
          }
          ch.row_end[r - ch.begin] = ch.share.size();
        }
        ch.particle_total = total;
      }
#pragma omp single
      {
        std::size_t shares_total = 0;
        for (ParticleChunk& ch : chunks_) {
          ch.base = shares_total;
          shares_total += ch.share.size();
          particle_total += ch.particle_total;
          // Radii met for the first time (the first call, or new particles): into the table in
          // row order while it has room.
          if (!ch.new_radius) continue;
          for (std::size_t r = ch.begin; r < ch.end; ++r) {
            if (row_slot_[r] != kNewSlot) continue;
            const double a = p.radius[r];
            int m = 0;
            while (m < n_radii_ && radii_[static_cast<std::size_t>(m)] != a) ++m;
            if (m == n_radii_ && n_radii_ < kTabulatedRadii) radii_[static_cast<std::size_t>(n_radii_++)] = a;
            row_slot_[r] = m < n_radii_ ? static_cast<std::uint8_t>(m) : kNoSlot;
          }
        }
        out.offset.resize(n + 1);
        out.offset[0] = 0;
        out.share.resize(shares_total);
      }
      // The new rows into place.
#pragma omp for schedule(static)
      for (std::size_t k = 0; k < n_chunks; ++k) {
        const ParticleChunk& ch = chunks_[k];
        std::copy(ch.share.begin(), ch.share.end(), out.share.begin() + static_cast<std::ptrdiff_t>(ch.base));
        for (std::size_t r = ch.begin; r < ch.end; ++r) out.offset[r + 1] = ch.base + ch.row_end[r - ch.begin];
      }
      // The chunks' sums, per cell in chunk order.
#pragma omp for schedule(static)
      for (std::size_t c = 0; c < nc; ++c)
        for (ParticleChunk& ch : chunks_) {
          const double* s = ch.at(static_cast<std::uint32_t>(c), kW);
          dcell[c] += Vec3{s[0], s[1], s[2]};
          vsol[c] += s[3];
          mom[c] += Vec3{s[4], s[5], s[6]};
        }
    }  // omp parallel
    std::swap(shares_, shares_scratch_);
    // The cells this rank's particles touch (before the sum over ranks): the drag table's cells.
    holds_solid_.resize(nc);
    for (std::size_t c = 0; c < nc; ++c) holds_solid_[c] = vsol[c] > 0.0;
  }
  exchange_.steps = have_interval ? static_cast<std::size_t>(steps_accumulated_) : 0;
  if (distributed) {  // the sums of every rank's particles, in one reduction
    std::vector<double> buf(4 * nc);
    for (std::size_t c = 0; c < nc; ++c) {
      buf[4 * c] = solid_volume_[c];
      buf[4 * c + 1] = u_p_[c].x;
      buf[4 * c + 2] = u_p_[c].y;
      buf[4 * c + 3] = u_p_[c].z;
    }
    comm_->sum(buf);
    for (std::size_t c = 0; c < nc; ++c) {
      solid_volume_[c] = buf[4 * c];
      u_p_[c] = {buf[4 * c + 1], buf[4 * c + 2], buf[4 * c + 3]};
    }
  }
  clamped_ = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    const double eps = 1.0 - solid_volume_[c] / vc;
    if (eps < params_.min_void_fraction) ++clamped_;
    eps_[c] = std::max(eps, params_.min_void_fraction);
  }
  if (params_.void_fraction_relaxation > 1) {
    if (eps_filtered_.size() != nc) eps_filtered_ = eps_;  // the first coupling starts unfiltered
    const double w = 1.0 / params_.void_fraction_relaxation;
    for (std::size_t c = 0; c < nc; ++c) {
      eps_filtered_[c] += w * (eps_[c] - eps_filtered_[c]);
      eps_[c] = eps_filtered_[c];
    }
  }

  // 3. Solid velocity per cell, Eq. (21), weighted by the particle volume in the cell. A cell
  //    without solid gets the fluid's own velocity: <u>_p is undefined there, and the solver
  //    averages u_p to the faces (for the drag and the mixture velocity u_v of Eq. 38 on the
  //    faces next to a solid-holding cell), where 0 would pull u_v and the drag towards rest.
  std::vector<Vec3> u_cell(nc);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) u_cell[g.packed_index(i, j, k)] = fluid.cell_velocity(i, j, k);
  for (std::size_t c = 0; c < nc; ++c) u_p_[c] = solid_volume_[c] > 0 ? u_p_[c] / solid_volume_[c] : u_cell[c];

  // 4. Drag coefficients, Eqs. (20)-(23), with the cell's eps and slip |<u>_e - <u>_p|
  //    (<u>_e at the cell centre), per particle radius:
  //    beta_r = sum_c w_rc beta_c(a_r),   n beta_c V_c = sum_r w_rc beta_c(a_r).
  std::vector<double> slip(nc);
  for (std::size_t c = 0; c < nc; ++c) slip[c] = norm(u_cell[c] - u_p_[c]);
  //    beta_c(a) depends on the cell and the radius only: evaluated once per (cell, radius) for
  //    the first few distinct radii (a bidisperse set has two) over the cells the particles
  //    touch, directly beyond them. n beta in chunks as the sums above.
  beta_.resize(n);
  std::fill(n_beta_.begin(), n_beta_.end(), 0.0);
  const int n_radii = n_radii_;
  const std::array<double, kTabulatedRadii> radii = radii_;
  beta_table_.assign(kTabulatedRadii * nc, -1.0);  // -1: not evaluated (no particle of this rank there)
  constexpr std::size_t kTableCells = 256;  // per task: several cells per register (coupling_lanes.hpp)
  const std::size_t cell_blocks = (nc + kTableCells - 1) / kTableCells;
  const auto table_tasks = static_cast<std::ptrdiff_t>(static_cast<std::size_t>(n_radii) * cell_blocks);
#pragma omp parallel if (n >= kParallelThreshold)  // one region, three passes (as above)
  {
#pragma omp for schedule(static)
    for (std::ptrdiff_t m = 0; m < table_tasks; ++m) {
      const std::size_t k = static_cast<std::size_t>(m) / cell_blocks;
      const std::size_t c0 = static_cast<std::size_t>(m) % cell_blocks * kTableCells, c1 = std::min(nc, c0 + kTableCells);
      di_felice_table(radii[k], slip.data() + c0, eps_.data() + c0, holds_solid_.data() + c0, c1 - c0, rho_, eta_,
                      beta_table_.data() + k * nc + c0);
    }
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < n_chunks; ++k) {
      ParticleChunk& ch = chunks_[k];
      ch.open_sums(nc + kPaddedShares, 1);  // the padded terms' spare slots past the cells
      const auto spare = static_cast<std::uint32_t>(nc);
      for (std::size_t r = ch.begin; r < ch.end; ++r) {
        const double a = p.radius[r];
        const std::uint8_t slot = row_slot_[r];
        const std::span<const CellShare> row = shares_.of(r);
        double b = 0.0;
        if (slot != kNoSlot) {
          // The table: branch-free over the row (padded_share), the same sums.
          const double* tab = beta_table_.data() + static_cast<std::size_t>(slot) * nc;
          for (std::size_t j = 0; j < kPaddedShares; ++j) {
            const CellShare s = padded_share(row.data(), row.size(), j);
            const double bc = s.fraction() * tab[s.cell];
            b += bc;
            *ch.at(padded_target(s.cell, row.size(), j, spare), 1) += bc;
          }
          for (std::size_t j = kPaddedShares; j < row.size(); ++j) {
            const double bc = row[j].fraction() * tab[row[j].cell];
            b += bc;
            *ch.at(row[j].cell, 1) += bc;
          }
        } else {
          for (const CellShare& s : row) {
            const double bc = s.fraction() * di_felice_beta(a, slip[s.cell], eps_[s.cell], rho_, eta_);
            b += bc;
            *ch.at(s.cell, 1) += bc;
          }
        }
        beta_[r] = b;
      }
    }
#pragma omp for schedule(static)
    for (std::size_t c = 0; c < nc; ++c)
      for (ParticleChunk& ch : chunks_) n_beta_[c] += *ch.at(static_cast<std::uint32_t>(c), 1);
  }
  // 1'. No DEM step since the last coupling (first coupling, or particles inserted): the
  //     instantaneous drag at the coupling, with the new shares and beta.
  if (!have_interval) {
    for (std::size_t r = 0; r < n; ++r) {
      const Vec3 f = beta_[r] * (fluid.velocity_at(p.position(r)) - p.velocity(r));
      particle_total += f;
      for (const CellShare& s : shares_.of(r)) drag_sum_cell_[s.cell] += s.fraction() * f;
    }
  }
  if (distributed) {  // n beta, the drag handed over and its total: every rank's particles
    std::vector<double> buf(4 * nc + 3);
    for (std::size_t c = 0; c < nc; ++c) {
      buf[4 * c] = n_beta_[c];
      buf[4 * c + 1] = drag_sum_cell_[c].x;
      buf[4 * c + 2] = drag_sum_cell_[c].y;
      buf[4 * c + 3] = drag_sum_cell_[c].z;
    }
    buf[4 * nc] = particle_total.x;
    buf[4 * nc + 1] = particle_total.y;
    buf[4 * nc + 2] = particle_total.z;
    comm_->sum(buf);
    for (std::size_t c = 0; c < nc; ++c) {
      n_beta_[c] = buf[4 * c];
      drag_sum_cell_[c] = {buf[4 * c + 1], buf[4 * c + 2], buf[4 * c + 3]};
    }
    particle_total = {buf[4 * nc], buf[4 * nc + 1], buf[4 * nc + 2]};
  }
  for (double& v : n_beta_) v /= vc;

  // 5. The implicit drag n beta (u_e - u_p) as the solver will evaluate it on its faces (arithmetic
  //    means of the two cells, u_e on the face), at the current fluid velocity, brought back to
  //    the cells as the mean of each cell's two faces. The body force f_b = E - D/V then makes
  //    the fluid receive -D at the hand-over state: f_b - n beta (u_e - u_p) = -D/V, the
  //    implicit part only relaxing the change of u_e over the step (-n beta (u^{n+1} - u^n),
  //    zero at steady state). The solver averages f_b to the faces; in x, y the face sums equal
  //    the cell sums, so the fluid receives exactly -sum D. In z the wall faces carry no
  //    unknown: a wall cell's E takes the value of its interior face for its wall face (a
  //    uniform field then cancels face by face), and half of a wall cell's z-force D goes
  //    straight to the wall (exchange_.to_walls), as any force in the half-cell below the
  //    first interior z-face does in this discretisation.
  const FluidFields& f = fluid.fields();
  std::vector<Vec3> implicit(nc, Vec3{});
  auto wrap = [](int i, int n_) { return i < 0 ? i + n_ : (i >= n_ ? i - n_ : i); };
  auto component = [](Vec3& v, int d) -> double& { return d == 0 ? v.x : (d == 1 ? v.y : v.z); };
  std::vector<double> e_face(nc);  // the face on the low side of each cell, along d
  for (int d = 0; d < 3; ++d) {
    for (int k = 0; k < g.nz(); ++k)
      for (int j = 0; j < g.ny(); ++j)
        for (int i = 0; i < g.nx(); ++i) {
          const std::size_t c = g.packed_index(i, j, k);
          if (d == 2 && k == 0) continue;  // bottom wall face: filled below
          int lo[3] = {i, j, k};
          lo[d] -= 1;
          if (d < 2) lo[d] = wrap(lo[d], g.n(d));
          const std::size_t cl = g.packed_index(lo[0], lo[1], lo[2]);
          const double nb = 0.5 * (n_beta_[c] + n_beta_[cl]);
          const double up = 0.5 * (component(u_p_[c], d) + component(u_p_[cl], d));
          e_face[c] = nb * (f.velocity[d][g.index(i, j, k)] - up);
        }
    for (int k = 0; k < g.nz(); ++k)
      for (int j = 0; j < g.ny(); ++j)
        for (int i = 0; i < g.nx(); ++i) {
          const std::size_t c = g.packed_index(i, j, k);
          double lo_face, hi_face;
          if (d == 2) {
            const int nz = g.nz();
            lo_face = k == 0 ? e_face[g.packed_index(i, j, 1)] : e_face[c];
            hi_face = k == nz - 1 ? e_face[c] : e_face[g.packed_index(i, j, k + 1)];
          } else {
            int hi[3] = {i, j, k};
            hi[d] = wrap(hi[d] + 1, g.n(d));
            lo_face = e_face[c];
            hi_face = e_face[g.packed_index(hi[0], hi[1], hi[2])];
          }
          component(implicit[c], d) = 0.5 * (lo_face + hi_face);
        }
  }
  double to_walls = 0.0;
  for (int j = 0; j < g.ny(); ++j)
    for (int i = 0; i < g.nx(); ++i)
      to_walls += 0.5 * (drag_sum_cell_[g.packed_index(i, j, 0)].z + drag_sum_cell_[g.packed_index(i, j, g.nz() - 1)].z);
  exchange_.to_walls_z = to_walls;
  Vec3 fluid_total{};
  for (std::size_t c = 0; c < nc; ++c) {
    body_force_[c] = implicit[c] - drag_sum_cell_[c] / vc;
    fluid_total += vc * (body_force_[c] - implicit[c]);
  }
  exchange_.particle_drag = particle_total;
  exchange_.fluid_drag = fluid_total;

  fluid.set_phase_fields(eps_, n_beta_, u_p_);
  fluid.set_body_force(body_force_);

  // New interval (the drag sums were reset as they were read, with the interval above). The
  // sampled rows are written by the next sampling before they are read. ids_ already equals p.id
  // where the set is the same (follow_ids).
  if (ids_.size() != n) ids_.assign(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(n));
  for (int d = 0; d < 3; ++d) {
    if (!have_interval) drag_sum_[d].assign(n, 0.0);
    buoyancy_[d].resize(n);
    fluid_velocity_[d].resize(n);
  }
  steps_accumulated_ = 0;
  omega_fluid_.resize(n);
  ready_ = true;
  sampled_ = false;
  rotation_sampled_ = false;
}

void FluidParticleCoupling::sample_fluid(const ParticleSet& p, const FluidSolver& fluid, bool rotation) {
  const std::size_t n = p.owned();
  effective_stress_divergence(fluid, div_stress_);
  for (int d = 0; d < 3; ++d) {
    buoyancy_[d].resize(n);
    fluid_velocity_[d].resize(n);
  }
  // Blocks of rows; u_e(x_r), held until the next fluid step, several particles per register
  // (coupling/coupling_lanes.hpp: velocity_at's bits).
  constexpr std::size_t kBlock = 1024;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::size_t q = 0; q < blocks; ++q) {
    const std::size_t r0 = q * kBlock, r1 = std::min(n, r0 + kBlock);
    for (std::size_t r = r0; r < r1; ++r) {
      const std::span<const CellShare> row = shares_.of(r);
      Vec3 d{};
      for (std::size_t j = 0; j < kPaddedShares; ++j) {  // branch-free (padded_share), as the loop below
        const CellShare s = padded_share(row.data(), row.size(), j);
        d += s.fraction() * div_stress_[s.cell];
      }
      for (std::size_t j = kPaddedShares; j < row.size(); ++j) d += row[j].fraction() * div_stress_[row[j].cell];
      const Vec3 fb = -sphere_volume(p.radius[r]) * d;  // Eq. (14), first term
      buoyancy_[0][r] = fb.x;
      buoyancy_[1][r] = fb.y;
      buoyancy_[2][r] = fb.z;
    }
    sample_fluid_velocity(fluid, p.x.data(), p.y.data(), p.z.data(), r0, r1, fluid_velocity_[0].data(),
                          fluid_velocity_[1].data(), fluid_velocity_[2].data());
  }
  if (rotation) {
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
    for (std::size_t r = 0; r < n; ++r) omega_fluid_[r] = fluid_rotation_at(fluid, p.position(r));
    rotation_sampled_ = true;
  }
  sampled_ = true;
  sampled_fluid_step_ = fluid.steps();
  sampled_fluid_time_ = fluid.time();
}

bool FluidParticleCoupling::drag_rows_ready(const ParticleSet& p, const FluidSolver& fluid, bool stokes_torque) const {
  const std::size_t n = p.owned();
  const bool fluid_changed = fluid.steps() != sampled_fluid_step_ || fluid.time() != sampled_fluid_time_;
  return ready_ && sampled_ && !fluid_changed && (!stokes_torque || rotation_sampled_) && ids_.size() == n &&
         beta_.size() == n && fluid_velocity_[0].size() == n && drag_sum_[0].size() == n &&
         std::equal(ids_.begin(), ids_.end(), p.id.begin());
}

void FluidParticleCoupling::add_drag_rows_range(ParticleSet& p, bool stokes_torque, std::size_t lo, std::size_t hi) {
  if (hi <= lo) return;
  const std::size_t m = hi - lo;
  add_drag_rows(m, beta_.data() + lo, fluid_velocity_[0].data() + lo, fluid_velocity_[1].data() + lo,
                fluid_velocity_[2].data() + lo, p.vx.data() + lo, p.vy.data() + lo, p.vz.data() + lo,
                buoyancy_[0].data() + lo, buoyancy_[1].data() + lo, buoyancy_[2].data() + lo, p.fx.data() + lo,
                p.fy.data() + lo, p.fz.data() + lo, drag_sum_[0].data() + lo, drag_sum_[1].data() + lo,
                drag_sum_[2].data() + lo);
  if (stokes_torque) {
    const double torque_coeff = 8.0 * std::numbers::pi * eta_;  // as add_to_particles
    for (std::size_t r = lo; r < hi; ++r) add_stokes_torque_on(p, omega_fluid_, torque_coeff, r);
  }
}

Vec3 FluidParticleCoupling::add_to_particles(ParticleSet& p, const FluidSolver& fluid, bool stokes_torque, bool totals) {
  const std::size_t n = p.owned();
  if (!ready_ || ids_.size() != n || beta_.size() != n)
    throw RuntimeFailure(fmt::format("fluid-particle coupling: {} particles but the last to_fluid saw {} "
                                     "(call to_fluid first, and after inserting or removing particles)",
                                     n, beta_.size()));
  follow_ids(p);
  const bool fluid_changed = fluid.steps() != sampled_fluid_step_ || fluid.time() != sampled_fluid_time_;
  if (!sampled_ || fluid_changed || fluid_velocity_[0].size() != n)
    sample_fluid(p, fluid, stokes_torque);
  else if (stokes_torque && !rotation_sampled_)
    sample_fluid(p, fluid, true);

  const double torque_coeff = 8.0 * std::numbers::pi * eta_;  // Eq. (25): 8 pi eta a^3
  if (!totals) {
    // The simulation's path: the forces and the interval's drag sum only. The three totals are
    // reductions the step does not use; without them the loop is a plain stream over the rows.
    // Same per-particle arithmetic as below, so the forces are the same bits.
    // Blocks of rows, each a call with restrict-qualified arguments: with them the compiler
    // vectorises the loop (16 arrays are past its limit of runtime alias checks otherwise).
    constexpr std::size_t kBlock = 1024;
    const std::size_t blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
    for (std::size_t q = 0; q < blocks; ++q) {
      const std::size_t r0 = q * kBlock;
      add_drag_rows_range(p, false, r0, std::min(n, r0 + kBlock));
    }
    if (stokes_torque) {
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
      for (std::size_t r = 0; r < n; ++r) add_stokes_torque_on(p, omega_fluid_, torque_coeff, r);
    }
    ++steps_accumulated_;
    return {};
  }
  // The totals in thread order (ordered_totals): the same bits every run.
  const std::array<double, 9> t = ordered_totals<9>(n, [&](std::size_t r, double* acc) {  // drag, buoyancy, torque
    const Vec3 fd = beta_[r] * (particle_fluid_velocity(r) - p.velocity(r));  // Eq. (18)
    const Vec3 fb = particle_buoyancy(r);
    p.fx[r] += fd.x + fb.x;
    p.fy[r] += fd.y + fb.y;
    p.fz[r] += fd.z + fb.z;
    drag_sum_[0][r] += fd.x;
    drag_sum_[1][r] += fd.y;
    drag_sum_[2][r] += fd.z;
    acc[0] += fd.x;
    acc[1] += fd.y;
    acc[2] += fd.z;
    acc[3] += fb.x;
    acc[4] += fb.y;
    acc[5] += fb.z;
    if (stokes_torque) {
      const double a = p.radius[r];
      const Vec3 l = (torque_coeff * a * a * a) * (omega_fluid_[r] - p.angular_velocity(r));
      p.tx[r] += l.x;
      p.ty[r] += l.y;
      p.tz[r] += l.z;
      acc[6] += l.x;
      acc[7] += l.y;
      acc[8] += l.z;
    }
  });
  ++steps_accumulated_;
  buoyancy_total_ = {t[3], t[4], t[5]};
  torque_total_ = {t[6], t[7], t[8]};
  return {t[0], t[1], t[2]};
}

double FluidParticleCoupling::exchange_residual() const {
  return norm(exchange_.particle_drag + exchange_.fluid_drag);
}

// A row: id, beta, drag sum (3), buoyancy (3), fluid rotation (3), fluid velocity (3), the
// positions that keep its shares (low corner (3), radius, high corner (3)), number of shares,
// then (cell, points) per share.
void FluidParticleCoupling::pack_and_drop(std::span<const std::int64_t> ids, std::vector<double>& out) {
  const std::size_t n = ids_.size();
  if (ids.empty() || n == 0) return;  // before the first to_fluid nothing is held per particle
  if (share_bounds_.size() != n || share_radius_.size() != n) {
    // Not state (a restart does not have them): "unknown", so the next to_fluid recomputes the rows.
    share_bounds_.assign(n, ShareBounds::none());
    share_radius_.assign(n, -1.0);
  }
  bool rows_complete = beta_.size() == n && omega_fluid_.size() == n && share_bounds_.size() == n &&
                       share_radius_.size() == n && shares_.particles() == n;
  for (int d = 0; d < 3; ++d)
    rows_complete = rows_complete && drag_sum_[d].size() == n && buoyancy_[d].size() == n &&
                    fluid_velocity_[d].size() == n;
  if (!rows_complete) throw RuntimeFailure("fluid-particle coupling: per-particle rows out of step, cannot migrate");
  std::unordered_map<std::int64_t, std::size_t> row;
  row.reserve(n);
  for (std::size_t r = 0; r < n; ++r) row.emplace(ids_[r], r);
  std::vector<char> leaving(n, 0);
  for (const std::int64_t id : ids) {
    const auto it = row.find(id);
    if (it == row.end()) throw RuntimeFailure(fmt::format("fluid-particle coupling: particle id {} unknown, cannot migrate", id));
    const std::size_t r = it->second;
    leaving[r] = 1;
    const auto push3 = [&](const Vec3& v) { out.insert(out.end(), {v.x, v.y, v.z}); };
    const auto push_soa = [&](const std::array<ParticleArray, 3>& v) {
      out.insert(out.end(), {v[0][r], v[1][r], v[2][r]});
    };
    out.push_back(static_cast<double>(id));
    out.push_back(beta_[r]);
    push_soa(drag_sum_);
    push_soa(buoyancy_);
    push3(omega_fluid_[r]);
    push_soa(fluid_velocity_);
    push3(share_bounds_[r].lo);
    out.push_back(share_radius_[r]);
    push3(share_bounds_[r].hi);
    const auto sh = shares_.of(r);
    out.push_back(static_cast<double>(sh.size()));
    for (const CellShare& c : sh) out.insert(out.end(), {static_cast<double>(c.cell), static_cast<double>(c.points)});
  }
  // Compact the rows that stay.
  std::size_t w = 0;
  ParticleCellShares kept;
  kept.offset.push_back(0);
  for (std::size_t r = 0; r < n; ++r) {
    if (leaving[r]) continue;
    for (const CellShare& c : shares_.of(r)) kept.share.push_back(c);
    kept.offset.push_back(kept.share.size());
    ids_[w] = ids_[r];
    beta_[w] = beta_[r];
    for (int d = 0; d < 3; ++d) {
      drag_sum_[d][w] = drag_sum_[d][r];
      buoyancy_[d][w] = buoyancy_[d][r];
      fluid_velocity_[d][w] = fluid_velocity_[d][r];
    }
    omega_fluid_[w] = omega_fluid_[r];
    share_bounds_[w] = share_bounds_[r];
    share_radius_[w] = share_radius_[r];
    ++w;
  }
  for (auto* v : {&beta_, &share_radius_}) v->resize(w);
  omega_fluid_.resize(w);
  share_bounds_.resize(w);
  for (int d = 0; d < 3; ++d)
    for (auto* v : {&drag_sum_[d], &buoyancy_[d], &fluid_velocity_[d]}) v->resize(w);
  ids_.resize(w);
  shares_ = std::move(kept);
}

void FluidParticleCoupling::unpack(std::span<const double> in) {
  if (shares_.offset.empty()) shares_.offset.push_back(0);
  std::size_t at = 0;
  const auto get3 = [&] {
    const Vec3 v{in[at], in[at + 1], in[at + 2]};
    at += 3;
    return v;
  };
  const auto get_soa = [&](std::array<ParticleArray, 3>& v) {
    for (int d = 0; d < 3; ++d) v[d].push_back(in[at++]);
  };
  while (at < in.size()) {
    ids_.push_back(static_cast<std::int64_t>(in[at++]));
    beta_.push_back(in[at++]);
    get_soa(drag_sum_);
    get_soa(buoyancy_);
    omega_fluid_.push_back(get3());
    get_soa(fluid_velocity_);
    ShareBounds b;
    b.lo = get3();
    share_radius_.push_back(in[at++]);
    b.hi = get3();
    share_bounds_.push_back(b);
    const auto k = static_cast<std::size_t>(in[at++]);
    for (std::size_t q = 0; q < k; ++q, at += 2)
      shares_.share.push_back({static_cast<std::uint32_t>(in[at]), static_cast<std::uint32_t>(in[at + 1])});
    shares_.offset.push_back(shares_.share.size());
  }
}

}  // namespace slurry
