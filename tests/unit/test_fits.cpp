// Fits and the apparent-particle model (src/slurry/analysis/fits.hpp, fit_apparent_particles.hpp,
// fit_runs.hpp) and `slurry analyze` end to end. docs/analysis.md states the formulas.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>
#include <sys/wait.h>

#include "slurry/analysis/fit_apparent_particles.hpp"
#include "slurry/analysis/fit_runs.hpp"
#include "slurry/analysis/fits.hpp"
#include "slurry/core/error.hpp"
#include "slurry/interactions/repulsion.hpp"

namespace slurry {
namespace {

std::vector<KdPoint> kd_data(double C, double lambda, double phi_j, const std::vector<double>& phis,
                             double rel_err = 0.0) {
  std::vector<KdPoint> pts;
  for (double phi : phis) {
    const double eta = krieger_dougherty(phi, C, lambda, phi_j);
    pts.push_back({phi, eta, rel_err * eta});
  }
  return pts;
}

KdFitOptions opts(std::optional<double> C, std::optional<double> lambda, std::optional<double> phi_j) {
  KdFitOptions o;
  o.fix_C = C;
  o.fix_lambda = lambda;
  o.fix_phi_j = phi_j;
  return o;
}

const std::vector<double> kPhis{0.30, 0.35, 0.40, 0.45, 0.48, 0.50, 0.52, 0.55, 0.57};

TEST(KriegerDougherty, FormulaEq51) {
  EXPECT_DOUBLE_EQ(krieger_dougherty(0.55, 1.0, 2.0, 0.66), 36.0);  // (1 - 5/6)^-2
  EXPECT_NEAR(krieger_dougherty(0.55, 1.0, 2.0, 0.61), std::pow(1 - 0.55 / 0.61, -2.0), 1e-12);
  // C = 1, lambda = 2.5 phi_j recovers Einstein's 1 + 2.5 phi at small phi (Sec. V.A uses lambda = 2.5 phi_j).
  EXPECT_NEAR(krieger_dougherty(1e-4, 1.0, 2.5 * 0.64, 0.64), 1 + 2.5e-4, 1e-7);
  EXPECT_TRUE(std::isnan(krieger_dougherty(0.7, 1.0, 2.0, 0.66)));
}

TEST(KriegerDougherty, RecoversExactParametersAllFree) {
  const auto pts = kd_data(1.3, 2.2, 0.62, kPhis, 0.02);
  const KdFit f = fit_krieger_dougherty(pts, {});
  EXPECT_TRUE(f.converged);
  EXPECT_NEAR(f.C.value, 1.3, 1e-6);
  EXPECT_NEAR(f.lambda.value, 2.2, 1e-6);
  EXPECT_NEAR(f.phi_j.value, 0.62, 1e-8);
  EXPECT_EQ(f.dof, static_cast<int>(kPhis.size()) - 3);
  EXPECT_LT(f.chi2, 1e-10);
  EXPECT_TRUE(f.weighted);
  EXPECT_FALSE(f.covariance_scaled);  // reduced chi2 ~ 0 < 1: the given errors are used as they are
  EXPECT_NEAR(f.ci_quantile, 1.959964, 1e-6);
  EXPECT_GT(f.phi_j.std_error, 0);
  EXPECT_NEAR(f.phi_j.ci_high - f.phi_j.value, f.ci_quantile * f.phi_j.std_error, 1e-15);
}

TEST(KriegerDougherty, FixedParameterVariants) {
  {  // the paper's Fig. 4 convention: C = 1, lambda = 2 fixed, phi_j fitted
    const KdFit f = fit_krieger_dougherty(kd_data(1, 2, 0.61, kPhis, 0.05), opts(1.0, 2.0, std::nullopt));
    EXPECT_NEAR(f.phi_j.value, 0.61, 1e-10);
    EXPECT_TRUE(f.C.fixed);
    EXPECT_TRUE(f.lambda.fixed);
    EXPECT_EQ(f.C.std_error, 0);
    EXPECT_EQ(f.n_free, 1);
  }
  {  // other fixed values
    const KdFit f = fit_krieger_dougherty(kd_data(1.5, 2.5, 0.64, kPhis, 0.05), opts(1.5, 2.5, std::nullopt));
    EXPECT_NEAR(f.phi_j.value, 0.64, 1e-10);
  }
  {  // C fixed, lambda and phi_j free
    const KdFit f = fit_krieger_dougherty(kd_data(1, 1.7, 0.66, kPhis, 0.05), opts(1.0, std::nullopt, std::nullopt));
    EXPECT_NEAR(f.lambda.value, 1.7, 1e-7);
    EXPECT_NEAR(f.phi_j.value, 0.66, 1e-8);
  }
  {  // lambda fixed, C and phi_j free
    const KdFit f = fit_krieger_dougherty(kd_data(0.8, 2, 0.60, kPhis, 0.05), opts(std::nullopt, 2.0, std::nullopt));
    EXPECT_NEAR(f.C.value, 0.8, 1e-7);
    EXPECT_NEAR(f.phi_j.value, 0.60, 1e-8);
  }
  {  // Eq. (57): C = 1 and phi_j = phi_j* fixed, lambda fitted; one point = the closed form
    const std::vector<KdPoint> one{{0.55, 30.0, 1.5}};
    const KdFit f = fit_krieger_dougherty(one, opts(1.0, std::nullopt, 0.66));
    const Eq57Lambda l = kd_exponent_eq57(30.0, 1.5, 0.55, 0.66, 1.0);
    EXPECT_NEAR(f.lambda.value, l.lambda, 1e-10);
    EXPECT_NEAR(f.lambda.std_error, l.lambda_error, 1e-10);  // dof = 0: the given error, propagated
    EXPECT_EQ(f.dof, 0);
  }
}

// The paper gives no tabulated data for Fig. 4, only the fitted phi_j = 0.66 (mu = 0) and 0.61
// (mu = 1) with C = 1, lambda = 2. Points on those curves at the paper's range of phi, with 3%
// scatter and errors, must give its phi_j back within the interval.
TEST(KriegerDougherty, PaperFig4JammingFractions) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (double phi_j : {0.66, 0.61}) {
    std::vector<KdPoint> pts;
    for (double phi : {0.40, 0.45, 0.48, 0.50, 0.52, 0.55, 0.57, 0.58}) {
      const double eta = krieger_dougherty(phi, 1, 2, phi_j);
      pts.push_back({phi, eta * (1 + 0.03 * unit(rng)), 0.03 * eta});
    }
    const KdFit f = fit_krieger_dougherty(pts, opts(1.0, 2.0, std::nullopt));
    EXPECT_NEAR(f.phi_j.value, phi_j, 0.002);
    EXPECT_LE(f.phi_j.ci_low, phi_j);
    EXPECT_GE(f.phi_j.ci_high, phi_j);
  }
}

// With noise drawn from the given errors, the 95% intervals cover the truth ~95% of the time.
TEST(KriegerDougherty, IntervalsCoverTruthWithNoise) {
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> unit(0.0, 1.0);
  const int trials = 300;
  int cover_all3[3] = {0, 0, 0}, cover_phi_j = 0, scaled = 0;
  for (int t = 0; t < trials; ++t) {
    auto pts = kd_data(1.0, 2.0, 0.63, kPhis, 0.04);
    for (auto& p : pts) p.eta_r += p.eta_r_err * unit(rng);
    const KdFit f = fit_krieger_dougherty(pts, {});
    const double truth[3] = {1.0, 2.0, 0.63};
    const FitParameter* ps[3] = {&f.C, &f.lambda, &f.phi_j};
    for (int k = 0; k < 3; ++k) cover_all3[k] += ps[k]->ci_low <= truth[k] && truth[k] <= ps[k]->ci_high;
    scaled += f.covariance_scaled;
    const KdFit g = fit_krieger_dougherty(pts, opts(1.0, 2.0, std::nullopt));
    cover_phi_j += g.phi_j.ci_low <= 0.63 && 0.63 <= g.phi_j.ci_high;
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(cover_all3[k], 0.88 * trials) << "parameter " << k;
    EXPECT_LE(cover_all3[k], 0.995 * trials) << "parameter " << k;
  }
  EXPECT_GE(cover_phi_j, 0.90 * trials);
  EXPECT_LE(cover_phi_j, 0.99 * trials);
  EXPECT_GT(scaled, 0.2 * trials);  // reduced chi2 > 1 in about half the trials
  EXPECT_LT(scaled, 0.8 * trials);
}

TEST(KriegerDougherty, UnitWeightsWhenErrorsMissing) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  auto pts = kd_data(1.0, 2.0, 0.61, kPhis, 0.0);
  for (auto& p : pts) p.eta_r *= 1 + 0.02 * unit(rng);
  const KdFit f = fit_krieger_dougherty(pts, opts(1.0, 2.0, std::nullopt));
  EXPECT_FALSE(f.weighted);
  EXPECT_TRUE(f.covariance_scaled);
  EXPECT_NEAR(f.ci_quantile, student_t_975(f.dof), 1e-12);
  EXPECT_NEAR(f.phi_j.value, 0.61, 0.003);
  EXPECT_GT(f.phi_j.std_error, 0);
}

