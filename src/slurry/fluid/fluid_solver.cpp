#include "slurry/fluid/fluid_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <fmt/core.h>

#include "slurry/core/error.hpp"
#include "slurry/domain/decomposition.hpp"
#include "slurry/fluid/boundary_conditions.hpp"
#include "slurry/fluid/convection.hpp"
#include "slurry/fluid/line_pressure_solver.hpp"
#include "slurry/fluid/spectral_pressure_solver.hpp"
#include "slurry/fluid/mixture_viscosity.hpp"
#include "slurry/fluid/viscous_stress.hpp"

namespace slurry {

namespace {

bool finite3(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::string cell_key(const std::string& what, const FluidGrid& g, std::size_t n) {
  const std::size_t nx = static_cast<std::size_t>(g.nx()), ny = static_cast<std::size_t>(g.ny());
  return fmt::format("{}[cell {},{},{}]", what, n % nx, (n / nx) % ny, n / (nx * ny));
}

void make_vector(FaceVector& v, std::size_t n) {
  for (auto& c : v) c.assign(n, 0.0);
}

// The uniform initial state (clear fluid at rest, no drag) on n entries.
void make_uniform(FluidFields& f, std::size_t n) {
  f.void_fraction.assign(n, 1.0);
  f.void_fraction_old.assign(n, 1.0);
  f.pressure.assign(n, 0.0);
  f.drag_coefficient.assign(n, 0.0);
  make_vector(f.solid_velocity, n);
  make_vector(f.body_force, n);
  make_vector(f.velocity, n);
}

}  // namespace

namespace {

// This rank's part of the grid (docs/mpi.md, "Fluid"). The whole grid on one rank, with
// fluid.partition = "whole", and with "auto" below kAutoPartitionCellsPerRank cells per rank.
// Otherwise bricks: like the particles' decomposition p.bricks ("bricks"; "auto" where every axis
// has at least as many cells as bricks), or z-slabs ("z-slabs", or "auto" where the particles'
// bricks do not fit the grid; the whole grid where there are fewer z-layers than ranks). Along
// each axis brick b of p holds the cells [b n / p, (b + 1) n / p); rank = bx + px (by + py bz), as
// for the particles, so that with n a multiple of p a rank's cells are its particles' brick.
FluidGrid rank_part(const FluidGrid& whole, const Comm& comm, const FluidParams& params, std::array<int, 3>& parts) {
  const int ranks = comm.size(), r = comm.rank();
  parts = {1, 1, 1};
  const std::string& partition = params.partition;
  if (ranks < 2 || partition == "whole") return whole;
  const std::array<int, 3> n = {whole.nx(), whole.ny(), whole.nz()};
  const long cells = static_cast<long>(n[0]) * n[1] * n[2];
  if (partition == "auto" && cells < kAutoPartitionCellsPerRank * ranks) return whole;
  std::array<int, 3> p = params.bricks;
  if (p[0] <= 0) p = {1, 1, ranks};  // no particle decomposition given: z-slabs
  const bool fits = p[0] * p[1] * p[2] == ranks && p[0] <= n[0] && p[1] <= n[1] && p[2] <= n[2];
  if (partition == "bricks" && !fits)
    throw InputError("fluid.partition", "\"bricks\"",
                     fmt::format("a grid with at least as many cells as bricks along each axis: domain.cells = [{}, {}, "
                                 "{}], domain.decomposition = [{}, {}, {}] (or fluid.partition = \"z-slabs\" / \"whole\")",
                                 n[0], n[1], n[2], p[0], p[1], p[2]));
  if (partition == "z-slabs" || !fits) {
    if (n[2] < ranks) return whole;
    p = {1, 1, ranks};
  }
  parts = p;
  const std::array<int, 3> b = {r % p[0], (r / p[0]) % p[1], r / (p[0] * p[1])};
  const auto rank_of = [&](std::array<int, 3> q) { return q[0] + p[0] * (q[1] + p[1] * q[2]); };
  std::array<int, 3> lo{}, hi{};
  FluidGrid::Neighbours nb{};
  for (int d = 0; d < 3; ++d) {
    const auto cut = [&](int q) { return static_cast<int>(static_cast<long long>(q) * n[d] / p[d]); };
    lo[d] = cut(b[d]);
    hi[d] = cut(b[d] + 1);
    for (int s = 0; s < 2; ++s) {
      std::array<int, 3> q = b;
      q[d] += s == 0 ? -1 : 1;
      if (d == 2 && (q[2] < 0 || q[2] >= p[2])) {
        nb[d][s] = -1;  // a wall
        continue;
      }
      q[d] = (q[d] + p[d]) % p[d];  // x and y: across the periodic face
      nb[d][s] = rank_of(q);
    }
  }
  return FluidGrid::brick(whole, lo, hi, comm, nb);
}

}  // namespace

FluidSolver::FluidSolver(const FluidParams& params, std::unique_ptr<PressureSolver> pressure_solver, const Comm& comm)
    : params_((validate(params), params)), whole_grid_(params.box_size, params.cells),
      grid_(rank_part(whole_grid_, comm, params, parts_)),
      pressure_solver_(pressure_solver ? std::move(pressure_solver) : std::make_unique<SpectralPcgPressureSolver>()) {
  const std::size_t n = grid_.storage_size();
  make_uniform(f_, n);
  eta_extra_.assign(n, 0.0);
  mu_eff_.assign(n, 0.0);
  for (FaceVector* v : {&eps_face_, &eps_face_old_, &drag_face_, &solid_face_, &force_face_, &a_, &mixture_,
                        &mass_flux_, &predicted_, &rhs_, &explicit_, &scratch_, &inv_diag_, &coeff_})
    make_vector(*v, n);
  for (int d = 0; d < 3; ++d)
    for (int e = 0; e < 3; ++e)
      if (e != d) face_mu_[d][e].assign(n, 0.0);
  divergence_.assign(n, 0.0);
  dp_.assign(n, 0.0);
  for (KrylovWork& w : work_) w.resize(n);
  for (int d = 0; d < 3; ++d) fill_velocity_halo(grid_, d, f_.velocity[d], 0.0, params_.top_wall_velocity[d]);
  update_phase_coefficients(1.0);
  update_mixture_velocity();
  if (partitioned()) {  // the same uniform initial state on the whole grid
    make_uniform(whole_, whole_grid_.storage_size());
    assemble();
  }
}

std::string FluidSolver::describe_partition() const {
  const std::string cells = fmt::format("{} x {} x {} cells", whole_grid_.nx(), whole_grid_.ny(), whole_grid_.nz());
  if (!partitioned()) return cells + ", whole on every rank";
  return fmt::format("{} in {} x {} x {} {}", cells, parts_[0], parts_[1], parts_[2], layout_kind(parts_));
}

void FluidSolver::assemble() {
  if (!partitioned()) return;
  const FluidGrid& g = grid_;
  const FluidGrid& w = whole_grid_;
  // Every rank puts its owned cells into a zeroed whole-size buffer; one sum over the ranks then
  // gives every rank every cell (x + 0 is exact); the halos are filled on the whole grid.
  const std::size_t whole = w.storage_size();
  const int i0 = g.offset(0), j0 = g.offset(1), k0 = g.offset(2);
  std::vector<double>& buf = assemble_buf_;  // kept: no allocation per fluid step
  buf.assign(4 * whole, 0.0);
  const std::vector<double>* src[4] = {&f_.velocity[0], &f_.velocity[1], &f_.velocity[2], &f_.pressure};
  std::vector<double>* dst[4] = {&whole_.velocity[0], &whole_.velocity[1], &whole_.velocity[2], &whole_.pressure};
  for (int q = 0; q < 4; ++q) {
    double* out = buf.data() + static_cast<std::size_t>(q) * whole;
    const std::vector<double>& in = *src[q];
    g.for_each(0, g.nz(), [&](int i, int j, int k, std::size_t P) { out[w.index(i0 + i, j0 + j, k0 + k)] = in[P]; });
  }
  g.comm()->sum(buf);
  for (int q = 0; q < 4; ++q)
    std::copy_n(buf.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(q) * whole), whole, dst[q]->begin());
  for (int d = 0; d < 3; ++d) fill_velocity_halo(w, d, whole_.velocity[d], 0.0, params_.top_wall_velocity[d]);
  fill_cell_halo(w, whole_.pressure);
}

std::vector<std::vector<double>*> FluidSolver::storage_arrays() {
  std::vector<std::vector<double>*> v = {&f_.void_fraction, &f_.void_fraction_old, &f_.pressure, &f_.drag_coefficient,
                                         &eta_extra_, &mu_eff_, &divergence_, &dp_, &work_[0].r, &work_[0].z, &work_[0].p, &work_[0].q};
  for (FaceVector* fv : {&f_.solid_velocity, &f_.body_force, &f_.velocity, &eps_face_, &eps_face_old_, &drag_face_,
                         &solid_face_, &force_face_, &a_, &mixture_, &mass_flux_, &predicted_, &rhs_, &explicit_,
                         &scratch_, &inv_diag_, &coeff_})
    for (auto& c : *fv) v.push_back(&c);
  return v;
}

namespace {

// The entries of the whole grid a brick contributes to a gathered array: its owned cells, and
// beyond each face that is the whole grid's boundary the halo layer there (the wall ghosts in z,
// the periodic images in x and y), so that the bricks tile the whole array, halo included.
// Inclusive whole-grid index ranges [lo[d], hi[d]].
struct GatherBlock {
  std::array<int, 3> lo, hi;
  std::size_t size() const {
    std::size_t s = 1;
    for (int d = 0; d < 3; ++d) s *= static_cast<std::size_t>(hi[d] - lo[d] + 1);
    return s;
  }
};

GatherBlock gather_block(const FluidGrid& g) {
  GatherBlock b;
  for (int d = 0; d < 3; ++d) {
    b.lo[d] = g.offset(d) == 0 ? -1 : g.offset(d);
    b.hi[d] = g.offset(d) + g.n(d) == g.n_whole(d) ? g.n_whole(d) : g.offset(d) + g.n(d) - 1;
  }
  return b;
}

}  // namespace

std::unique_ptr<FluidSolver> FluidSolver::gather_whole() const {
  if (!partitioned()) return nullptr;
  const FluidGrid& g = grid_;
  const FluidGrid& w = whole_grid_;
  const Comm& comm = *g.comm();
  auto whole = comm.root() ? std::make_unique<FluidSolver>(params_) : nullptr;
  std::vector<std::vector<double>*> mine = const_cast<FluidSolver*>(this)->storage_arrays(), into;
  if (whole) into = whole->storage_arrays();
  // Each brick sends its block (gather_block) behind a header of its six bounds; rank 0 puts
  // the blocks in place, which makes every entry of the whole array, halo included.
  const GatherBlock blk = gather_block(g);
  std::vector<double> msg(6 + blk.size());
  for (std::size_t q = 0; q < mine.size(); ++q) {
    if (mine[q]->size() != g.storage_size()) throw RuntimeFailure("fluid solver: a work array out of shape, cannot gather");
    for (int d = 0; d < 3; ++d) {
      msg[2 * d] = blk.lo[d];
      msg[2 * d + 1] = blk.hi[d];
    }
    std::size_t m = 6;
    for (int k = blk.lo[2]; k <= blk.hi[2]; ++k)
      for (int j = blk.lo[1]; j <= blk.hi[1]; ++j)
        for (int i = blk.lo[0]; i <= blk.hi[0]; ++i)
          msg[m++] = (*mine[q])[g.index(i - g.offset(0), j - g.offset(1), k - g.offset(2))];
    const std::vector<double> all = comm.gather(msg, 0);
    if (!whole) continue;
    std::vector<double>& out = *into[q];
    std::size_t at = 0, filled = 0;
    for (int r = 0; r < comm.size(); ++r) {
      if (at + 6 > all.size()) throw RuntimeFailure("fluid solver: the bricks do not make the grid");
      GatherBlock b;
      for (int d = 0; d < 3; ++d) {
        b.lo[d] = static_cast<int>(all[at + 2 * d]);
        b.hi[d] = static_cast<int>(all[at + 2 * d + 1]);
      }
      at += 6;
      for (int k = b.lo[2]; k <= b.hi[2]; ++k)
        for (int j = b.lo[1]; j <= b.hi[1]; ++j)
          for (int i = b.lo[0]; i <= b.hi[0]; ++i) out[w.index(i, j, k)] = all[at++];
      filled += b.size();
    }
    if (filled != w.storage_size() || at != all.size())
      throw RuntimeFailure("fluid solver: the bricks do not make the grid");
  }
  if (whole) {
    whole->phase_set_ = phase_set_;
    whole->time_ = time_;
    whole->steps_ = steps_;
    whole->stats_ = stats_;
  }
  return whole;
}

void FluidSolver::adopt_whole(const FluidSolver& w) {
  const std::size_t nw = whole_grid_.storage_size();
  FluidSolver& src = const_cast<FluidSolver&>(w);
  const std::vector<std::vector<double>*> from = src.storage_arrays(), to = storage_arrays();
  for (std::size_t q = 0; q < from.size(); ++q)
    if (from[q]->size() != nw)
      throw InputError("--restart", "the checkpoint",
                       fmt::format("does not fit this case: a fluid array has {} entries, expected {}", from[q]->size(), nw));
  if (partitioned()) {
    // This brick's entries, halo included: the whole grid's entries around its cells (the
    // neighbours' layers, the wall ghosts, the periodic images), as a halo exchange leaves them.
    const FluidGrid& g = grid_;
    const int i0 = g.offset(0), j0 = g.offset(1), k0 = g.offset(2);
    for (std::size_t q = 0; q < from.size(); ++q) {
      std::vector<double>& out = *to[q];
      const std::vector<double>& in = *from[q];
      for (int k = -1; k <= g.nz(); ++k)
        for (int j = -1; j <= g.ny(); ++j)
          for (int i = -1; i <= g.nx(); ++i) out[g.index(i, j, k)] = in[whole_grid_.index(i0 + i, j0 + j, k0 + k)];
    }
    whole_ = w.f_;
  } else {
    for (std::size_t q = 0; q < from.size(); ++q) *to[q] = *from[q];
  }
  phase_set_ = w.phase_set_;
  time_ = w.time_;
  steps_ = w.steps_;
  stats_ = w.stats_;
}

void FluidSolver::set_phase_fields(std::span<const double> eps, std::span<const double> drag,
                                   std::span<const Vec3> solid) {
  const std::size_t n = whole_grid_.owned_cells();
  if (eps.size() != n || drag.size() != n || solid.size() != n)
    throw InputError("fluid phase fields", fmt::format("{}, {}, {} values", eps.size(), drag.size(), solid.size()),
                     fmt::format("one value per fluid cell ({})", n));
  for (std::size_t c = 0; c < n; ++c) {
    if (!(eps[c] > 0.0 && eps[c] <= 1.0))
      throw InputError(cell_key("void_fraction", whole_grid_, c), fmt::format("{:g}", eps[c]), "in (0, 1]");
    if (!(std::isfinite(drag[c]) && drag[c] >= 0.0))
      throw InputError(cell_key("drag_coefficient", whole_grid_, c), fmt::format("{:g}", drag[c]),
                       "finite and >= 0 (kg m^-3 s^-1)");
    if (!finite3(solid[c]))
      throw InputError(cell_key("solid_velocity", whole_grid_, c), "non-finite", "finite (m/s)");
  }
  // The packed input is the whole grid's; a brick takes its cells (i0 + i, j0 + j, k0 + k).
  const int i0 = grid_.offset(0), j0 = grid_.offset(1), k0 = grid_.offset(2);
  grid_.for_each(0, grid_.nz(), [&](int i, int j, int k, std::size_t P) {
    const std::size_t c = whole_grid_.packed_index(i0 + i, j0 + j, k0 + k);
    f_.void_fraction[P] = eps[c];
    f_.drag_coefficient[P] = drag[c];
    f_.solid_velocity[0][P] = solid[c].x;
    f_.solid_velocity[1][P] = solid[c].y;
    f_.solid_velocity[2][P] = solid[c].z;
  });
  if (partitioned()) {  // the whole copy, with the halos step() gives its own fields
    const FluidGrid& w = whole_grid_;
    w.for_each(0, w.nz(), [&](int i, int j, int k, std::size_t P) {
      const std::size_t c = w.packed_index(i, j, k);
      whole_.void_fraction[P] = eps[c];
      whole_.drag_coefficient[P] = drag[c];
      whole_.solid_velocity[0][P] = solid[c].x;
      whole_.solid_velocity[1][P] = solid[c].y;
      whole_.solid_velocity[2][P] = solid[c].z;
    });
    fill_cell_halo(w, whole_.void_fraction);
    fill_cell_halo(w, whole_.drag_coefficient);
    for (int d = 0; d < 3; ++d) fill_cell_halo_linear(w, whole_.solid_velocity[d]);
  }
  if (!phase_set_) {
    f_.void_fraction_old = f_.void_fraction;
    if (partitioned()) whole_.void_fraction_old = whole_.void_fraction;
    phase_set_ = true;
  }
}

void FluidSolver::set_uniform_phase(double eps, double drag, Vec3 solid) {
  const std::size_t n = whole_grid_.owned_cells();  // the setters take the whole grid's cells
  std::vector<double> e(n, eps), b(n, drag);
  std::vector<Vec3> u(n, solid);
  set_phase_fields(e, b, u);
}

void FluidSolver::set_body_force(std::span<const Vec3> force) {
  const std::size_t n = whole_grid_.owned_cells();
  if (force.size() != n)
    throw InputError("fluid body force", fmt::format("{} values", force.size()),
                     fmt::format("one value per fluid cell ({})", n));
  for (std::size_t c = 0; c < n; ++c)
    if (!finite3(force[c])) throw InputError(cell_key("body_force", whole_grid_, c), "non-finite", "finite (N/m^3)");
  const int i0 = grid_.offset(0), j0 = grid_.offset(1), k0 = grid_.offset(2);
  grid_.for_each(0, grid_.nz(), [&](int i, int j, int k, std::size_t P) {
    const std::size_t c = whole_grid_.packed_index(i0 + i, j0 + j, k0 + k);
    f_.body_force[0][P] = force[c].x;
    f_.body_force[1][P] = force[c].y;
    f_.body_force[2][P] = force[c].z;
  });
  if (partitioned()) {
    const FluidGrid& w = whole_grid_;
    w.for_each(0, w.nz(), [&](int i, int j, int k, std::size_t P) {
      const std::size_t c = w.packed_index(i, j, k);
      whole_.body_force[0][P] = force[c].x;
      whole_.body_force[1][P] = force[c].y;
      whole_.body_force[2][P] = force[c].z;
    });
    for (int d = 0; d < 3; ++d) fill_cell_halo(w, whole_.body_force[d]);
  }
}

void FluidSolver::set_top_wall_velocity(Vec3 velocity) {
  FluidParams p = params_;
  p.top_wall_velocity = velocity;
  validate(p);
  params_ = p;
  for (int d = 0; d < 2; ++d) fill_velocity_halo(grid_, d, f_.velocity[d], 0.0, velocity[d]);
  if (partitioned())
    for (int d = 0; d < 2; ++d) fill_velocity_halo(whole_grid_, d, whole_.velocity[d], 0.0, velocity[d]);
  update_mixture_velocity();
}

void FluidSolver::initialise_simple_shear() {
  const double Lz = grid_.length(2);
  for (int d = 0; d < 2; ++d) {
    const double U = params_.top_wall_velocity[d];
    grid_.for_each(0, grid_.nz(), [&](int, int, int k, std::size_t P) {
      f_.velocity[d][P] = U * grid_.cell_centre(2, k) / Lz;
    });
    fill_velocity_halo(grid_, d, f_.velocity[d], 0.0, U);
  }
  grid_.for_each(0, grid_.nz(), [&](int, int, int, std::size_t P) { f_.velocity[2][P] = 0.0; });
  fill_velocity_halo(grid_, 2, f_.velocity[2], 0.0, 0.0);
  update_mixture_velocity();
  assemble();
}

void FluidSolver::set_velocity_field(const std::function<Vec3(const Vec3&)>& velocity) {
  for (int d = 0; d < 3; ++d) {
    grid_.for_each(velocity_k_begin(grid_, d), velocity_k_end(grid_, d), [&](int i, int j, int k, std::size_t P) {
      double x[3] = {grid_.cell_centre(0, i), grid_.cell_centre(1, j), grid_.cell_centre(2, k)};
      x[d] = grid_.face_position(d, d == 0 ? i : (d == 1 ? j : k));
      const Vec3 u = velocity({x[0], x[1], x[2]});
      if (!finite3(u)) throw InputError("initial fluid velocity", "non-finite", "finite (m/s)");
      f_.velocity[d][P] = u[d];
    });
    fill_velocity_halo(grid_, d, f_.velocity[d], 0.0, params_.top_wall_velocity[d]);
  }
  update_mixture_velocity();
  assemble();
}

// Cell and face coefficients at the new time level t^{n+1}.
void FluidSolver::update_phase_coefficients(double dt) {
  const FluidGrid& g = grid_;
  fill_cell_halo(g, f_.void_fraction);
  fill_cell_halo(g, f_.void_fraction_old);
  fill_cell_halo(g, f_.drag_coefficient);
  for (int d = 0; d < 3; ++d) {
    fill_cell_halo_linear(g, f_.solid_velocity[d]);
    fill_cell_halo(g, f_.body_force[d]);
  }
  const double eta = params_.viscosity;
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) {
    const double eps = f_.void_fraction[P], phi = 1.0 - eps;
    const double eta_bg = batchelor_green_viscosity(phi, eta, params_.bg_D, params_.bg_F);  // Eq. (42)
    eta_extra_[P] = eta_bg - eta;            // particle-presence part, Eq. (39) extended
    mu_eff_[P] = eta * eps + eta_extra_[P];  // = eta_BG - phi eta_e: the implicit part
  });
  fill_cell_halo(g, eta_extra_);
  fill_cell_halo(g, mu_eff_);
  const double rho = params_.density;
  for (int d = 0; d < 3; ++d) {
    cell_to_faces(g, d, f_.void_fraction, eps_face_[d]);
    cell_to_faces(g, d, f_.void_fraction_old, eps_face_old_[d]);
    cell_to_faces(g, d, f_.drag_coefficient, drag_face_[d]);
    cell_to_faces(g, d, f_.solid_velocity[d], solid_face_[d]);
    cell_to_faces(g, d, f_.body_force[d], force_face_[d]);
    std::vector<double>& a = a_[d];
    std::vector<double>& c = coeff_[d];
    const std::vector<double>& ef = eps_face_[d];
    const std::vector<double>& bf = drag_face_[d];
    // a = rho/dt + n beta / eps: time derivative and point-implicit drag of the momentum
    // equation divided by eps; the projection's face coefficient is eps / a.
    g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int, std::size_t P) {
      a[P] = rho / dt + bf[P] / ef[P];
      c[P] = ef[P] / a[P];
    });
    g.fill_halo(a);
    g.fill_halo(c);  // z-wall faces keep c = 0: no flux through the walls
  }
}

