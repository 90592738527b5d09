#pragma once
// Matrix-free preconditioned conjugate gradient on the fluid grid, shared by the pressure
// projection and the implicit momentum predictor. The operator is a callable
// apply(p, q): q = A p on the unknowns (it may fill p's halo first); the preconditioner a
// callable (preconditioned_cg_with) or the inverse diagonal (preconditioned_cg, Jacobi). Unknowns
// are the owned (i, j) and k in [k_begin, k_end); entries outside stay untouched. Stopping: max|b - A x| <= threshold (the max norm, because mass
// conservation is judged cell by cell), on the true residual (cg_confirm). Dot products and norms go through FluidGrid::sum/max,
// i.e. through the global reductions.
#include <algorithm>
#include <cmath>
#include <vector>

#include "slurry/fluid/fluid_grid.hpp"

namespace slurry {

struct KrylovStats {
  int iterations = 0;
  double residual = 0;   // max |b - A x| at exit
  double threshold = 0;  // the stopping threshold used
  bool converged = false;
};

struct KrylovWork {
  std::vector<double> r, z, p, q;
  void resize(std::size_t n) {
    r.assign(n, 0.0); z.assign(n, 0.0); p.assign(n, 0.0); q.assign(n, 0.0);
  }
};

// The CG's start: r = b - A x into w.r; true (st complete) where x already meets the threshold.
template <class Apply>
bool cg_start(const FluidGrid& g, int k_begin, int k_end, Apply& apply, const std::vector<double>& b,
              const std::vector<double>& x, double threshold, KrylovWork& w, KrylovStats& st) {
  st.threshold = threshold;
  if (w.r.size() != g.storage_size()) w.resize(g.storage_size());
  g.for_each(k_begin, k_end, [&](int, int, int, std::size_t c) { w.p[c] = x[c]; });
  apply(w.p, w.q);
  g.for_each(k_begin, k_end, [&](int, int, int, std::size_t c) { w.r[c] = b[c] - w.q[c]; });
  st.residual = std::max(0.0, g.max(k_begin, k_end, [&](int, int, int, std::size_t c) { return std::abs(w.r[c]); }));
  if (st.residual > threshold) return false;
  st.converged = std::isfinite(st.residual);
  return true;
}

// The CG's step along p: q = A p, alpha = r.z / p.q, x += alpha p, r -= alpha q (the updates in the
// residual's max-norm sweep); false, nothing updated, where p.q is not positive (breakdown or NaN).
template <class Apply>
bool cg_advance(const FluidGrid& g, int k_begin, int k_end, Apply& apply, double rz, std::vector<double>& x,
                KrylovWork& w, KrylovStats& st) {
  apply(w.p, w.q);
  const double pq = g.sum(k_begin, k_end, [&](int, int, int, std::size_t c) { return w.p[c] * w.q[c]; });
  if (!(pq > 0)) return false;
  const double alpha = rz / pq;
  st.residual = g.max(k_begin, k_end, [&](int, int, int, std::size_t c) {
    x[c] += alpha * w.p[c];
    w.r[c] -= alpha * w.q[c];
    return std::abs(w.r[c]);
  });
  return true;
}

// The recurrence's residual (r -= alpha q) drifts from b - A x by rounding over the iterations, so
// it may meet the threshold while b - A x is still a few ulps above it (seen on long threaded
// solves: 1.0071e-12 against 1.0061e-12). Convergence is confirmed on the true residual, computed
// as cg_start does (x copied into w.z, which the next preconditioning overwrites; A x into w.q,
// which the next step overwrites): true, st.residual its max-norm, where it meets the threshold;
// otherwise the iteration goes on from it (w.r = b - A x: residual replacement). One operator
// application per solve; x is not changed, so a solve that is confirmed keeps its bits.
template <class Apply>
bool cg_confirm(const FluidGrid& g, int k_begin, int k_end, Apply& apply, const std::vector<double>& b,
                const std::vector<double>& x, double threshold, KrylovWork& w, KrylovStats& st) {
  g.for_each(k_begin, k_end, [&](int, int, int, std::size_t c) { w.z[c] = x[c]; });
  apply(w.z, w.q);
  const double true_residual =
      g.max(k_begin, k_end, [&](int, int, int, std::size_t c) { return std::abs(b[c] - w.q[c]); });
  st.residual = true_residual;
  if (true_residual <= threshold) return true;
  g.for_each(k_begin, k_end, [&](int, int, int, std::size_t c) { w.r[c] = b[c] - w.q[c]; });
  return false;
}

// PCG with any symmetric positive definite preconditioner M: precondition(r, z) sets z = M^-1 r on
// the unknowns and returns the global sum of r z over them (collective on a brick, like
// FluidGrid::sum). The pressure's z-line preconditioner (line_pressure_solver.hpp) and the Jacobi
// one below use it. A non-finite rz or p q (NaN input, a singular M) ends the loop unconverged.
template <class Apply, class Precondition>
KrylovStats preconditioned_cg_with(const FluidGrid& g, int k_begin, int k_end, Apply&& apply,
                                   Precondition&& precondition, const std::vector<double>& b,
                                   std::vector<double>& x, double threshold, int max_iterations,
                                   KrylovWork& w) {
  KrylovStats st;
  if (cg_start(g, k_begin, k_end, apply, b, x, threshold, w, st)) return st;
  double rz = precondition(w.r, w.z);
  g.for_each(k_begin, k_end, [&](int, int, int, std::size_t c) { w.p[c] = w.z[c]; });
  for (st.iterations = 1; st.iterations <= max_iterations; ++st.iterations) {
    if (!(rz > 0) || !std::isfinite(rz)) break;  // M not SPD on r, or NaN: not converged
    if (!cg_advance(g, k_begin, k_end, apply, rz, x, w, st)) break;  // breakdown (or NaN): not converged
    if (st.residual <= threshold && cg_confirm(g, k_begin, k_end, apply, b, x, threshold, w, st)) {
      st.converged = true;
      return st;
    }
    const double rz_new = precondition(w.r, w.z);
    const double beta = rz_new / rz;
    rz = rz_new;
    g.for_each(k_begin, k_end, [&](int, int, int, std::size_t c) { w.p[c] = w.z[c] + beta * w.p[c]; });
  }
  st.iterations = std::min(st.iterations, max_iterations);
  st.converged = false;
  return st;
}

// Jacobi-preconditioned CG (M = the diagonal, given inverted): z = inv_diag r rides along in the
// sweep of r.z (sum and for_each visit the cells in the same order, so the sums are those of
// separate sweeps, bit for bit).
template <class Apply>
KrylovStats preconditioned_cg(const FluidGrid& g, int k_begin, int k_end, Apply&& apply,
                              const std::vector<double>& inv_diag, const std::vector<double>& b,
                              std::vector<double>& x, double threshold, int max_iterations,
                              KrylovWork& w) {
  const auto jacobi = [&](const std::vector<double>& r, std::vector<double>& z) {
    return g.sum(k_begin, k_end, [&](int, int, int, std::size_t c) {
      z[c] = inv_diag[c] * r[c];
      return r[c] * z[c];
    });
  };
  return preconditioned_cg_with(g, k_begin, k_end, apply, jacobi, b, x, threshold, max_iterations, w);
}

}  // namespace slurry
