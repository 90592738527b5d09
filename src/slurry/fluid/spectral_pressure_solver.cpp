#include "slurry/fluid/spectral_pressure_solver.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slurry {

namespace {

// The orthonormal eigenvectors of the periodic second difference on n points and their eigenvalues,
// ordered even part first: the constant (eigenvalue 0), cos of each wave number 0 < w < n / 2
// (2 - 2 cos(2 pi w / n)), (-1)^i for an even n (4), then sin of each w. A column v of the even
// part has v_i = v_{n-i}, of the odd part v_i = -v_{n-i}: with s_i = r_i + r_{n-i} and d_i = r_i -
// r_{n-i} (the fold), Q^T r is the ne x ne matrix we on (r_0, s_1 .. s_h, r_{n/2}) and the h x h
// matrix wo on (d_1 .. d_h), h = (n - 1) / 2 pairs, ne = 1 + h (+ 1 for an even n): about half the
// operations of the dense n x n product. n = 1: the constant only (an x-face of a one-cell-wide grid
// couples the cell with itself: no x part).
void periodic_axis(int n, SpectralPcgPressureSolver::Axis& ax) {
  const std::size_t N = static_cast<std::size_t>(n);
  ax.n = n;
  ax.h = (n - 1) / 2;
  const bool even = n % 2 == 0;
  ax.ne = 1 + ax.h + (even ? 1 : 0);
  std::vector<double> q(N * N, 0.0);  // q[i n + p]
  ax.lambda.assign(N, 0.0);
  const double c0 = 1.0 / std::sqrt(static_cast<double>(n)), c1 = std::sqrt(2.0 / n);
  const double step = 2.0 * std::numbers::pi / n;
  const std::size_t ne = static_cast<std::size_t>(ax.ne), h = static_cast<std::size_t>(ax.h);
  for (std::size_t i = 0; i < N; ++i) q[i * N] = c0;
  for (int w = 1; w <= ax.h; ++w) {
    const std::size_t cc = static_cast<std::size_t>(w), sc = ne + static_cast<std::size_t>(w - 1);
    for (int i = 0; i < n; ++i) {
      const double angle = step * ((w * i) % n);  // the argument reduced exactly
      q[static_cast<std::size_t>(i) * N + cc] = c1 * std::cos(angle);
      q[static_cast<std::size_t>(i) * N + sc] = c1 * std::sin(angle);
    }
    ax.lambda[cc] = ax.lambda[sc] = 2.0 - 2.0 * std::cos(step * w);
  }
  if (even) {
    for (int i = 0; i < n; ++i) q[static_cast<std::size_t>(i) * N + h + 1] = (i % 2 ? -c0 : c0);
    ax.lambda[h + 1] = 4.0;
  }
  // The folded blocks: even input u is point u (u <= h) or n / 2 (u = h + 1); odd input u is pair u + 1.
  ax.we.assign(ne * ne, 0.0);
  ax.wet.assign(ne * ne, 0.0);
  for (std::size_t u = 0; u < ne; ++u) {
    const std::size_t i = u <= h ? u : N / 2;
    for (std::size_t p = 0; p < ne; ++p) ax.we[u * ne + p] = ax.wet[p * ne + u] = q[i * N + p];
  }
  ax.wo.assign(h * h, 0.0);
  ax.wot.assign(h * h, 0.0);
  for (std::size_t u = 0; u < h; ++u)
    for (std::size_t p = 0; p < h; ++p) ax.wo[u * h + p] = ax.wot[p * h + u] = q[(u + 1) * N + ne + p];
}

// out_p = sum_i w[i P + p] in_i for p < P, i < I: columns of K contiguous values (in_i at
// in + i in_stride, out_p at out + p out_stride). Four inputs per pass over an output column (three
// where I = 3), so that the loops over k are long (the layers) and the output is loaded and stored
// once per four.
void combine_columns(const double* w, int I, int P, const double* in, std::size_t in_stride, double* out,
                     std::size_t out_stride, std::size_t K) {
  for (int p = 0; p < P; ++p) {
    double* __restrict o = out + static_cast<std::size_t>(p) * out_stride;
    const auto col = [&](int i) { return in + static_cast<std::size_t>(i) * in_stride; };
    const auto wt = [&](int i) { return w[static_cast<std::size_t>(i * P + p)]; };
    int i = 0;
    if (I == 3) {  // the odd block of 7 points: one pass
      const double w0 = wt(0), w1 = wt(1), w2 = wt(2);
      const double *__restrict c0 = col(0), *__restrict c1 = col(1), *__restrict c2 = col(2);
      for (std::size_t k = 0; k < K; ++k) o[k] = w0 * c0[k] + w1 * c1[k] + w2 * c2[k];
      continue;
    }
    if (I >= 4) {
      const double w0 = wt(0), w1 = wt(1), w2 = wt(2), w3 = wt(3);
      const double *__restrict c0 = col(0), *__restrict c1 = col(1), *__restrict c2 = col(2), *__restrict c3 = col(3);
      for (std::size_t k = 0; k < K; ++k) o[k] = w0 * c0[k] + w1 * c1[k] + w2 * c2[k] + w3 * c3[k];
      i = 4;
    } else {
      const double w0 = wt(0);
      const double* __restrict c0 = col(0);
      for (std::size_t k = 0; k < K; ++k) o[k] = w0 * c0[k];
      i = 1;
    }
    for (; i + 4 <= I; i += 4) {
      const double w0 = wt(i), w1 = wt(i + 1), w2 = wt(i + 2), w3 = wt(i + 3);
      const double *__restrict c0 = col(i), *__restrict c1 = col(i + 1), *__restrict c2 = col(i + 2),
                   *__restrict c3 = col(i + 3);
      for (std::size_t k = 0; k < K; ++k) o[k] += w0 * c0[k] + w1 * c1[k] + w2 * c2[k] + w3 * c3[k];
    }
    for (; i + 2 <= I; i += 2) {
      const double w0 = wt(i), w1 = wt(i + 1);
      const double *__restrict c0 = col(i), *__restrict c1 = col(i + 1);
      for (std::size_t k = 0; k < K; ++k) o[k] += w0 * c0[k] + w1 * c1[k];
    }
    for (; i < I; ++i) {
      const double w0 = wt(i);
      const double* __restrict c0 = col(i);
      for (std::size_t k = 0; k < K; ++k) o[k] += w0 * c0[k];
    }
  }
}

// Columns of K values, the i-th at base + i stride.
struct Columns {
  double* base;
  std::size_t stride;
  double* operator()(int i) const { return base + static_cast<std::size_t>(i) * stride; }
};

// The fold of the n columns of in (the header of periodic_axis) into out: the even inputs in
// columns 0 .. ne - 1, the odd ones in ne .. n - 1.
void fold(const SpectralPcgPressureSolver::Axis& ax, Columns in, Columns out, std::size_t K) {
  const int n = ax.n, h = ax.h, ne = ax.ne;
  std::copy_n(in(0), K, out(0));
  for (int u = 1; u <= h; ++u) {
    const double *__restrict lo = in(u), *__restrict hi = in(n - u);
    double *__restrict s = out(u), *__restrict d = out(ne + u - 1);
    for (std::size_t k = 0; k < K; ++k) {
      s[k] = lo[k] + hi[k];
      d[k] = lo[k] - hi[k];
    }
  }
  if (n % 2 == 0) std::copy_n(in(n / 2), K, out(h + 1));
}

// Its inverse on the even (columns 0 .. ne - 1) and odd (ne .. n - 1) parts: out_u = E_u + O_u,
// out_{n-u} = E_u - O_u.
void unfold(const SpectralPcgPressureSolver::Axis& ax, Columns in, Columns out, std::size_t K) {
  const int n = ax.n, h = ax.h, ne = ax.ne;
  std::copy_n(in(0), K, out(0));
  for (int u = 1; u <= h; ++u) {
    const double *__restrict e = in(u), *__restrict o = in(ne + u - 1);
    double *__restrict lo = out(u), *__restrict hi = out(n - u);
    for (std::size_t k = 0; k < K; ++k) {
      lo[k] = e[k] + o[k];
      hi[k] = e[k] - o[k];
    }
  }
  if (n % 2 == 0) std::copy_n(in(h + 1), K, out(n / 2));
}

// c = Q^T r along one axis: r in `data` (n columns), scratch in `tmp`; the modes (periodic_axis's
// order) back in `data`.
void forward(const SpectralPcgPressureSolver::Axis& ax, Columns data, Columns tmp, std::size_t K) {
  fold(ax, data, tmp, K);
  combine_columns(ax.we.data(), ax.ne, ax.ne, tmp(0), tmp.stride, data(0), data.stride, K);
  if (ax.h > 0) combine_columns(ax.wo.data(), ax.h, ax.h, tmp(ax.ne), tmp.stride, data(ax.ne), data.stride, K);
}

// r = Q c, the inverse of forward.
void backward(const SpectralPcgPressureSolver::Axis& ax, Columns data, Columns tmp, std::size_t K) {
  combine_columns(ax.wet.data(), ax.ne, ax.ne, data(0), data.stride, tmp(0), tmp.stride, K);
  if (ax.h > 0) combine_columns(ax.wot.data(), ax.h, ax.h, data(ax.ne), data.stride, tmp(ax.ne), tmp.stride, K);
  unfold(ax, tmp, data, K);
}

}  // namespace