TEST(KriegerDougherty, RefusesBadInput) {
  auto pts = kd_data(1, 2, 0.61, {0.5, 0.55}, 0.05);
  EXPECT_THROW(fit_krieger_dougherty(pts, {}), InputError);  // 2 points, 3 free
  EXPECT_THROW(fit_krieger_dougherty(std::vector<KdPoint>{}, opts(1.0, 2.0, std::nullopt)), InputError);
  EXPECT_THROW(fit_krieger_dougherty(pts, opts(1.0, 2.0, 0.6)), InputError);
  try {
    fit_krieger_dougherty(pts, opts(1.0, std::nullopt, 0.55));  // phi = 0.55 >= phi_j: Eq. (51) undefined
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "kd_fit.phi_j");
    EXPECT_NE(e.allowed().find("undefined"), std::string::npos);
  }
  const std::vector<KdPoint> same{{0.5, 20, 1}, {0.5, 21, 1}};
  EXPECT_THROW(fit_krieger_dougherty(same, opts(1.0, std::nullopt, std::nullopt)), InputError);  // one distinct phi, 2 free
  const std::vector<KdPoint> negative{{0.5, -1, 1}, {0.55, 21, 1}};
  EXPECT_THROW(fit_krieger_dougherty(negative, opts(1.0, 2.0, std::nullopt)), InputError);
  EXPECT_THROW(fit_krieger_dougherty(pts, opts(-1.0, 2.0, std::nullopt)), InputError);
  EXPECT_THROW(kd_exponent_eq57(30, 1, 0.66, 0.66), InputError);
}

