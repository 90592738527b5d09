#pragma once
// The Krieger-Dougherty law, Eq. (51): eta_r = C (1 - phi/phi_j)^-lambda, and its weighted
// nonlinear least-squares fit (Levenberg-Marquardt, written here: three parameters at most).
// Each of C, lambda, phi_j is fixed or free; the paper fixes C = 1, lambda = 2 and fits phi_j
// (Fig. 4), and for Eq. (57) fixes C = 1 and phi_j = phi_j* and fits lambda (Fig. 7b).
// docs/analysis.md states every formula and choice.
#include <array>
#include <optional>
#include <span>
#include <string>

namespace slurry {

// One measured viscosity. eta_r_err is the standard error of eta_r; <= 0 or non-finite means
// "not given" (then every point of the fit gets unit weight, see KdFit::weighted).
struct KdPoint {
  double phi = 0, eta_r = 0, eta_r_err = 0;
};

// Eq. (51). Requires phi < phi_j (else NaN).
double krieger_dougherty(double phi, double C, double lambda, double phi_j);

struct KdFitOptions {
  std::optional<double> fix_C, fix_lambda, fix_phi_j;  // nullopt: free
};

struct FitParameter {
  double value = 0;
  bool fixed = false;
  double std_error = 0;            // 0 when fixed; NaN when it cannot be estimated (dof = 0, unit weights)
  double ci_low = 0, ci_high = 0;  // 95% confidence interval: value -/+ q * std_error
};

struct KdFit {
  FitParameter C, lambda, phi_j;
  int n_points = 0, n_free = 0, dof = 0;  // dof = n_points - n_free
  double chi2 = 0;                        // sum of squared (weighted) residuals in eta_r
  double reduced_chi2 = 0;                // chi2/dof (NaN when dof = 0)
  bool weighted = false;                  // true: residuals divided by eta_r_err; false: unit weights
  // true when the covariance was multiplied by reduced_chi2: always with unit weights (dof > 0),
  // and with given errors only when reduced_chi2 > 1 (the errors under-explain the scatter).
  bool covariance_scaled = false;
  double ci_quantile = 0;  // q of the intervals: Student t(dof, 0.975) when scaled, else 1.959964
  bool converged = false;
  int iterations = 0;
  std::array<std::array<double, 3>, 3> covariance{};  // order C, lambda, phi_j; zero rows for fixed ones
};

// Fits Eq. (51) to `points`. Throws InputError (key "kd_fit.*") when there are fewer points than
// free parameters, nothing is free, a point has phi <= 0 or eta_r <= 0 or non-finite values,
// a fixed C <= 0, or a fixed phi_j <= some phi (Eq. 51 undefined there).
KdFit fit_krieger_dougherty(std::span<const KdPoint> points, const KdFitOptions& options);

// Two-sided 97.5% quantile of Student's t with `dof` degrees of freedom (dof >= 1), the factor
// of a 95% interval when the variance is estimated from the residuals.
double student_t_975(int dof);

}  // namespace slurry