bool SpectralPcgPressureSolver::factorise(const FluidGrid& g, const std::array<std::vector<double>, 3>& c) {
  const int nx = g.nx(), ny = g.ny(), nz = g.nz();
  // The same on every brick (they are all cut alike, and a slab holds whole planes).
  if (nx != g.n_whole(0) || ny != g.n_whole(1) || nx + ny > kMaxSpectralWidth) return false;
  if (nx != nx_ || ny != ny_) {
    nx_ = nx;
    ny_ = ny;
    nm_ = nx * ny;
    periodic_axis(nx, ax_);
    periodic_axis(ny, ay_);
  }
  // The slab's own conditions (local data), then the global plane sums: every brick reaches the
  // collective calls, and the decision is taken together.
  bool ok = factorise_modes(g, c);
  const double ih2z = 1.0 / (g.h(2) * g.h(2));
  // The plane correction's couplings B_K (sums over the planes, whole-grid faces), as the line
  // solver builds them.
  const int nzw = g.nz_whole();
  plane_b_.assign(static_cast<std::size_t>(nzw), 0.0);
  plane_s_.assign(static_cast<std::size_t>(nzw), 0.0);
  plane_c_.assign(static_cast<std::size_t>(nz), 0.0);
  for (int k = 0; k < nz; ++k) {
    double b = 0.0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) b += c[2][g.index(i, j, k)] * ih2z;
    plane_b_[static_cast<std::size_t>(g.k_offset() + k)] = b;
  }
  if (g.comm()) g.comm()->sum(plane_b_);
  for (int K = 1; K < nzw; ++K)
    if (!(plane_b_[static_cast<std::size_t>(K)] > 0 && std::isfinite(plane_b_[static_cast<std::size_t>(K)]))) ok = false;
  return g.global_max(ok ? 0.0 : 1.0) == 0.0;
}