TEST(KriegerDougherty, StudentT) {
  EXPECT_NEAR(student_t_975(1), 12.7062, 1e-4);
  EXPECT_NEAR(student_t_975(10), 2.2281, 1e-4);
  EXPECT_NEAR(student_t_975(30), 2.0423, 1e-4);
  EXPECT_NEAR(student_t_975(40), 2.0211, 1e-4);
  EXPECT_NEAR(student_t_975(120), 1.9799, 1e-4);
  EXPECT_NEAR(student_t_975(100000), 1.95998, 1e-4);
}

// --- the apparent-particle model (Table I: a = sqrt(5 x 7) um, delta = sqrt(5 x 7) nm) --------

const double kA = std::sqrt(5e-6 * 7e-6);
const double kDelta = std::sqrt(5e-9 * 7e-9);

TEST(ApparentParticles, SeparationEq55And62) {
  const double lD = 0.05 * kA;
  EXPECT_NEAR(equilibrium_separation(0.1, lD, kDelta), kDelta + lD * std::log(10.0), 1e-18);
  EXPECT_DOUBLE_EQ(equilibrium_separation(1.0, lD, kDelta), kDelta);  // x = 1: H = delta
  EXPECT_LT(equilibrium_separation(3.0, lD, kDelta), kDelta);
  // Sec. VI.C: raising the Debye length 100 times raises the shell thickness (H - delta) 100 times;
  // lowering gamma-dot 100 times from x = 0.01 merely doubles it.
  const double shell = equilibrium_separation(0.01, lD, kDelta) - kDelta;
  EXPECT_NEAR((equilibrium_separation(0.01, 100 * lD, kDelta) - kDelta) / shell, 100.0, 1e-9);
  EXPECT_NEAR((equilibrium_separation(1e-4, lD, kDelta) - kDelta) / shell, 2.0, 1e-9);
  // Eq. (62) with alpha, and alpha back from a "measured" h-bar
  const double H = equilibrium_separation(0.2, lD, kDelta, 0.75);
  EXPECT_NEAR(H, kDelta + 0.75 * lD * std::log(5.0), 1e-18);
  EXPECT_NEAR(separation_alpha(H, 0.2, lD, kDelta), 0.75, 1e-12);
  EXPECT_THROW(separation_alpha(H, 1.0, lD, kDelta), InputError);
  EXPECT_THROW(separation_alpha(H, 1.0 - 1e-16, lD, kDelta), InputError);  // 1 to round-off
  EXPECT_THROW(separation_alpha(H, 2.0, lD, kDelta), InputError);
  EXPECT_THROW(equilibrium_separation(0.0, lD, kDelta), InputError);
}