// Mixture velocity <u>_v = eps <u>_e + phi <u>_p on the faces, Eq. (38), halo included.
void FluidSolver::update_mixture_velocity() {
  const std::size_t n = grid_.storage_size();
  for (int d = 0; d < 3; ++d) {
    const std::vector<double>& ef = eps_face_[d];
    const std::vector<double>& u = f_.velocity[d];
    const std::vector<double>& up = solid_face_[d];
    std::vector<double>& v = mixture_[d];
    for (std::size_t P = 0; P < n; ++P) v[P] = ef[P] * u[P] + (1.0 - ef[P]) * up[P];
  }
  // Neither phase crosses the walls. On a slab the wall faces are where the whole grid has them:
  // the halo layer k = -1 of the slab above a one-layer bottom slab is the bottom wall too.
  const int nz = grid_.nz(), k_bottom = -grid_.k_offset(), k_top = grid_.nz_whole() - grid_.k_offset();
  for (int j = -1; j <= grid_.ny(); ++j)
    for (int i = -1; i <= grid_.nx(); ++i) {
      if (k_bottom >= -1) mixture_[2][grid_.index(i, j, k_bottom)] = 0.0;
      if (k_top <= nz) mixture_[2][grid_.index(i, j, k_top)] = 0.0;
    }
}