bool SpectralPcgPressureSolver::factorise_modes(const FluidGrid& g, const std::array<std::vector<double>, 3>& c) {
  const int nx = nx_, ny = ny_, nz = g.nz();
  const std::size_t nm = static_cast<std::size_t>(nm_);
  const double ih2[3] = {1.0 / (g.h(0) * g.h(0)), 1.0 / (g.h(1) * g.h(1)), 1.0 / (g.h(2) * g.h(2))};
  const double inv_n = 1.0 / nm_;
  // Plane averages: x and y per layer, z per local face k = 0 .. nz (0 and nz: the faces to the
  // halo, walls or the neighbouring slab).
  const auto plane_mean = [&](const std::vector<double>& v, int k) {
    double s = 0.0;
    for (int j = 0; j < ny; ++j) {
      const std::size_t row = g.index(0, j, k);
      for (int i = 0; i < nx; ++i) s += v[row + static_cast<std::size_t>(i)];
    }
    return s * inv_n;
  };
  std::vector<double>& bz = plane_s_;  // the z-couplings cz_K / hz^2, K = 0 .. nz (scratch, reset after)
  bz.assign(static_cast<std::size_t>(nz) + 1, 0.0);
  for (int k = 0; k <= nz; ++k) bz[static_cast<std::size_t>(k)] = plane_mean(c[2], k) * ih2[2];
  for (int k = 0; k <= nz; ++k)
    if (!std::isfinite(bz[static_cast<std::size_t>(k)])) return false;
  // Mode-major storage: the column of mode q over the layers is [q nz, q nz + nz).
  const std::size_t NZ = static_cast<std::size_t>(nz);
  mm_.resize(NZ * nm);  // every entry written below (resize: no fill once the size is set)
  ip_.resize(NZ * nm);
  hat_.resize(NZ * nm);  // scratch of apply_preconditioner, written before it is read
  col_.resize(NZ * nm);
  std::vector<double> t(nm, 0.0);
  for (int k = 0; k < nz; ++k) {
    const std::size_t K = static_cast<std::size_t>(k);
    const double ex = plane_mean(c[0], k) * ih2[0], ey = plane_mean(c[1], k) * ih2[1];
    if (!std::isfinite(ex) || !std::isfinite(ey)) return false;
    const double b_below = k > 0 ? bz[K] : 0.0;
    const double b_above = k + 1 < nz ? bz[K + 1] : 0.0;
    if (k + 1 < nz && !(b_above > 0)) return false;  // a closed interior plane: the problem splits
    const double halo = (k == 0 ? bz[0] : 0.0) + (k == nz - 1 ? bz[NZ] : 0.0);
    for (int n = 0; n < ny; ++n)
      for (int m = 0; m < nx; ++m) {
        const std::size_t q = static_cast<std::size_t>(n * nx + m), at = q * NZ + K;
        const double e = ex * ax_.lambda[static_cast<std::size_t>(m)] + ey * ay_.lambda[static_cast<std::size_t>(n)] + halo;
        const double mult = k > 0 ? b_below * ip_[at - 1] : 0.0;
        t[q] = e + mult * t[q];  // d_k - b_{k+1}: a sum of non-negative terms
        const double piv = t[q] + b_above;
        mm_[at] = mult;
        ip_[at] = piv > 0 ? 1.0 / piv : 0.0;
      }
  }
  // The column ends: t > 0 unless every e of the mode is 0. That is the constants' mode (0, 0) of
  // a whole grid, left to the plane correction (its entries zeroed); any other (a grid without
  // x or y coupling in every layer) would make the preconditioner singular: the line solver.
  for (std::size_t q = 0; q < nm; ++q) {
    if (t[q] > 0) continue;
    if (q != 0) return false;
    std::fill_n(mm_.begin(), NZ, 0.0);
    std::fill_n(ip_.begin(), NZ, 0.0);
  }
  return true;
}

