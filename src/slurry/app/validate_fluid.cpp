// Validation cases of the fluid solver alone (`slurry validate couette poiseuille porous_medium`):
// steady flows between the walls with analytical answers. Each variant writes its profile
// (profile.csv, header z,u_x, SI), the parameters it ran with (case.toml) and result.json into
// OUT/NAME[/VARIANT]/. See docs/physics_fluid.md for the numbers and how to reproduce them.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "slurry/app/validation.hpp"
#include "slurry/coupling/frozen_bed.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/fluid/reference_solutions.hpp"
#include "slurry/io/atomic_file.hpp"

namespace slurry {

namespace {

namespace fs = std::filesystem;

constexpr double kEta = 1e-3;          // eta_e, Table I
constexpr double kRho = 1e3;           // rho_e, Table I
constexpr double kD = 2.5, kF = 7.6;   // Eq. (42)
const double kBedRadius = std::sqrt(5e-6 * 7e-6);  // a = sqrt(a1 a2), Sec. IV: the bed's radius

// Solutions within a few solver tolerances: the velocity error of a converged linear solve is
// bounded by (condition number ~ nz^2 ~ 1e3) x (relative residual 1e-12).
constexpr double kSolverTolerance = 1e-12;
constexpr double kExactTolerance = 1e3 * kSolverTolerance;

std::string profile_csv(const FluidZProfile& p) {
  std::string s = "z,u_x\n";
  for (std::size_t k = 0; k < p.z.size(); ++k) s += fmt::format("{:.12g},{:.12g}\n", p.z[k], p.u_x[k]);
  return s;
}

std::string case_toml(const std::string& title, const FluidParams& p, double phi, double dt,
                      const std::string& extra) {
  return fmt::format(
      "# slurry validate: {}\n# Fluid solver alone (no particles); the solid phase enters as prescribed fields.\n"
      "[domain]\nsize = [{:.10g}, {:.10g}, {:.10g}]\ncells = [{}, {}, {}]\nwall_velocity = {:.10g}\n\n"
      "[fluid]\nmodel = \"resolved\"\nviscosity = {:.10g}\ndensity = {:.10g}\ntime_step = {:.10g}\n"
      "gravity = [{:.10g}, {:.10g}, {:.10g}]\nbg_D = {:.10g}\nbg_F = {:.10g}\n\n"
      "[particles]\nvolume_fraction = {:.10g}\n{}",
      title, p.box_size.x, p.box_size.y, p.box_size.z, p.cells[0], p.cells[1], p.cells[2], p.top_wall_velocity.x,
      p.viscosity, p.density, dt, p.gravity.x, p.gravity.y, p.gravity.z, p.bg_D, p.bg_F, phi, extra);
}

void write_variant(const fs::path& dir, const std::string& toml, const FluidZProfile& prof) {
  fs::create_directories(dir);
  write_file_atomically(dir / "case.toml", toml);
  write_file_atomically(dir / "profile.csv", profile_csv(prof));
}

// Steps until the x-y averaged u_x profile changes by less than 1e-14 u_scale per step.
int run_to_steady_state(FluidSolver& s, double dt, double u_scale, int max_steps = 200) {
  std::vector<double> last = s.z_profile().u_x;
  for (int n = 1; n <= max_steps; ++n) {
    s.step(dt);
    const std::vector<double> now = s.z_profile().u_x;
    double change = 0;
    for (std::size_t k = 0; k < now.size(); ++k) change = std::max(change, std::abs(now[k] - last[k]));
    if (n >= 2 && change <= 1e-14 * u_scale) return n;
    last = now;
  }
  return max_steps;
}

double max_profile_error(const FluidZProfile& p, auto&& exact) {
  double e = 0;
  for (std::size_t k = 0; k < p.z.size(); ++k) e = std::max(e, std::abs(p.u_x[k] - exact(p.z[k])));
  return e;
}

double observed_order(double e_coarse, double e_fine, double h_coarse, double h_fine) {
  return std::log(e_coarse / e_fine) / std::log(h_coarse / h_fine);
}

FluidParams base_params(std::array<int, 3> cells, Vec3 size, double wall_velocity) {
  FluidParams p;
  p.box_size = size;
  p.cells = cells;
  p.viscosity = kEta;
  p.density = kRho;
  p.top_wall_velocity = {wall_velocity, 0, 0};
  p.bg_D = kD;
  p.bg_F = kF;
  p.momentum_tolerance = kSolverTolerance;
  p.pressure_tolerance = kSolverTolerance;
  return p;
}

ValidationResult finish(const fs::path& dir, ValidationResult r) {
  fs::create_directories(dir);
  write_result_json(dir, r);
  return r;
}

// ---------------------------------------------------------------------------------------------
// couette: plane Couette flow on the paper's grid (Table I: 0.23 x 0.23 x 1 mm, 7 x 7 x 33,
// U_wall = 0.5 m/s). phi = 0.3 uses a solid phase that moves with the linear profile (ideal
// simple shear) and Di Felice's drag: the drag then vanishes and the profile must stay linear
// with the wall shear stress eta_BG U/Lz (Eq. 40, 42).
struct CouetteRun {
  FluidZProfile profile;
  double error = 0;         // max |u - U z/Lz| / U at the cell centres
  double stress_error = 0;  // |tau_xz(top) / (eta_BG U/Lz) - 1|
  int steps = 0;
  FluidParams params;
};

CouetteRun run_couette(double phi, std::array<int, 3> cells) {
  const double U = 0.5, Lz = 1e-3;
  CouetteRun out;
  out.params = base_params(cells, {0.23e-3, 0.23e-3, Lz}, U);
  FluidSolver s(out.params);
  const FluidGrid& g = s.grid();
  const std::size_t n = g.owned_cells();
  const double drag = phi > 0 ? di_felice_low_re_drag_per_volume(phi, kBedRadius, kEta) : 0.0;
  std::vector<double> eps(n, 1.0 - phi), beta(n, drag);
  std::vector<Vec3> up(n);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) up[g.packed_index(i, j, k)] = {couette_velocity(g.cell_centre(2, k), Lz, U), 0, 0};
  s.set_phase_fields(eps, beta, up);
  out.steps = run_to_steady_state(s, 10.0, U);  // implicit: dt far above the 1 s diffusion time
  out.profile = s.z_profile();
  out.error = max_profile_error(out.profile, [&](double z) { return couette_velocity(z, Lz, U); }) / U;
  const double tau_expected = batchelor_green_viscosity(phi, kEta, kD, kF) * U / Lz;
  out.stress_error = std::abs(s.wall_shear_stress(0, true) / tau_expected - 1.0);
  return out;
}

std::vector<ValidationResult> couette_case(const fs::path& out) {
  std::vector<ValidationResult> results;
  CouetteRun main_run;
  for (double phi : {0.0, 0.3}) {
    const std::string variant = phi > 0 ? "phi0.3" : "phi0";
    const CouetteRun r = run_couette(phi, {7, 7, 33});
    if (phi > 0) main_run = r;
    const fs::path dir = out / variant;
    write_variant(dir, case_toml("couette/" + variant, r.params, phi, 10.0,
                                 phi > 0 ? "radii = [5.916079783e-06]  # a = sqrt(a1 a2)\n"
                                           "# solid velocity = U z / Lz (moves with the fluid), drag: Di Felice low-Re\n"
                                         : ""),
                  r.profile);
    ValidationResult res;
    res.name = "couette/" + variant;
    res.metric = "max |u_x - U z/Lz| / U_wall at cell centres (upper bound)";
    res.value = r.error;
    res.expected = 0;
    res.tolerance = kExactTolerance;
    res.passed = r.error <= kExactTolerance && r.stress_error <= kExactTolerance;
    res.detail = fmt::format("7x7x33, {} steps of 10 s; wall shear stress / (eta_BG U/Lz) - 1 = {:.2e}", r.steps,
                             r.stress_error);
    results.push_back(finish(dir, res));
  }
  {
    const CouetteRun single = run_couette(0.3, {1, 1, 33});
    double diff = 0;
    for (std::size_t k = 0; k < single.profile.z.size(); ++k)
      diff = std::max(diff, std::abs(single.profile.u_x[k] - main_run.profile.u_x[k]));
    diff /= 0.5;
    const fs::path dir = out / "grid_1x1_vs_7x7";
    write_variant(dir, case_toml("couette/grid_1x1_vs_7x7 (the 1x1x33 run)", single.params, 0.3, 10.0, ""),
                  single.profile);
    ValidationResult res;
    res.name = "couette/grid_1x1_vs_7x7";
    res.metric = "max |u_x(1x1x33) - u_x(7x7x33)| / U_wall (upper bound)";
    res.value = diff;
    res.expected = 0;
    res.tolerance = kExactTolerance;
    res.passed = diff <= kExactTolerance;
    res.detail = fmt::format("phi = 0.3; 1x1x33 error vs exact {:.2e}", single.error);
    results.push_back(finish(dir, res));
  }
  write_file_atomically(out / "profile.csv", profile_csv(main_run.profile));
  return results;
}

// ---------------------------------------------------------------------------------------------
// poiseuille: eps = 1, fixed walls, body force rho g_x; u_max = 0.5 m/s. Error vs the parabola
// on nz = 16, 32, 64 (7 x 7 in x, y); the observed order of the finest pair must be >= 1.8.
std::vector<ValidationResult> poiseuille_case(const fs::path& out) {
  const double Lz = 1e-3, u_max = 0.5;
  const double force = 8.0 * kEta * u_max / (Lz * Lz);  // rho g_x (N/m^3)
  std::vector<double> h, err;
  std::string detail;
  FluidZProfile finest;
  for (int nz : {16, 32, 64}) {
    FluidParams p = base_params({7, 7, nz}, {0.23e-3, 0.23e-3, Lz}, 0.0);
    p.gravity = {force / kRho, 0, 0};
    FluidSolver s(p);
    const int steps = run_to_steady_state(s, 10.0, u_max);
    const FluidZProfile prof = s.z_profile();
    const double e = max_profile_error(prof, [&](double z) { return poiseuille_velocity(z, Lz, force, kEta); }) / u_max;
    h.push_back(Lz / nz);
    err.push_back(e);
    detail += fmt::format("nz={}: err={:.3e} ({} steps){}", nz, e, steps, nz == 64 ? "" : "; ");
    write_variant(out / fmt::format("nz{}", nz), case_toml(fmt::format("poiseuille/nz{}", nz), p, 0.0, 10.0, ""), prof);
    finest = prof;
  }
  const double order_coarse = observed_order(err[0], err[1], h[0], h[1]);
  const double order = observed_order(err[1], err[2], h[1], h[2]);
  detail += fmt::format("; orders {:.3f}, {:.3f}", order_coarse, order);
  write_file_atomically(out / "profile.csv", profile_csv(finest));
  ValidationResult res;
  res.name = "poiseuille";
  res.metric = "observed order of max |u_x - u_exact| / u_max, nz 32 -> 64 (lower bound: >= expected - tolerance)";
  res.value = order;
  res.expected = 2.0;
  res.tolerance = 0.2;
  res.passed = std::isfinite(order) && order >= res.expected - res.tolerance;
  res.detail = detail;
  return {finish(out, res)};
}

// ---------------------------------------------------------------------------------------------
// porous_medium: shear flow through a motionless bed, Sec. VI.A.2, Eqs. (59)-(60), Fig. 3.
// Lz = 1 mm (Table I), 10 um cells as in the paper, then refined; a = sqrt(5 x 7) um;
// n beta = Di Felice in its low-Re limit, so xi = sqrt(eps (eta_BG - phi eta_e) / n beta),
// which is Eq. (60) with 9/2 -> 4.32 (Eq. (60) is written for Stokes drag 24/Re).
// U_wall = 0.5 mm/s keeps the particle Reynolds number (Eq. 22) below 0.006.
struct BedRun {
  FluidZProfile profile;
  double node_error = 0;   // max over cell centres |u - u_exact| / U
  double field_error = 0;  // max over z of the interpolated field (velocity_at) |u - u_exact| / U
  double width = 0;        // boundary-layer width: volume flux / U = int u dz / U
  double node_error_eq60 = 0;
  int steps = 0;
  FluidParams params;
};

BedRun run_bed(double phi, double h, double dt, int fixed_steps) {
  const double Lz = 1e-3, U = 5e-4;
  BedRun out;
  const int nz = static_cast<int>(std::lround(Lz / h));
  out.params = base_params({1, 1, nz}, {h, h, Lz}, U);
  FluidSolver s(out.params);
  const double drag = di_felice_low_re_drag_per_volume(phi, kBedRadius, kEta);
  s.set_uniform_phase(1.0 - phi, drag, {0, 0, 0});
  if (fixed_steps > 0) {
    for (int n = 0; n < fixed_steps; ++n) s.step(dt);
    out.steps = fixed_steps;
  } else {
    out.steps = run_to_steady_state(s, dt, U);
  }
  const double xi = brinkman_length(phi, kEta, kD, kF, drag);
  const double xi60 = brinkman_length_eq60(phi, kBedRadius, kEta, kD, kF);
  out.profile = s.z_profile();
  out.node_error = max_profile_error(out.profile, [&](double z) { return brinkman_velocity(z, Lz, U, xi); }) / U;
  out.node_error_eq60 = max_profile_error(out.profile, [&](double z) { return brinkman_velocity(z, Lz, U, xi60); }) / U;
  const double dz = std::min(h, xi) / 10.0;
  const int m = static_cast<int>(std::ceil(Lz / dz));
  for (int i = 0; i <= m; ++i) {
    const double z = Lz * i / m;
    out.field_error = std::max(out.field_error, std::abs(s.velocity_at({0.5 * h, 0.5 * h, z}).x - brinkman_velocity(z, Lz, U, xi)));
  }
  out.field_error = std::max(out.field_error / U, out.node_error);  // the cell centres count too
  double flux = 0;
  for (double u : out.profile.u_x) flux += u * h;
  out.width = flux / U;
  return out;
}

// Full Di Felice beta (Eqs. 20-23) over its low-Re limit at particle Reynolds number re.
double di_felice_finite_re_ratio(double re, double eps) {
  const double chi = 3.7 - 0.65 * std::exp(-0.5 * std::pow(1.5 - std::log10(re), 2));
  const double cd_ratio = std::pow(1.0 + 0.63 * std::sqrt(re) / 4.8, 2);  // (0.63 + 4.8/sqrt Re)^2 / (4.8^2/Re)
  return cd_ratio * std::pow(eps, 3.7 - chi);
}

std::vector<ValidationResult> porous_medium_case(const fs::path& out) {
  const double Lz = 1e-3, U = 5e-4;
  std::vector<ValidationResult> results;
  struct Study { double phi; const char* name; std::vector<double> h; };
  const std::vector<Study> studies = {
      {0.55, "phi0.55", {10e-6, 5e-6, 2.5e-6, 1.25e-6, 0.625e-6, 0.3125e-6, 0.15625e-6}},
      {0.10, "phi0.10", {10e-6, 5e-6, 2.5e-6, 1.25e-6, 0.625e-6, 0.3125e-6}},
  };
  for (const Study& st : studies) {
    const double eps = 1.0 - st.phi;
    const double drag = di_felice_low_re_drag_per_volume(st.phi, kBedRadius, kEta);
    const double xi = brinkman_length(st.phi, kEta, kD, kF, drag);
    const double xi60 = brinkman_length_eq60(st.phi, kBedRadius, kEta, kD, kF);
    const double width_exact = xi * std::tanh(Lz / (2.0 * xi));
    const double re_max = eps * kRho * U * 2.0 * kBedRadius / kEta;  // Eq. (22) at slip U_wall
    const fs::path base = out / st.name;
    std::vector<BedRun> runs;
    for (std::size_t g = 0; g < st.h.size(); ++g) {
      BedRun r = run_bed(st.phi, st.h[g], 1.0, 0);
      const fs::path dir = g == 0 ? base : base / fmt::format("h{:g}um", st.h[g] * 1e6);
      const std::string extra = fmt::format(
          "radii = [5.916079783e-06]  # a = sqrt(a1 a2), the paper's bed\n"
          "# solid velocity 0; n beta = Di Felice low-Re = {:.10g} kg m^-3 s^-1; xi = {:.10g} m (Eq. 60 with 4.32)\n",
          drag, xi);
      write_variant(dir, case_toml(fmt::format("porous_medium/{} h = {:g} um", st.name, st.h[g] * 1e6), r.params,
                                   st.phi, 1.0, extra),
                    r.profile);
      if (g == 0 && st.phi > 0.5) write_file_atomically(out / "profile.csv", profile_csv(r.profile));
      runs.push_back(std::move(r));
    }
    bool monotone = true;
    std::string detail = fmt::format("xi = {:.4g} um (Eq. 60 as printed: {:.4g} um), Re_max = {:.1e} (full Di Felice beta "
                                     "/ low-Re = {:.4f}); ",
                                     xi * 1e6, xi60 * 1e6, re_max, di_felice_finite_re_ratio(re_max, eps));
    for (std::size_t g = 0; g < runs.size(); ++g) {
      if (g > 0 && !(runs[g].field_error < runs[g - 1].field_error)) monotone = false;
      detail += fmt::format("h={:g}um: field {:.2e}, nodes {:.2e}, width {:+.1f}%; ", st.h[g] * 1e6,
                            runs[g].field_error, runs[g].node_error, 100.0 * (runs[g].width / width_exact - 1.0));
    }
    const std::size_t f = runs.size() - 1;
    const double order = observed_order(runs[f - 1].field_error, runs[f].field_error, st.h[f - 1], st.h[f]);
    detail += fmt::format("order {:.2f}; finest grid vs Eq. (60) as printed: nodes {:.2e}", order,
                          runs[f].node_error_eq60);
    ValidationResult res;
    res.name = std::string("porous_medium/") + st.name;
    res.metric = "observed order (finest pair) of max_z |u_x - U sinh(z/xi)/sinh(Lz/xi)| / U_wall, interpolated "
                 "field; passes if the error falls on every refinement and order >= expected - tolerance";
    res.value = order;
    res.expected = 2.0;
    res.tolerance = 0.2;
    res.passed = monotone && std::isfinite(order) && order >= res.expected - res.tolerance;
    res.detail = detail;
    results.push_back(finish(base, res));
  }
  // Real frozen particles (Fig. 3 as the paper ran it): random beds of the 5/7 um mixture, eps by the
  // divided approach on the paper's 10 um cells, Di Felice drag per cell. Compared: the boundary-
  // layer width int u dz / U against Eq. (59) at the bed's phi by the same midpoint quadrature.
  struct BedStudy { const char* name; double phi; FrozenBed bed; };
  const std::vector<BedStudy> beds = {
      {"bed_phi0.55", 0.55, dense_bed({60e-6, 60e-6, 100e-6}, 0.55, 3)},
      {"bed_phi0.10", 0.10, dilute_bed({100e-6, 100e-6, 150e-6}, 0.10, 23)},
  };
  for (const BedStudy& b : beds) {
    const FrozenBedResult r = shear_through_frozen_bed(b.bed, 10e-6);
    const fs::path dir = out / b.name;
    fs::create_directories(dir);
    std::string csv = "z,u_x,u_x_layer_means_1d,u_x_eq59,phi_layer\n";
    for (std::size_t k = 0; k < r.z.size(); ++k)
      csv += fmt::format("{:.10g},{:.10g},{:.10g},{:.10g},{:.6g}\n", r.z[k], r.u_x[k], r.u_x_layers[k], r.u_x_eq59[k],
                         r.phi_layer[k]);
    write_file_atomically(dir / "profile.csv", csv);
    write_file_atomically(dir / "case.toml",
                          fmt::format("# porous_medium/{}: {} frozen particles (5/7 um, equal volumes) in {:g} x {:g} x {:g} um,\n"
                                      "# 10 um cells, eta_e = 1e-3 Pa s, U_wall = {:g} m/s; generated by slurry validate\n",
                                      b.name, b.bed.radius.size(), b.bed.box.x * 1e6, b.bed.box.y * 1e6,
                                      b.bed.box.z * 1e6, r.wall_velocity));
    ValidationResult res;
    res.name = std::string("porous_medium/") + b.name;
    res.metric = "boundary-layer width int u dz / U of the 3-D solution over that of Eq. (59) (midpoint rule, same cells)";
    res.value = r.width_3d / r.width_59;
    res.expected = 1.0;
    res.tolerance = 0.2;
    res.passed = r.converged && std::isfinite(res.value) && std::abs(res.value - 1.0) <= res.tolerance;
    res.detail = fmt::format("{} particles, bed phi {:.4f} (cell sd {:.3f}), xi {:.3g} um; widths: 3-D {:.3g} um, 1-D layer "
                             "means {:.3g} um, Eq. (59) {:.3g} um (exact {:.3g} um); max node error vs Eq. (59) {:.3f} U; "
                             "{} steps{}",
                             b.bed.radius.size(), r.phi_bed, r.phi_cell_sd, r.xi * 1e6, r.width_3d * 1e6,
                             r.width_1d * 1e6, r.width_59 * 1e6, r.width_exact * 1e6, r.node_error_59, r.steps,
                             r.converged ? "" : " (NOT converged)");
    results.push_back(finish(dir, res));
  }
  {
    // The paper's time step: 400 steps of 1e-7 s from rest on the 10 um grid reach the same
    // steady state as the large implicit steps above (relaxation rate n beta/(eps rho) ~ 1e6 /s).
    const BedRun fast = run_bed(0.55, 10e-6, 1e-7, 400);
    const BedRun steady = run_bed(0.55, 10e-6, 1.0, 0);
    double diff = 0;
    for (std::size_t k = 0; k < fast.profile.z.size(); ++k)
      diff = std::max(diff, std::abs(fast.profile.u_x[k] - steady.profile.u_x[k]));
    diff /= U;
    const fs::path dir = out / "phi0.55_dt1e-7";
    write_variant(dir, case_toml("porous_medium/phi0.55_dt1e-7", fast.params, 0.55, 1e-7, ""), fast.profile);
    ValidationResult res;
    res.name = "porous_medium/phi0.55_dt1e-7";
    res.metric = "max |u_x(400 steps of 1e-7 s) - u_x(steady, dt = 1 s)| / U_wall, 10 um cells (upper bound)";
    res.value = diff;
    res.expected = 0;
    res.tolerance = kExactTolerance;
    res.passed = diff <= kExactTolerance;
    res.detail = fmt::format("node error vs Eq. (59) on the paper's grid: {:.2e}", fast.node_error);
    results.push_back(finish(dir, res));
  }
  return results;
}

}  // namespace

std::vector<ValidationCase> fluid_validation_cases() {
  return {
      {"couette", "plane Couette flow at phi = 0 and 0.3 (eta_BG): linear profile; 1x1 vs 7x7 grid", false,
       couette_case},
      {"poiseuille", "body-force Poiseuille flow: second-order convergence on 3 grids", false, poiseuille_case},
      {"porous_medium", "shear through a motionless bed, Eqs. (59)-(60), Fig. 3: phi = 0.55 and 0.10, uniform and real frozen particles", false,
       porous_medium_case},
  };
}

}  // namespace slurry