TEST(ApparentParticles, RegimeWiseJammingFraction) {
  const JammingRegimes r;  // 0.66 below x = 0.3, 0.61 above x = 10
  EXPECT_EQ(rate_regime(0.1, r), RateRegime::Frictionless);
  EXPECT_EQ(rate_regime(1.0, r), RateRegime::Transitional);
  EXPECT_EQ(rate_regime(20, r), RateRegime::Frictional);
  EXPECT_DOUBLE_EQ(regime_jamming_fraction(0.01, r), 0.66);
  EXPECT_DOUBLE_EQ(regime_jamming_fraction(0.3, r), 0.66);
  EXPECT_DOUBLE_EQ(regime_jamming_fraction(100, r), 0.61);
  EXPECT_NEAR(regime_jamming_fraction(10, r), 0.61, 1e-15);
  EXPECT_NEAR(regime_jamming_fraction(std::sqrt(3.0), r), 0.635, 1e-12);  // log-midpoint of 0.3 and 10
  EXPECT_GT(regime_jamming_fraction(1.0, r), regime_jamming_fraction(2.0, r));
  EXPECT_THROW(validate(JammingRegimes{0.66, 0.61, 1.0, 0.5}), InputError);
}

TEST(ApparentParticles, JammingFractionEq56AndLambdaEq57) {
  EXPECT_NEAR(apparent_jamming_fraction(0.66, 0.2 * kA, kA), 0.66 / 1.331, 1e-12);  // (1 + 0.1)^-3
  EXPECT_DOUBLE_EQ(apparent_jamming_fraction(0.61, 0.0, kA), 0.61);
  // eta_r = 36 at phi = 0.55, phi_j* = 0.66: (1 - 5/6)^-lambda = 36 -> lambda = 2
  const Eq57Lambda l = kd_exponent_eq57(36.0, 3.6, 0.55, 0.66, 1.0);
  EXPECT_NEAR(l.lambda, 2.0, 1e-12);
  EXPECT_NEAR(l.lambda_error, 0.1 / std::log(6.0), 1e-12);
}

TEST(ApparentParticles, SpringConstantEq66TableI) {
  // Table I, phi = 0.55, gamma-dot = 0.5 m/s / 1 mm, Debye length 0.05 a (Sec. VI.B.4).
  const double eta = 1e-3, gd = 500, phi = 0.55, lD = 0.05 * kA;
  const double Fd = drag_force_scale(eta, kA, gd, phi);
  EXPECT_NEAR(Fd, 6 * M_PI * eta * kA * kA * gd * std::pow(0.45, -3.7), 1e-20);
  EXPECT_NEAR(Fd, 6.33e-9, 0.01e-9);
  // F_d = F0 x (Eqs. 52, 54): with F0 = F_d the rate ratio is 1
  EXPECT_NEAR(gd / repulsive_rate_scale(Fd, eta, kA, phi), 1.0, 1e-12);
  const double kR = apparent_spring_constant(Fd, lD);
  EXPECT_NEAR(kR, Fd / lD, 1e-15);
  // "four orders of magnitude smaller than the spring coefficient k^n" (~435 N/m, DESIGN.md §3)
  EXPECT_GT(std::log10(435.0 / kR), 3.5);
  EXPECT_LT(std::log10(435.0 / kR), 4.5);
}

// --- slurry analyze end to end -----------------------------------------------------------------

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("slurry_test_fits_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << s;
}