void SpectralPcgPressureSolver::set_coefficients(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c) {
  grid_ = &grid;
  c_ = &c;
  rhs_.resize(grid.storage_size());  // its owned entries are written by every solve
  // On a brick every rank takes the same branch: a brick cut in x or y fails the first test on
  // every rank, and the data-dependent conditions are combined over the ranks (factorise).
  active_ = factorise(grid, c);
  if (!active_) fallback_.set_coefficients(grid, c);
}

// c = R^T A_c^+ R r into plane_c_ (line_pressure_solver.hpp).
void SpectralPcgPressureSolver::plane_correction(const std::vector<double>& r) {
  plane_coarse_correction(*grid_, r, plane_b_, plane_s_, plane_c_);
}

double SpectralPcgPressureSolver::apply_preconditioner(const std::vector<double>& r, std::vector<double>& z) {
  const FluidGrid& g = *grid_;
  const int nx = nx_, ny = ny_, nz = g.nz();
  const std::size_t NZ = static_cast<std::size_t>(nz), sy = g.stride(1), nm = static_cast<std::size_t>(nm_);
  const std::size_t cols_x = static_cast<std::size_t>(nx) * NZ;  // one y-row of columns
  plane_correction(r);
  // The residual as columns over the layers: a[(j nx + i) nz + k] = r(i, j, k).
  double* __restrict a = col_.data();
  double* __restrict h = hat_.data();
  for (int k = 0; k < nz; ++k) {
    const double* rk = r.data() + g.index(0, 0, k);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        a[static_cast<std::size_t>(j * nx + i) * NZ + static_cast<std::size_t>(k)] =
            rk[static_cast<std::size_t>(j) * sy + static_cast<std::size_t>(i)];
  }
  // Q^T r: along x within each y-row, then along y for each x-mode: the coefficient of mode
  // (m, n) in a[(n nx + m) nz + k].
  for (int j = 0; j < ny; ++j)
    forward(ax_, {a + static_cast<std::size_t>(j) * cols_x, NZ}, {h + static_cast<std::size_t>(j) * cols_x, NZ}, NZ);
  for (int m = 0; m < nx; ++m)
    forward(ay_, {a + static_cast<std::size_t>(m) * NZ, cols_x}, {h + static_cast<std::size_t>(m) * NZ, cols_x}, NZ);
  // T^-1 per mode: L y = hat downwards, then D L^T z = y upwards (the modes side by side).
  const double* __restrict mm = mm_.data();
  const double* __restrict ip = ip_.data();
  for (int k = 1; k < nz; ++k)
    for (std::size_t q = 0; q < nm; ++q) {
      const std::size_t at = q * NZ + static_cast<std::size_t>(k);
      a[at] += mm[at] * a[at - 1];
    }
  for (std::size_t q = 0; q < nm; ++q) a[q * NZ + NZ - 1] *= ip[q * NZ + NZ - 1];
  for (int k = nz - 2; k >= 0; --k)
    for (std::size_t q = 0; q < nm; ++q) {
      const std::size_t at = q * NZ + static_cast<std::size_t>(k);
      a[at] = a[at] * ip[at] + mm[at + 1] * a[at + 1];
    }
  // Q z-hat: along y, then along x.
  for (int m = 0; m < nx; ++m)
    backward(ay_, {a + static_cast<std::size_t>(m) * NZ, cols_x}, {h + static_cast<std::size_t>(m) * NZ, cols_x}, NZ);
  for (int j = 0; j < ny; ++j)
    backward(ax_, {a + static_cast<std::size_t>(j) * cols_x, NZ}, {h + static_cast<std::size_t>(j) * cols_x, NZ}, NZ);
  // z = the columns + the plane correction, and r . z.
  double rz = 0.0;
  for (int k = 0; k < nz; ++k) {
    const double ck = plane_c_[static_cast<std::size_t>(k)];
    const std::size_t base = g.index(0, 0, k);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t P = base + static_cast<std::size_t>(j) * sy + static_cast<std::size_t>(i);
        z[P] = a[static_cast<std::size_t>(j * nx + i) * NZ + static_cast<std::size_t>(k)] + ck;
        rz += r[P] * z[P];
      }
  }
  return g.global_sum(rz);
}

KrylovStats SpectralPcgPressureSolver::solve(const std::vector<double>& f, std::vector<double>& x, double threshold,
                                             int max_iterations) {
  if (!active_) return fallback_.solve(f, x, threshold, max_iterations);
  auto precondition = [&](const std::vector<double>& r, std::vector<double>& z) { return apply_preconditioner(r, z); };
  return solve_negative_poisson(*grid_, *c_, precondition, f, x, threshold, max_iterations, rhs_, work_);
}

}  // namespace slurry