// Eq. (2) divided by eps_f^{n+1}, for velocity component d:
//    (rho/dt + n beta/eps) u* - L(u*) = rho eps^n/eps^{n+1} u^n/dt - C^n/eps - grad p^n
//        + [div tau - L](u^n) + rho g + f_b/eps + (n beta/eps) u_p
// solved for u* = predicted_[d] by Jacobi-preconditioned CG (with its own work arrays, so that the
// three components can run on three threads); its statistics in stats_.momentum[d].
void FluidSolver::predict_component(int d, double dt) {
  const FluidGrid& g = grid_;
  const double rho = params_.density, eta = params_.viscosity;
  const Vec3 top = params_.top_wall_velocity;
  const std::size_t sd = g.stride(d);
  const double hd = g.h(d);
  stress_divergence(g, d, eta, eta_extra_, f_.velocity, mixture_, explicit_[d]);
  momentum_face_viscosities(g, d, mu_eff_, face_mu_[d]);
  implicit_viscous_term(g, d, mu_eff_, face_mu_[d], f_.velocity[d], scratch_[d]);
  std::vector<double>& rhs = rhs_[d];
  if (params_.convection) convective_term(g, d, rho, mass_flux_, f_.velocity, rhs);
  const bool conv = params_.convection;
  const std::vector<double>& u = f_.velocity[d];
  const std::vector<double>& ef = eps_face_[d];
  const std::vector<double>& eo = eps_face_old_[d];
  const std::vector<double>& bf = drag_face_[d];
  const std::vector<double>& up = solid_face_[d];
  const std::vector<double>& fb = force_face_[d];
  const std::vector<double>& p = f_.pressure;
  const std::vector<double>& ex = explicit_[d];
  const std::vector<double>& im = scratch_[d];
  const double gd = params_.gravity[d];
  const int kb = velocity_k_begin(g, d), ke = velocity_k_end(g, d);
  g.for_each(kb, ke, [&](int, int, int, std::size_t P) {
    const double conv_term = conv ? rhs[P] : 0.0;
    const double ie = 1.0 / ef[P];
    rhs[P] = rho * eo[P] * ie * u[P] / dt - conv_term * ie - (p[P] - p[P - sd]) / hd + (ex[P] - im[P]) +
             rho * gd + fb[P] * ie + bf[P] * ie * up[P];
    predicted_[d][P] = u[P];
  });
  add_wall_velocity_terms(g, d, mu_eff_, 0.0, top[d], rhs);

  momentum_inverse_diagonal(g, d, mu_eff_, face_mu_[d], a_[d], inv_diag_[d]);
  const std::vector<double>& a = a_[d];
  const double scale = g.max(kb, ke, [&](int, int, int, std::size_t P) {
    return std::max(std::abs(rhs[P]), std::abs(a[P] * u[P]));
  });
  auto apply = [&](std::vector<double>& x, std::vector<double>& q) {
    apply_momentum_operator(g, d, mu_eff_, face_mu_[d], a_[d], x, q);
  };
  stats_.momentum[d] = preconditioned_cg(g, kb, ke, apply, inv_diag_[d], rhs, predicted_[d],
                                         params_.momentum_tolerance * scale, params_.max_iterations, work_[d]);
  if (stats_.momentum[d].converged) fill_velocity_halo(g, d, predicted_[d], 0.0, top[d]);
}

