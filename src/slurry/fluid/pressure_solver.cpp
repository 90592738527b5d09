#include "slurry/fluid/pressure_solver.hpp"

namespace slurry {

void apply_negative_poisson(const FluidGrid& g, const std::array<std::vector<double>, 3>& c,
                            std::vector<double>& p, std::vector<double>& q) {
  fill_cell_halo(g, p);
  double ih2[3];
  std::size_t s[3];
  for (int d = 0; d < 3; ++d) {
    ih2[d] = 1.0 / (g.h(d) * g.h(d));
    s[d] = g.stride(d);
  }
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) {
    double a = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double cp = c[d][P + s[d]], cm = c[d][P];
      a += ih2[d] * (cp * (p[P] - p[P + s[d]]) + cm * (p[P] - p[P - s[d]]));
    }
    q[P] = a;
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
