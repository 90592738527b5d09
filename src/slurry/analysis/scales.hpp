#pragma once
// Derived quantities of a case, without simulating (what `slurry check` prints): particle
// counts, shear rate, per-pair spring/damping (Eqs. 32-34), the Eq. (49) numbers, critical
// time steps (Eqs. A8, A19), the repulsive rate scale (Eq. 52), cost.
#include <string>
#include <vector>

#include "slurry/core/case.hpp"

namespace slurry {

struct PairReport {
  std::string name;            // "5um-5um", "5um-wall", ...
  std::vector<double> radii;   // [a_r, a_s] or [a_r] for a wall
  bool wall = false;
  double r_eff = 0, m_eff = 0, contact_gap = 0;
  double k_n = 0, gamma_n = 0;
  double lubrication_damping = 0;  // c of Eq. (A19): 6 pi eta R*^2 / h_min (see docs/physics.md)
  double dt_critical_A19 = 0, dt_critical_A8 = 0;
  double damping_number = 0;  // (c + gamma_n) dt / m*: the explicit step's damping per step
};

struct CaseScales {
  std::vector<std::size_t> n_per_species;
  std::size_t n_particles = 0;
  double shear_rate = 0;
  double a = 0;               // sqrt(a1 a2): the paper's scalar radius
  double delta = 0;           // sqrt(delta_11 delta_22): the paper's scalar asperity sum
  double F0 = 0, gamma_dot_star = 0, rate_ratio = 0;  // Eq. (52); 0 without repulsion
  double eq49_i = 0, eq49_ii = 0, eq49_iii = 0;       // a/Lz, rho_p gd a^2/eta, 6 pi eta a gd/k_n
  double stokes_number = 0, stiffness_number = 0;     // = eq49_ii, eq49_iii
  double dt_dem = 0, dt_ratio = 0, dt_critical_min = 0;  // dt_ratio = dt / min dt_c(A19): Eq. (49) (iv)
  int coupling_interval = 1;  // DEM steps per fluid step
  // Largest damping number of any pair. A particle pressed by several lubricated neighbours
  // sums their dampers: above about 0.5 the explicit step lets the lubricated network alternate
  // from step to step although each pair alone is stable (docs/physics.md, Deviations 17).
  double damping_number_max = 0;
  std::string damping_number_pair;
  static constexpr double kDampingNumberLimit = 0.5;
  double steps = 0, particle_steps = 0;
  std::vector<PairReport> pairs;
};

CaseScales compute_scales(const Case& c);

// The DEM time step actually used: particles.time_step, or "auto" = 0.5 min dt_c(A19).
double resolve_time_step(const Case& c);

// Refuses (InputError on particles.time_step) a time step at or above the smallest critical
// step of Eq. (A19), unless `force`; then it only warns on stderr.
void check_time_step(const Case& c, const CaseScales& s, bool force);

// The warning for a damping number above CaseScales::kDampingNumberLimit ("" below it); `slurry
// run` and `slurry check` print it, a sweep's validation does not (each run's log has it).
std::string damping_number_warning(const CaseScales& s);

}  // namespace slurry