void FluidSolver::step(double dt) {
  if (!(std::isfinite(dt) && dt > 0))
    throw InputError("fluid.time_step", fmt::format("{:g}", dt), "a positive time step (s)");
  const FluidGrid& g = grid_;
  const Vec3 top = params_.top_wall_velocity;

  update_phase_coefficients(dt);
  update_mixture_velocity();  // with u^n and eps^{n+1}
  const std::size_t n = g.storage_size();
  // 1. Predictor, Eq. (2), one velocity component at a time (predict_component). The three are
  // independent (each reads u^n and p^n and writes its own arrays), so a small grid on several
  // threads runs them side by side: its sweeps are too short for the threads inside them
  // (FluidGrid::parallel), and the fluid step would otherwise be serial between the particles'
  // threaded passes (docs/performance.md, "Session 13"). Each component's arithmetic is the same
  // either way: the same bits.
  if (params_.convection)
    for (int d = 0; d < 3; ++d)
      for (std::size_t P = 0; P < n; ++P) mass_flux_[d][P] = eps_face_old_[d][P] * f_.velocity[d][P];
  g.for_components([&](int d) { predict_component(d, dt); });  // side by side: the CG's reductions are local
  for (int d = 0; d < 3; ++d)  // the first component (in x, y, z order) that failed, as one after the other
    if (!stats_.momentum[d].converged)
      throw RuntimeFailure(fmt::format("fluid momentum solve (component {}) did not converge: residual {:g} > {:g} "
                                       "after {} iterations", "xyz"[d], stats_.momentum[d].residual,
                                       stats_.momentum[d].threshold, stats_.momentum[d].iterations));

  // 2. Projection: div( eps/a grad dp ) = div(eps_f u*) + (eps^{n+1} - eps^n)/dt, Eq. (1).
  double flux_scale = 0.0;
  for (int d = 0; d < 3; ++d) {
    const std::vector<double>& us = predicted_[d];
    const std::vector<double>& ef = eps_face_[d];
    const double hd = g.h(d);
    flux_scale = std::max(flux_scale, g.max(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int, std::size_t P) {
                            return std::abs(ef[P] * us[P]) / hd;
                          }));
  }
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) {
    double b = (f_.void_fraction[P] - f_.void_fraction_old[P]) / dt;
    for (int d = 0; d < 3; ++d) {
      const std::size_t sd = g.stride(d);
      b += (eps_face_[d][P + sd] * predicted_[d][P + sd] - eps_face_[d][P] * predicted_[d][P]) / g.h(d);
    }
    divergence_[P] = b;
  });
  // The periodic/Neumann problem is solvable only for a zero-mean right-hand side; the mean is
  // the rate of change of the total fluid volume, zero when the phase fields conserve it.
  stats_.volume_change_rate = remove_mean(g, divergence_);
  const double b_max = g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(divergence_[P]); });
  pressure_solver_->set_coefficients(g, coeff_);
  std::fill(dp_.begin(), dp_.end(), 0.0);
  stats_.pressure = pressure_solver_->solve(divergence_, dp_, params_.pressure_tolerance * std::max(b_max, flux_scale),
                                            params_.max_iterations);
  if (!stats_.pressure.converged)
    throw RuntimeFailure(fmt::format("fluid pressure solve did not converge: residual {:g} > {:g} after {} iterations",
                                     stats_.pressure.residual, stats_.pressure.threshold, stats_.pressure.iterations));

  // 3. Correction u = u* - grad dp / a, p^{n+1} = p^n + dp.
  for (int d = 0; d < 3; ++d) {
    const std::size_t sd = g.stride(d);
    const double hd = g.h(d);
    std::vector<double>& u = f_.velocity[d];
    const std::vector<double>& us = predicted_[d];
    const std::vector<double>& a = a_[d];
    g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int, std::size_t P) {
      u[P] = us[P] - (dp_[P] - dp_[P - sd]) / (hd * a[P]);
    });
    fill_velocity_halo(g, d, u, 0.0, top[d]);
  }
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) { f_.pressure[P] += dp_[P]; });
  remove_mean(g, f_.pressure);
  fill_cell_halo(g, f_.pressure);

  // 4. Measure Eq. (1) on the new state, cell by cell.
  stats_.mass_residual = g.max(0, g.nz(), [&](int, int, int, std::size_t P) {
    double r = (f_.void_fraction[P] - f_.void_fraction_old[P]) / dt;
    for (int d = 0; d < 3; ++d) {
      const std::size_t sd = g.stride(d);
      r += (eps_face_[d][P + sd] * f_.velocity[d][P + sd] - eps_face_[d][P] * f_.velocity[d][P]) / g.h(d);
    }
    return std::abs(r);
  });
  const double u_max = g.max(0, g.nz(), [&](int, int, int, std::size_t P) {
    return std::abs(f_.velocity[0][P]) + std::abs(f_.velocity[1][P]) + std::abs(f_.velocity[2][P]);
  });
  if (!std::isfinite(stats_.mass_residual) || !std::isfinite(u_max))
    throw RuntimeFailure(fmt::format("fluid state is not finite after step {} (t = {:g} s)", steps_ + 1, time_ + dt));
  update_mixture_velocity();
  f_.void_fraction_old = f_.void_fraction;
  if (partitioned()) {
    whole_.void_fraction_old = whole_.void_fraction;
    assemble();
  }
  time_ += dt;
  ++steps_;
}

