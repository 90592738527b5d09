#include "slurry/fluid/line_pressure_solver.hpp"

#include <algorithm>
#include <cmath>

namespace slurry {

double LinePcgPressureSolver::coupling(std::size_t P) const { return (*c_)[2][P] * ih2_[2]; }

double LinePcgPressureSolver::excess(std::size_t P, int k) const {
  const auto& c = *c_;
  const FluidGrid& g = *grid_;
  double e = 0.0;
  for (int d = 0; d < 2; ++d) e += (c[d][P] + c[d][P + g.stride(d)]) * ih2_[d];
  if (k == 0) e += coupling(P);                          // the face to the halo below (0 at a wall)
  if (k == g.nz() - 1) e += coupling(P + g.stride(2));   // the face to the halo above
  return e;
}

double LinePcgPressureSolver::diagonal(std::size_t P) const {
  const auto& c = *c_;
  const FluidGrid& g = *grid_;
  double diag = 0.0;
  for (int d = 0; d < 3; ++d) diag += (c[d][P] + c[d][P + g.stride(d)]) * ih2_[d];
  return diag;
}

// M = L D L^T of column (i, j), split at the z-faces with b = 0 into independent runs.
void LinePcgPressureSolver::factor_column(int i, int j) {
  const FluidGrid& g = *grid_;
  const int nz = g.nz();
  const std::size_t sz = g.stride(2);
  int start = 0;
  double t = 0.0;
  for (int k = 0; k < nz; ++k) {
    const std::size_t P = g.index(i, j, k);
    const double b_below = k == start ? 0.0 : coupling(P);
    const double b_above = k + 1 < nz ? coupling(P + sz) : 0.0;
    const double m = b_below > 0 ? b_below * inv_piv_[P - sz] : 0.0;
    t = excess(P, k) + m * t;
    const double piv = t + b_above;
    m_[P] = m;
    inv_piv_[P] = piv > 0 ? 1.0 / piv : 0.0;
    if (k + 1 < nz && b_above > 0) continue;  // the run goes on
    // The run [start, k] ends. t > 0 unless every e in it is 0 (or NaN): then M restricted to
    // the run would be a Neumann Laplacian, singular, and M is the diagonal there instead.
    if (!(t > 0)) {
      for (int q = start; q <= k; ++q) {
        const std::size_t Q = g.index(i, j, q);
        const double diag = diagonal(Q);
        m_[Q] = 0.0;
        inv_piv_[Q] = diag > 0 ? 1.0 / diag : 0.0;
        diagonal_only_[Q] = 1;
      }
    }
    start = k + 1;
    t = 0.0;
  }
}

void LinePcgPressureSolver::set_coefficients(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c) {
  grid_ = &grid;
  c_ = &c;
  for (int d = 0; d < 3; ++d) ih2_[d] = 1.0 / (grid.h(d) * grid.h(d));
  m_.assign(grid.storage_size(), 0.0);
  inv_piv_.assign(grid.storage_size(), 0.0);
  diagonal_only_.assign(grid.storage_size(), 0);
  rhs_.assign(grid.storage_size(), 0.0);
  const int nx = grid.nx(), ny = grid.ny();
#pragma omp parallel for collapse(2) schedule(static) if (grid.parallel())
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) factor_column(i, j);
  // B_K of the whole grid's faces K = 0 .. nz_whole - 1: each rank adds its owned layers' low
  // faces (K = k_offset + k); face nz_whole is the top wall.
  const int nzw = grid.nz_whole();
  plane_b_.assign(static_cast<std::size_t>(nzw), 0.0);
  plane_s_.assign(static_cast<std::size_t>(nzw), 0.0);
  plane_c_.assign(static_cast<std::size_t>(grid.nz()), 0.0);
  plane_active_ = false;
  if (!plane_correction_) return;
  for (int k = 0; k < grid.nz(); ++k) {
    double b = 0.0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) b += coupling(grid.index(i, j, k));
    plane_b_[static_cast<std::size_t>(grid.k_offset() + k)] = b;
  }
  if (grid.comm()) grid.comm()->sum(plane_b_);
  plane_active_ = true;
  for (int K = 1; K < nzw; ++K)
    if (!(plane_b_[static_cast<std::size_t>(K)] > 0 && std::isfinite(plane_b_[static_cast<std::size_t>(K)])))
      plane_active_ = false;
}

// c = R^T A_c^+ R r (the header), one value per local layer into plane_c_. (A_c y)_K =
// G_{K+1} - G_K with the flux G_K = B_K (y_{K-1} - y_K) up through face K, G_0 = 0 at the bottom
// wall: G_{K+1} = sum_{m <= K} s_m, y_{K+1} = y_K - G_{K+1} / B_{K+1}.
void plane_coarse_correction(const FluidGrid& g, const std::vector<double>& r, const std::vector<double>& plane_b,
                             std::vector<double>& s, std::vector<double>& plane_c) {
  const int nx = g.nx(), ny = g.ny(), nz = g.nz(), nzw = g.nz_whole(), k0 = g.k_offset();
  std::fill(s.begin(), s.end(), 0.0);
  for (int k = 0; k < nz; ++k) {
    double sum = 0.0;
    for (int j = 0; j < ny; ++j) {
      const std::size_t row = g.index(0, j, k);
      for (int i = 0; i < nx; ++i) sum += r[row + i];
    }
    s[static_cast<std::size_t>(k0 + k)] = sum;
  }
  if (g.comm()) g.comm()->sum(s);
  // A_c^+ = A_c^+ P with P the projection on zero-sum vectors, and the result projected again.
  double mean = 0.0;
  for (double v : s) mean += v;
  mean /= nzw;
  double flux = 0.0, y = 0.0, y_sum = 0.0;
  for (int K = 0; K < nzw; ++K) {
    const double sK = s[static_cast<std::size_t>(K)] - mean;
    s[static_cast<std::size_t>(K)] = y;
    y_sum += y;
    flux += sK;
    if (K + 1 < nzw) y -= flux / plane_b[static_cast<std::size_t>(K + 1)];
  }
  const double y_mean = y_sum / nzw;
  for (int k = 0; k < nz; ++k) plane_c[static_cast<std::size_t>(k)] = s[static_cast<std::size_t>(k0 + k)] - y_mean;
}