void make_run(const fs::path& dir, double phi, double eta, double err, double mu, bool repulsion = false,
              double rate_ratio = 0, double debye = 25e-9, const std::string& drag = "") {
  nlohmann::json s = {{"eta_r", eta},  {"eta_r_err", err},    {"phi", phi},
                      {"shear_rate", 500.0}, {"h_bar", nullptr}, {"eta_r_wall", eta},
                      {"contributions", {{"fluid", 4.67}, {"lubrication", 0.1 * eta}, {"contact", 0.5 * eta},
                                         {"repulsion", 0.4 * eta - 4.67}}},
                      {"rate_ratio", repulsion ? nlohmann::json(rate_ratio) : nlohmann::json(nullptr)}};
  write(dir / "summary.json", s.dump(2));
  std::ostringstream c;
  c.precision(17);
  c << "[particles]\nvolume_fraction = " << phi << "\nradii = [\"5 um\", 7e-6]\nasperities = [2.5e-9, 3.5e-9]\n"
    << "friction = " << mu << "\n[fluid]\nviscosity = \"1e-3 Pa s\"\nmodel = \"prescribed\"\n"
    << (drag.empty() ? std::string() : "drag = \"" + drag + "\"\n")
    << "[repulsion]\nenabled = " << (repulsion ? "true" : "false") << "\ndebye_length = " << debye << "\n";
  if (repulsion) c << "rate_ratio = " << rate_ratio << "\n";
  write(dir / "case.toml", c.str());
}

int run_cli(const std::string& args, std::string* out = nullptr) {
  const std::string cmd = std::string(SLURRY_BINARY) + " analyze " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string text;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) text.append(buf, n);
  const int rc = pclose(p);
  if (out) *out = text;
  return WEXITSTATUS(rc);
}

TEST(AnalyzeCommand, FitsPhiSweepsAndRateSweeps) {
  TempDir t;
  for (double phi : {0.45, 0.50, 0.55, 0.58}) {
    make_run(t.path / "sweep" / ("mu0_" + std::to_string(phi)), phi, krieger_dougherty(phi, 1, 2, 0.66), 0.5, 0);
    make_run(t.path / "sweep" / ("mu1_" + std::to_string(phi)), phi, krieger_dougherty(phi, 1, 2, 0.61), 0.5, 1);
  }
  for (double x : {0.01, 0.1, 1.0, 30.0})
    make_run(t.path / "rate" / std::to_string(x), 0.55, 50.0, 2.0, 1, true, x, 0.05 * kA);
  std::string out;
  const fs::path report = t.path / "report.json";
  ASSERT_EQ(run_cli((t.path / "sweep").string() + " " + (t.path / "rate").string() + " --json --out " +
                        report.string(),
                    &out),
            0)
      << out;
  const auto j = nlohmann::json::parse(std::ifstream(report));
  EXPECT_EQ(j["schema"], "slurry-analyze/1");
  ASSERT_EQ(j["kd_fits"].size(), 2u);
  EXPECT_NEAR(j["kd_fits"][0]["phi_j"]["value"].get<double>(), 0.66, 1e-6);
  EXPECT_NEAR(j["kd_fits"][1]["phi_j"]["value"].get<double>(), 0.61, 1e-6);
  ASSERT_EQ(j["rate_sweeps"].size(), 1u);
  ASSERT_EQ(j["rate_sweeps"][0]["runs"].size(), 4u);
  const auto& r00 = j["runs"][j["rate_sweeps"][0]["runs"][0].get<int>()];  // x = 0.01: phi_j* < phi
  EXPECT_TRUE(r00["lambda"].is_null());
  EXPECT_LT(r00["phi_j_star"].get<double>(), 0.55);
  EXPECT_NE(r00["notes"].dump().find("undefined"), std::string::npos);
  const auto& r0 = j["runs"][j["rate_sweeps"][0]["runs"][1].get<int>()];  // x = 0.1
  EXPECT_NEAR(r0["rate_ratio"].get<double>(), 0.1, 1e-12);
  EXPECT_EQ(r0["regime"], "frictionless");
  EXPECT_EQ(r0["H_source"], "eq55");
  EXPECT_NEAR(r0["H"].get<double>(), kDelta + 0.05 * kA * std::log(10.0), 1e-18);
  EXPECT_NEAR(r0["phi_j"].get<double>(), 0.66, 1e-6);  // from the mu = 0 fit
  EXPECT_NE(r0["phi_j_source"].get<std::string>().find("fit"), std::string::npos);
  const double pjs = 0.66 * std::pow(1 + r0["H"].get<double>() / (2 * kA), -3);
  EXPECT_NEAR(r0["phi_j_star"].get<double>(), pjs, 1e-6);
  EXPECT_NEAR(r0["lambda"].get<double>(), std::log(50.0) / -std::log(1 - 0.55 / pjs), 1e-3);
  EXPECT_TRUE(r0["alpha"].is_null());
  EXPECT_NE(r0["notes"].dump().find("not measured"), std::string::npos);
  EXPECT_NEAR(r0["gamma_dot_star"].get<double>(), 500.0 / 0.1, 1e-6);
  EXPECT_NEAR(r0["k_R"].get<double>(), drag_force_scale(1e-3, kA, 500, 0.55) / (0.05 * kA), 1e-9);
  const auto& r3 = j["runs"][j["rate_sweeps"][0]["runs"][3].get<int>()];  // x = 30: frictional, H = delta
  EXPECT_EQ(r3["regime"], "frictional");
  EXPECT_NEAR(r3["H"].get<double>(), kDelta, 1e-18);
  EXPECT_NEAR(r3["phi_j"].get<double>(), 0.61, 1e-6);
  // the table mentions the fits
  ASSERT_EQ(run_cli((t.path / "sweep").string(), &out), 0) << out;
  EXPECT_NE(out.find("phi_j = 0.66"), std::string::npos) << out;
  ASSERT_EQ(run_cli((t.path / "sweep").string() + " --free-lambda", &out), 0) << out;
  EXPECT_NE(out.find("lambda = 2 +-"), std::string::npos) << out;
}