double FluidSolver::wall_shear_stress(int d, bool top) const {
  return slurry::wall_shear_stress(grid_, d, top, params_.viscosity, eta_extra_, f_.velocity, mixture_);
}

double FluidSolver::max_stable_time_step() const {
  const FluidGrid& g = grid_;
  const double rho = params_.density;
  const double mu_max = g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return eta_extra_[P] + params_.viscosity; });
  const double mu_min = -g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return -mu_eff_[P]; });
  const double h = g.min_spacing();
  double dt = 0.25 * rho * h * h / (3.0 * mu_max);  // explicit deferred viscous correction
  if (params_.convection) {
    const double courant = g.max(0, g.nz(), [&](int, int, int, std::size_t P) {
      return std::abs(f_.velocity[0][P]) / g.h(0) + std::abs(f_.velocity[1][P]) / g.h(1) +
             std::abs(f_.velocity[2][P]) / g.h(2);
    });
    const double u2 = g.max(0, g.nz(), [&](int, int, int, std::size_t P) {
      return f_.velocity[0][P] * f_.velocity[0][P] + f_.velocity[1][P] * f_.velocity[1][P] +
             f_.velocity[2][P] * f_.velocity[2][P];
    });
    const double u_wall2 = norm2(params_.top_wall_velocity);
    const double cmax = std::max(courant, std::sqrt(u_wall2) / h);
    if (cmax > 0) dt = std::min(dt, 0.5 / cmax);
    const double umax2 = std::max(u2, u_wall2);
    if (umax2 > 0) dt = std::min(dt, 2.0 * mu_min / (rho * umax2));
  }
  return dt;
}

}  // namespace slurry
