#include "slurry/analysis/fits.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "slurry/core/error.hpp"

namespace slurry {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kZ975 = 1.959963984540054;  // standard normal 97.5% quantile
enum : int { kC = 0, kLambda = 1, kPhiJ = 2 };

using Vec = std::array<double, 3>;
using Mat = std::array<std::array<double, 3>, 3>;

bool has_error(const KdPoint& p) { return std::isfinite(p.eta_r_err) && p.eta_r_err > 0; }

// Inverts the leading n x n block of a symmetric positive definite matrix (Gauss-Jordan with
// partial pivoting; n <= 3). Returns false when it is singular.
bool invert(Mat a, int n, Mat& inv) {
  inv = Mat{};
  for (int i = 0; i < n; ++i) inv[i][i] = 1;
  for (int col = 0; col < n; ++col) {
    int piv = col;
    for (int r = col + 1; r < n; ++r)
      if (std::abs(a[r][col]) > std::abs(a[piv][col])) piv = r;
    if (!(std::abs(a[piv][col]) > 0)) return false;
    std::swap(a[piv], a[col]);
    std::swap(inv[piv], inv[col]);
    const double d = a[col][col];
    for (int k = 0; k < n; ++k) { a[col][k] /= d; inv[col][k] /= d; }
    for (int r = 0; r < n; ++r) {
      if (r == col) continue;
      const double f = a[r][col];
      for (int k = 0; k < n; ++k) { a[r][k] -= f * a[col][k]; inv[r][k] -= f * inv[col][k]; }
    }
  }
  return true;
}

struct Problem {
  std::span<const KdPoint> pts;
  bool weighted = false;
  std::array<bool, 3> free{};
  std::vector<int> idx;  // indices (kC, kLambda, kPhiJ) of the free parameters
  double phi_max = 0;

  double sigma(const KdPoint& p) const { return weighted ? p.eta_r_err : 1.0; }
  bool valid(const Vec& th) const {
    return std::isfinite(th[kC]) && std::isfinite(th[kLambda]) && std::isfinite(th[kPhiJ]) && th[kC] > 0 &&
           th[kPhiJ] > phi_max;
  }
  double chi2(const Vec& th) const {
    if (!valid(th)) return std::numeric_limits<double>::infinity();
    double s = 0;
    for (const auto& p : pts) {
      const double r = (p.eta_r - krieger_dougherty(p.phi, th[kC], th[kLambda], th[kPhiJ])) / sigma(p);
      s += r * r;
    }
    return std::isfinite(s) ? s : std::numeric_limits<double>::infinity();
  }
  // J^T J and J^T r over the free parameters (J of the weighted model, r the weighted residual).
  void normal_equations(const Vec& th, Mat& jtj, Vec& jtr) const {
    jtj = Mat{};
    jtr = Vec{};
    const int n = static_cast<int>(idx.size());
    for (const auto& p : pts) {
      const double s = sigma(p);
      const double u = 1.0 - p.phi / th[kPhiJ];
      const double m = krieger_dougherty(p.phi, th[kC], th[kLambda], th[kPhiJ]);
      // dm/dC = m/C, dm/dlambda = -m ln u, dm/dphi_j = -lambda m phi / (phi_j^2 u)
      const Vec d{m / th[kC], -m * std::log(u), -th[kLambda] * m * p.phi / (th[kPhiJ] * th[kPhiJ] * u)};
      Vec g{};
      for (int a = 0; a < n; ++a) g[a] = d[idx[a]] / s;
      const double r = (p.eta_r - m) / s;
      for (int a = 0; a < n; ++a) {
        jtr[a] += g[a] * r;
        for (int b = 0; b < n; ++b) jtj[a][b] += g[a] * g[b];
      }
    }
  }
};

// Starting point: for trial phi_j (fixed, or on a log grid of gaps above the largest phi), the
// model is linear in (ln C, lambda) in log space: ln eta = ln C + lambda x, x = -ln(1 - phi/phi_j).
// Weights eta^2/sigma^2 make that log-space fit approximate the eta-space chi^2.
Vec initial_guess(const Problem& pr, const Vec& fixed) {
  auto linear = [&](double phi_j) {
    Vec th = fixed;
    th[kPhiJ] = phi_j;
    double sw = 0, swx = 0, swy = 0, swxx = 0, swxy = 0;
    for (const auto& p : pr.pts) {
      const double w = (p.eta_r * p.eta_r) / (pr.sigma(p) * pr.sigma(p));
      const double x = -std::log(1.0 - p.phi / phi_j), y = std::log(p.eta_r);
      sw += w; swx += w * x; swy += w * y; swxx += w * x * x; swxy += w * x * y;
    }
    if (pr.free[kC] && pr.free[kLambda]) {
      const double det = sw * swxx - swx * swx;
      if (std::abs(det) > 0) {
        th[kLambda] = (sw * swxy - swx * swy) / det;
        th[kC] = std::exp((swy - th[kLambda] * swx) / sw);
      }
    } else if (pr.free[kC]) {
      th[kC] = std::exp((swy - th[kLambda] * swx) / sw);
    } else if (pr.free[kLambda]) {
      const double lnC = std::log(th[kC]);
      if (swxx > 0) th[kLambda] = (swxy - lnC * swx) / swxx;
    }
    return th;
  };
  if (!pr.free[kPhiJ]) return linear(fixed[kPhiJ]);
  Vec best = linear(pr.phi_max + 1.0);
  double best_chi2 = pr.chi2(best);
  constexpr int kGrid = 241;
  for (int i = 0; i < kGrid; ++i) {
    const double gap = 1e-5 * std::pow(10.0, 5.3 * i / (kGrid - 1));  // 1e-5 .. 2
    const Vec th = linear(pr.phi_max + gap);
    const double c2 = pr.chi2(th);
    if (c2 < best_chi2) { best_chi2 = c2; best = th; }
  }
  return best;
}

FitParameter make_parameter(double value, bool fixed) {
  FitParameter p;
  p.value = value;
  p.fixed = fixed;
  p.ci_low = p.ci_high = value;
  return p;
}

}  // namespace