// Runs with Stokes drag (fluid.drag = "stokes") are another group than Di Felice's, never one fit.
TEST(AnalyzeCommand, DragLawSeparatesGroups) {
  TempDir t;
  for (double phi : {0.45, 0.50, 0.55, 0.58}) {
    make_run(t.path / ("df_" + std::to_string(phi)), phi, krieger_dougherty(phi, 1, 2, 0.61), 0.5, 1);
    make_run(t.path / ("st_" + std::to_string(phi)), phi, krieger_dougherty(phi, 1, 2, 0.64), 0.5, 1, false, 0,
             25e-9, "stokes");
  }
  const fs::path report = t.path / "report.json";
  std::string out;
  ASSERT_EQ(run_cli(t.path.string() + " --json --out " + report.string(), &out), 0) << out;
  const auto j = nlohmann::json::parse(std::ifstream(report));
  ASSERT_EQ(j["kd_fits"].size(), 2u) << j.dump(1);
  std::vector<double> phi_j;
  for (const auto& f : j["kd_fits"]) phi_j.push_back(f["phi_j"]["value"].get<double>());
  std::sort(phi_j.begin(), phi_j.end());
  EXPECT_NEAR(phi_j[0], 0.61, 1e-6);
  EXPECT_NEAR(phi_j[1], 0.64, 1e-6);
  EXPECT_NE(j.dump().find("prescribed (stokes drag)"), std::string::npos);
}

TEST(AnalyzeCommand, ClearErrorsNamingTheFile) {
  TempDir t;
  std::string out;
  EXPECT_EQ(run_cli((t.path / "nothing").string(), &out), 2);
  EXPECT_NE(out.find("summary.json"), std::string::npos) << out;
  make_run(t.path / "bad", 0.5, 20, 1, 1);
  write(t.path / "bad" / "summary.json", "{ \"eta_r\": 3, ");
  EXPECT_EQ(run_cli((t.path / "bad").string(), &out), 2);
  EXPECT_NE(out.find((t.path / "bad" / "summary.json").string()), std::string::npos) << out;
  EXPECT_NE(out.find("corrupt"), std::string::npos) << out;
  make_run(t.path / "nocase", 0.5, 20, 1, 1);
  fs::remove(t.path / "nocase" / "case.toml");
  EXPECT_EQ(run_cli((t.path / "nocase").string(), &out), 2);
  EXPECT_NE(out.find("case.toml"), std::string::npos) << out;
  make_run(t.path / "noeta", 0.5, 20, 1, 1);
  write(t.path / "noeta" / "summary.json", R"({"phi": 0.5, "shear_rate": 1, "eta_r": null})");
  EXPECT_EQ(run_cli((t.path / "noeta").string(), &out), 2);
  EXPECT_NE(out.find("eta_r"), std::string::npos) << out;
}

}  // namespace
}  // namespace slurry