void LinePcgPressureSolver::plane_correction(const std::vector<double>& r) {
  plane_coarse_correction(*grid_, r, plane_b_, plane_s_, plane_c_);
}

namespace {

// The substitutions on n consecutive entries of a layer (columns side by side: the x-halo
// entries between the rows ride along, their m and 1/d being 0). Distinct restrict pointers per
// layer, so the loops vectorise.
void forward_layer(double* __restrict y, const double* __restrict r, const double* __restrict m,
                   const double* __restrict y_below, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) y[i] = r[i] + m[i] * y_below[i];
}

// z_k = y_k / d_k + m_{k+1} z_{k+1} on the lines' solution; the stored z carries the plane
// correction (c_k, c_above), taken off the layer above before it enters the recurrence.
void backward_layer(double* __restrict z, const double* __restrict inv_piv, const double* __restrict m_above,
                    const double* __restrict z_above, double c, double c_above, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) z[i] = z[i] * inv_piv[i] + m_above[i] * (z_above[i] - c_above) + c;
}

}  // namespace

double LinePcgPressureSolver::apply_preconditioner(const std::vector<double>& r, std::vector<double>& z) {
  const FluidGrid& g = *grid_;
  const int nz = g.nz();
  const std::size_t sz = g.stride(2);
  if (plane_active_)
    plane_correction(r);  // sets plane_c_
  else
    std::fill(plane_c_.begin(), plane_c_.end(), 0.0);
  // The owned entries of a layer lie in [first, first + span) (the x-halo entries between the
  // rows included); blocks of it are independent.
  const std::size_t first = g.index(0, 0, 0), span = g.index(g.nx() - 1, g.ny() - 1, 0) - first + 1;
  constexpr std::size_t kBlock = 256;
  const long blocks = static_cast<long>((span + kBlock - 1) / kBlock);
  const double* rr = r.data();
  double* zz = z.data();
  const double* m = m_.data();
  const double* ip = inv_piv_.data();
  const double* pc = plane_c_.data();
#pragma omp parallel for schedule(static) if (g.parallel())
  for (long b = 0; b < blocks; ++b) {
    const std::size_t lo = first + static_cast<std::size_t>(b) * kBlock;
    const std::size_t n = std::min(kBlock, first + span - lo);
    // L y = r downwards (y in z) ...
    for (std::size_t i = 0; i < n; ++i) zz[lo + i] = rr[lo + i];
    for (int k = 1; k < nz; ++k) {
      const std::size_t at = lo + sz * static_cast<std::size_t>(k);
      forward_layer(zz + at, rr + at, m + at, zz + at - sz, n);
    }
    // ... then D L^T z = y upwards, adding the plane correction.
    const std::size_t top = lo + sz * static_cast<std::size_t>(nz - 1);
    for (std::size_t i = 0; i < n; ++i) zz[top + i] = zz[top + i] * ip[top + i] + pc[nz - 1];
    for (int k = nz - 2; k >= 0; --k) {
      const std::size_t at = lo + sz * static_cast<std::size_t>(k);
      backward_layer(zz + at, ip + at, m + at + sz, zz + at + sz, pc[k], pc[k + 1], n);
    }
  }
  return g.sum(0, nz, [&](int, int, int, std::size_t P) { return r[P] * z[P]; });
}

void LinePcgPressureSolver::apply_line_operator(const std::vector<double>& x, std::vector<double>& y) const {
  const FluidGrid& g = *grid_;
  const std::size_t sz = g.stride(2);
  const int nz = g.nz();
  // M from its definition (the header), not from the factors.
  g.for_each(0, nz, [&](int, int, int k, std::size_t P) {
    if (diagonal_only_[P]) {
      y[P] = diagonal(P) * x[P];
      return;
    }
    const double b_below = k > 0 ? coupling(P) : 0.0, b_above = k + 1 < nz ? coupling(P + sz) : 0.0;
    double v = (excess(P, k) + b_below + b_above) * x[P];
    if (k > 0) v -= b_below * x[P - sz];
    if (k + 1 < nz) v -= b_above * x[P + sz];
    y[P] = v;
  });
}

KrylovStats LinePcgPressureSolver::solve(const std::vector<double>& f, std::vector<double>& x, double threshold,
                                         int max_iterations) {
  auto precondition = [&](const std::vector<double>& r, std::vector<double>& z) { return apply_preconditioner(r, z); };
  return solve_negative_poisson(*grid_, *c_, precondition, f, x, threshold, max_iterations, rhs_, work_);
}

}  // namespace slurry