double krieger_dougherty(double phi, double C, double lambda, double phi_j) {
  if (!(phi < phi_j)) return kNaN;
  return C * std::pow(1.0 - phi / phi_j, -lambda);
}

double student_t_975(int dof) {
  static constexpr double table[30] = {12.7062047, 4.3026527, 3.1824463, 2.7764451, 2.5705818, 2.4469119,
                                       2.3646243,  2.3060041, 2.2621572, 2.2281389, 2.2009852, 2.1788128,
                                       2.1603687,  2.1447867, 2.1314495, 2.1199053, 2.1098156, 2.1009220,
                                       2.0930241,  2.0859634, 2.0796138, 2.0738731, 2.0686576, 2.0638986,
                                       2.0595386,  2.0555294, 2.0518311, 2.0484071, 2.0452296, 2.0422725};
  if (dof < 1) return kNaN;
  if (dof <= 30) return table[dof - 1];
  // Cornish-Fisher expansion about the normal quantile (error < 1e-6 for dof > 30).
  const double z = kZ975, v = dof;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * v) + (5 * z5 + 16 * z3 + 3 * z) / (96 * v * v) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * v * v * v);
}

KdFit fit_krieger_dougherty(std::span<const KdPoint> points, const KdFitOptions& o) {
  Problem pr;
  pr.pts = points;
  pr.free = {!o.fix_C, !o.fix_lambda, !o.fix_phi_j};
  for (int k = 0; k < 3; ++k)
    if (pr.free[k]) pr.idx.push_back(k);
  const int n_free = static_cast<int>(pr.idx.size());
  const int n = static_cast<int>(points.size());
  if (n_free == 0)
    throw InputError("kd_fit.free_parameters", "none", "at least one of C, lambda, phi_j must be free");
  if (o.fix_C && !(std::isfinite(*o.fix_C) && *o.fix_C > 0))
    throw InputError("kd_fit.C", fmt::format("{}", *o.fix_C), "a fixed C must be > 0");
  if (o.fix_lambda && !std::isfinite(*o.fix_lambda))
    throw InputError("kd_fit.lambda", fmt::format("{}", *o.fix_lambda), "a fixed lambda must be finite");
  if (n < n_free)
    throw InputError("kd_fit.points", std::to_string(n),
                     fmt::format("at least {} points (one per free parameter) for Eq. (51)", n_free));
  std::vector<double> phis;
  for (const auto& p : points) {
    if (!(std::isfinite(p.phi) && p.phi > 0 && p.phi < 1))
      throw InputError("kd_fit.phi", fmt::format("{}", p.phi), "0 < phi < 1");
    if (!(std::isfinite(p.eta_r) && p.eta_r > 0))
      throw InputError("kd_fit.eta_r", fmt::format("{} (at phi = {})", p.eta_r, p.phi), "eta_r > 0");
    pr.phi_max = std::max(pr.phi_max, p.phi);
    phis.push_back(p.phi);
  }
  std::sort(phis.begin(), phis.end());
  const auto n_distinct = std::unique(phis.begin(), phis.end()) - phis.begin();
  if (n_distinct < n_free)
    throw InputError("kd_fit.points", fmt::format("{} distinct phi", n_distinct),
                     fmt::format("at least {} distinct volume fractions for {} free parameters", n_free, n_free));
  if (o.fix_phi_j && !(std::isfinite(*o.fix_phi_j) && *o.fix_phi_j > pr.phi_max))
    throw InputError("kd_fit.phi_j", fmt::format("{}", *o.fix_phi_j),
                     fmt::format("a fixed phi_j above every phi (largest {}): Eq. (51) is undefined for phi >= phi_j",
                                 pr.phi_max));
  pr.weighted = std::all_of(points.begin(), points.end(), has_error);

  const Vec fixed{o.fix_C.value_or(1.0), o.fix_lambda.value_or(2.0), o.fix_phi_j.value_or(pr.phi_max + 0.05)};
  Vec th = initial_guess(pr, fixed);
  double c2 = pr.chi2(th);

  // Levenberg-Marquardt with Marquardt's diagonal scaling; steps that leave the domain of
  // Eq. (51) (phi_j <= max phi, C <= 0) count as failed and raise the damping.
  KdFit fit;
  double mu = 1e-3;
  for (fit.iterations = 0; fit.iterations < 500; ++fit.iterations) {
    Mat jtj;
    Vec jtr;
    pr.normal_equations(th, jtj, jtr);
    bool accepted = false;
    double rel_step = 0;
    for (int tries = 0; tries < 60 && !accepted; ++tries) {
      Mat a = jtj;
      for (int k = 0; k < n_free; ++k) a[k][k] += mu * (jtj[k][k] > 0 ? jtj[k][k] : 1.0);
      Mat ainv;
      if (!invert(a, n_free, ainv)) { mu *= 10; continue; }
      Vec trial = th;
      rel_step = 0;
      for (int k = 0; k < n_free; ++k) {
        double step = 0;
        for (int l = 0; l < n_free; ++l) step += ainv[k][l] * jtr[l];
        trial[pr.idx[k]] += step;
        rel_step = std::max(rel_step, std::abs(step) / (std::abs(th[pr.idx[k]]) + 1e-12));
      }
      const double c2_trial = pr.chi2(trial);
      if (c2_trial <= c2) {
        const double drop = c2 - c2_trial;
        th = trial;
        c2 = c2_trial;
        mu = std::max(mu / 10, 1e-12);
        accepted = true;
        if (drop <= 1e-14 * c2 + 1e-300 || rel_step < 1e-13) fit.converged = true;
      } else {
        mu *= 10;
      }
    }
    if (!accepted) { fit.converged = true; break; }  // no downhill step left: at the minimum
    if (fit.converged || c2 == 0) { fit.converged = true; break; }
  }

  fit.n_points = n;
  fit.n_free = n_free;
  fit.dof = n - n_free;
  fit.chi2 = c2;
  fit.reduced_chi2 = fit.dof > 0 ? c2 / fit.dof : kNaN;
  fit.weighted = pr.weighted;
  fit.C = make_parameter(th[kC], !pr.free[kC]);
  fit.lambda = make_parameter(th[kLambda], !pr.free[kLambda]);
  fit.phi_j = make_parameter(th[kPhiJ], !pr.free[kPhiJ]);

  Mat jtj;
  Vec jtr;
  pr.normal_equations(th, jtj, jtr);
  Mat cov;
  double scale = 1.0;
  if (!pr.weighted) {
    scale = fit.dof > 0 ? fit.reduced_chi2 : kNaN;
    fit.covariance_scaled = true;
  } else if (fit.dof > 0 && fit.reduced_chi2 > 1) {
    scale = fit.reduced_chi2;
    fit.covariance_scaled = true;
  }
  fit.ci_quantile = fit.covariance_scaled ? (fit.dof > 0 ? student_t_975(fit.dof) : kNaN) : kZ975;
  if (!invert(jtj, n_free, cov))
    for (auto& row : cov) row.fill(kNaN);
  for (int a = 0; a < n_free; ++a)
    for (int b = 0; b < n_free; ++b) fit.covariance[pr.idx[a]][pr.idx[b]] = cov[a][b] * scale;
  FitParameter* params[3] = {&fit.C, &fit.lambda, &fit.phi_j};
  for (int k : pr.idx) {
    FitParameter& p = *params[k];
    p.std_error = std::sqrt(fit.covariance[k][k]);
    p.ci_low = p.value - fit.ci_quantile * p.std_error;
    p.ci_high = p.value + fit.ci_quantile * p.std_error;
  }
  return fit;
}

}  // namespace slurry
