#include "slurry/analysis/scales.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "slurry/core/error.hpp"
#include "slurry/interactions/contact_parameters.hpp"
#include "slurry/interactions/interaction_model.hpp"
#include "slurry/interactions/repulsion.hpp"
#include "slurry/particles/packing.hpp"
#include "slurry/particles/packing_request.hpp"

namespace slurry {
namespace {

std::string um(double a) { return fmt::format("{:g}um", a * 1e6); }


}  // namespace

double resolve_time_step(const Case& c) {
  if (c.particles.time_step > 0) return c.particles.time_step;
  Case probe = c;
  probe.particles.time_step = 1.0;  // any value: only the critical steps are needed
  return 0.5 * compute_scales(probe).dt_critical_min;
}

CaseScales compute_scales(const Case& c) {
  CaseScales s;
  const InteractionModel m = make_interaction_model(c);
  s.n_per_species = species_counts(packing_request(c));
  for (auto n : s.n_per_species) s.n_particles += n;
  s.shear_rate = c.nominal_shear_rate();

  double pa = 1, pd = 1;
  const int ns = c.n_species();
  for (int i = 0; i < ns; ++i) {
    pa *= c.particles.radii[i];
    pd *= 2 * c.particles.asperities[i];
  }
  s.a = std::pow(pa, 1.0 / ns);
  s.delta = std::pow(pd, 1.0 / ns);

  const double eta = c.fluid.viscosity;
  s.F0 = repulsive_force_at_contact(c);
  if (s.F0 > 0) {
    s.gamma_dot_star = repulsive_rate_scale(s.F0, eta, s.a, c.particles.volume_fraction);
    s.rate_ratio = s.shear_rate / s.gamma_dot_star;
  }

  // Eq. (49) (i)-(iii) with the paper's scalar radius a and the stiffness of an a-a pair.
  const double m_a = c.particles.density * 4.0 / 3.0 * std::numbers::pi * std::pow(s.a, 3);
  const double y_eff = effective_youngs_modulus(c.particles.youngs_modulus, c.particles.poisson_ratio);
  const double k_a = hooke_stiffness(0.5 * s.a, 0.5 * m_a, y_eff, c.particles.characteristic_velocity);
  s.eq49_i = s.a / c.domain.size.z;
  s.eq49_ii = c.particles.density * s.shear_rate * s.a * s.a / eta;
  s.eq49_iii = 6 * std::numbers::pi * eta * s.a * s.shear_rate / k_a;
  s.stokes_number = s.eq49_ii;
  s.stiffness_number = s.eq49_iii;

  // Critical steps per pair (Appendix A) with the pair's effective mass: m* = m_r m_s/(m_r+m_s)
  // for two free particles, m* = m against a wall. The damper c is the lubrication squeeze
  // coefficient at the regularisation gap (the paper's (3/2) pi a^2 eta/delta for equal spheres),
  // plus the contact dashpot (negligible for e = 0.9); walls without lubrication: dashpot only.
  s.dt_critical_min = 1e300;
  auto report = [&](const PairConstants& k, std::string name, std::vector<double> radii, bool wall) {
    PairReport r;
    r.name = std::move(name);
    r.radii = std::move(radii);
    r.wall = wall;
    r.r_eff = k.r_eff;
    r.m_eff = k.m_eff;
    r.contact_gap = k.contact_gap;
    r.k_n = k.k_n;
    r.gamma_n = k.gamma_n;
    r.lubrication_damping = (!wall || c.lubrication.walls) ? k.lub_damping : 0.0;
    r.dt_critical_A19 = critical_time_step_A19(k.m_eff, k.k_n, r.lubrication_damping + k.gamma_n);
    r.dt_critical_A8 = critical_time_step_A8(k.m_eff, k.k_n);
    s.dt_critical_min = std::min(s.dt_critical_min, r.dt_critical_A19);
    s.pairs.push_back(r);
  };
  for (int r = 0; r < ns; ++r)
    for (int q = r; q < ns; ++q)
      report(m.pair[r][q], um(c.particles.radii[r]) + "-" + um(c.particles.radii[q]),
             {c.particles.radii[r], c.particles.radii[q]}, false);
  if (!c.lees_edwards())
    for (int r = 0; r < ns; ++r) report(m.wall[r], um(c.particles.radii[r]) + "-wall", {c.particles.radii[r]}, true);

  s.dt_dem = c.particles.time_step > 0 ? c.particles.time_step : 0.5 * s.dt_critical_min;
  s.dt_ratio = s.dt_dem / s.dt_critical_min;
  for (auto& r : s.pairs) {
    r.damping_number = (r.lubrication_damping + r.gamma_n) * s.dt_dem / r.m_eff;
    if (r.damping_number > s.damping_number_max) {
      s.damping_number_max = r.damping_number;
      s.damping_number_pair = r.name;
    }
  }
  s.coupling_interval = std::max(1, static_cast<int>(std::lround(c.fluid.time_step / s.dt_dem)));
  s.steps = std::ceil(c.run.strain / (s.shear_rate * s.dt_dem));
  s.particle_steps = s.steps * static_cast<double>(s.n_particles);
  return s;
}

std::string damping_number_warning(const CaseScales& s) {
  if (s.damping_number_max <= CaseScales::kDampingNumberLimit) return "";
  return fmt::format(
      "particles.time_step = {:.3g} s: the damping number (c + gamma_n) dt / m* = {:.3g} of the {} pair at the "
      "lubrication inner cut-off is above {:g}; each pair alone is stable, but a particle pressed by several "
      "lubricated neighbours is not: the lubrication stress alternates from step to step, a numerical mode that "
      "the runs' windowed samples average out but do not remove (docs/physics.md, Deviations 17). A time step of "
      "{:.3g} s or less avoids it",
      s.dt_dem, s.damping_number_max, s.damping_number_pair, CaseScales::kDampingNumberLimit,
      s.dt_dem * CaseScales::kDampingNumberLimit / s.damping_number_max);
}

void check_time_step(const Case& c, const CaseScales& s, bool force) {
  if (s.dt_ratio < 1.0) return;
  const PairReport* worst = &s.pairs.front();
  for (const auto& p : s.pairs)
    if (p.dt_critical_A19 < worst->dt_critical_A19) worst = &p;
  const std::string why = fmt::format(
      "above the critical time step {:.3g} s of Eq. (A19) for the {} pair (m* = {:.3g} kg, k_n = {:.3g} N/m, "
      "damping {:.3g} kg/s): velocity Verlet is unstable there; expected a time step below it (ratio {:.3g})",
      worst->dt_critical_A19, worst->name, worst->m_eff, worst->k_n, worst->lubrication_damping + worst->gamma_n,
      s.dt_ratio);
  if (!force) throw InputError("particles.time_step", fmt::format("{:g}", s.dt_dem), why + "; --force runs it anyway");
  std::cerr << "WARNING: particles.time_step = " << s.dt_dem << ": " << why << " (running anyway: --force)\n";
  (void)c;
}

}  // namespace slurry
