#include "slurry/fluid/pressure_solver.hpp"

namespace slurry {

namespace {

// n consecutive entries of apply_negative_poisson: the same expression, in the same order, as
// the cell-by-cell form it replaced (same bits), with restrict-qualified pointers so that the
// compiler vectorises it (the pressure CG spent about a third of its instructions here).
void negative_poisson_run(double* __restrict q, const double* __restrict p, const double* __restrict cx,
                          const double* __restrict cy, const double* __restrict cz, std::size_t sy, std::size_t sz,
                          const double ih2[3], std::size_t n) {
  const double ihx = ih2[0], ihy = ih2[1], ihz = ih2[2];
  for (std::size_t i = 0; i < n; ++i) {
    const double pc = p[i];
    double a = 0.0;
    a += ihx * (cx[i + 1] * (pc - p[i + 1]) + cx[i] * (pc - p[i - 1]));
    a += ihy * (cy[i + sy] * (pc - p[i + sy]) + cy[i] * (pc - p[i - sy]));
    a += ihz * (cz[i + sz] * (pc - p[i + sz]) + cz[i] * (pc - p[i - sz]));
    q[i] = a;
  }
}

}  // namespace

void apply_negative_poisson(const FluidGrid& g, const std::array<std::vector<double>, 3>& c,
                            std::vector<double>& p, std::vector<double>& q) {
  fill_cell_halo(g, p);
  double ih2[3];
  for (int d = 0; d < 3; ++d) ih2[d] = 1.0 / (g.h(d) * g.h(d));
  const std::size_t sy = g.stride(1), sz = g.stride(2);
  const int nz = g.nz();
  // A layer's owned cells lie in [first, first + span), with the x-halo entries between its rows
  // (2 per row): computing those too makes one run of (nx + 2) ny - 2 entries per layer instead
  // of ny runs of nx (7 on the paper's grid, too short to vectorise). Their stencil stays inside
  // the storage (the neighbouring row's halo) and reads finite halo values.
  const std::size_t first = g.index(0, 0, 0), span = g.index(g.nx() - 1, g.ny() - 1, 0) - first + 1;
  g.for_layers(0, nz, [&](int k) {
    const std::size_t P = first + sz * static_cast<std::size_t>(k);
    negative_poisson_run(q.data() + P, p.data() + P, c[0].data() + P, c[1].data() + P, c[2].data() + P, sy, sz, ih2,
                         span);
  });
}

double remove_mean(const FluidGrid& g, std::vector<double>& f) {
  const double mean = g.sum(0, g.nz(), [&](int, int, int, std::size_t c) { return f[c]; }) /
                      g.global_sum(static_cast<double>(g.owned_cells()));
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t c) { f[c] -= mean; });
  return mean;
}

void JacobiPcgPressureSolver::set_coefficients(const FluidGrid& grid,
                                               const std::array<std::vector<double>, 3>& c) {
  grid_ = &grid;
  c_ = &c;
  inv_diag_.assign(grid.storage_size(), 0.0);
  rhs_.assign(grid.storage_size(), 0.0);
  std::size_t s[3];
  for (int d = 0; d < 3; ++d) s[d] = grid.stride(d);
  grid.for_each(0, grid.nz(), [&](int, int, int, std::size_t P) {
    double diag = 0.0;
    for (int d = 0; d < 3; ++d) diag += (c[d][P] + c[d][P + s[d]]) / (grid.h(d) * grid.h(d));
    inv_diag_[P] = diag > 0 ? 1.0 / diag : 0.0;
  });
}

KrylovStats JacobiPcgPressureSolver::solve(const std::vector<double>& f, std::vector<double>& x,
                                           double threshold, int max_iterations) {
  const FluidGrid& g = *grid_;
  // CG works on the SPD (on the zero-mean subspace) operator -div(c grad): rhs = -f.
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) { rhs_[P] = -f[P]; });
  auto apply = [&](std::vector<double>& p, std::vector<double>& q) { apply_negative_poisson(g, *c_, p, q); };
  KrylovStats st = preconditioned_cg(g, 0, g.nz(), apply, inv_diag_, rhs_, x, threshold, max_iterations, work_);
  remove_mean(g, x);
  fill_cell_halo(g, x);
  return st;
}

}  // namespace slurry
