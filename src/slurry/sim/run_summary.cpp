#include "slurry/sim/run_summary.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "slurry/rheology/time_average.hpp"

namespace slurry {
namespace {

nlohmann::json value_or_null(const MeanWithError& m) {
  return m.has_error ? nlohmann::json(m.error) : nlohmann::json(nullptr);
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

nlohmann::json run_summary(const Case& c, const CaseScales& scales, const Simulation& sim, const RunAccumulators& acc,
                           long total_steps, int threads, RunResult& r) {
  const double gd = sim.shear_rate(), dt = sim.time_step(), eta = c.fluid.viscosity;
  const double wall_seconds = acc.wall_seconds;
  const MeanWithError tot = block_average(acc.w_total), fl = block_average(acc.w_fluid), co = block_average(acc.w_contact),
                      re = block_average(acc.w_repulsion), lu = block_average(acc.w_lubrication), wa = block_average(acc.w_wall);
  r.eta_r = tot.mean;
  r.eta_r_err = tot.error;
  r.fluid = fl.mean;
  r.contact = co.mean;
  r.repulsion = re.mean;
  r.lubrication = lu.mean;
  r.eta_r_wall = wa.mean;
  r.steps = total_steps;
  r.n_particles = sim.global_particles();
  r.wall_seconds = wall_seconds;
  r.particle_steps_per_second = static_cast<double>(total_steps) * static_cast<double>(r.n_particles) / wall_seconds;

  nlohmann::json j;
  j["name"] = c.run.name;
  j["eta_r"] = r.eta_r;
  j["eta_r_err"] = value_or_null(tot);
  j["contributions"] = {{"fluid", fl.mean}, {"lubrication", lu.mean}, {"contact", co.mean}, {"repulsion", re.mean}};
  j["contributions_err"] = {{"fluid", value_or_null(fl)}, {"lubrication", value_or_null(lu)},
                            {"contact", value_or_null(co)}, {"repulsion", value_or_null(re)}};
  j["eta_r_wall"] = wa.mean;
  j["eta_r_wall_err"] = value_or_null(wa);
  // Momentum balance: the bottom wall carries the same mean shear stress as the top one.
  const MeanWithError wb = block_average(acc.w_wall_bottom);
  j["eta_r_wall_bottom"] = wb.mean;
  j["eta_r_wall_bottom_err"] = value_or_null(wb);
  if (!acc.w_field.empty()) {
    // Eq. (47) averaged over the cells (the paper's eta_r), and the rate-weighted ratio.
    const MeanWithError fm = block_average(acc.w_field), fr = block_average(acc.w_field_ratio);
    j["eta_r_field"] = std::isfinite(fm.mean) ? nlohmann::json(fm.mean) : nlohmann::json(nullptr);
    j["eta_r_field_err"] = std::isfinite(fm.mean) ? value_or_null(fm) : nlohmann::json(nullptr);
    j["eta_r_field_ratio"] = std::isfinite(fr.mean) ? nlohmann::json(fr.mean) : nlohmann::json(nullptr);
    j["eta_r_field_ratio_err"] = std::isfinite(fr.mean) ? value_or_null(fr) : nlohmann::json(nullptr);
    r.eta_r_field = fm.mean;
    r.eta_r_field_err = fm.has_error ? fm.error : 0.0;
  } else {
    j["eta_r_field"] = nullptr;
    j["eta_r_field_err"] = nullptr;
    j["eta_r_field_ratio"] = nullptr;
    j["eta_r_field_ratio_err"] = nullptr;
  }
  r.eta_r_wall_bottom = wb.mean;
  if (sim.resolved()) {
    // Eq. (19) over the run (this segment, for a restarted run): largest |particle drag + fluid
    // drag| of a coupling, and the top wall's mean shear force for scale.
    j["momentum_exchange_residual_max"] = sim.max_exchange_residual();
    j["wall_shear_force"] = wa.mean * eta * gd * c.domain.size.x * c.domain.size.y;
  }
  j["phi"] = c.particles.volume_fraction;
  j["shear_rate"] = gd;
  j["rate_ratio"] = scales.rate_ratio > 0 ? nlohmann::json(scales.rate_ratio) : nlohmann::json(nullptr);
  // Eq. (61): force-weighted mean surface gap of the repulsive pairs over the averaging window.
  j["h_bar"] = acc.hbar_den > 0 ? nlohmann::json(acc.hbar_num / acc.hbar_den) : nlohmann::json(nullptr);
  j["n_particles"] = r.n_particles;
  j["n_per_species"] = scales.n_per_species;
  j["steps"] = total_steps;
  j["time_step"] = dt;
  j["strain"] = sim.strain();
  j["average_from"] = c.run.average_from;
  j["samples_averaged"] = acc.w_total.size();
  j["wall_seconds"] = wall_seconds;
  j["particle_steps_per_second"] = r.particle_steps_per_second;
  j["threads"] = threads;
  j["ranks"] = sim.comm().size();
  j["neighbor_builds"] = sim.neighbor_builds();
  j["fluid_model"] = c.fluid.model;
  j["boundary"] = c.domain.boundary;
  j["notes"] = "relative viscosities are stress / (eta_e * nominal shear rate); shear stress = x-force across "
               "z-planes (sigma_zx of the pair virial); eta_r_wall (eta_r_wall_bottom) = top-(bottom-)wall shear "
               "stress of the particles plus the fluid's part; eta_r_field = the viscosity field of Eq. (47) "
               "averaged over the fluid cells (resolved fluid), eta_r_field_ratio = sum |tau_m:gd_m| / sum "
               "gd_m:gd_m over the cells";

  // Sampling: each sample is the mean over a window of DEM steps (Simulation::sample_window).
  // The lubrication stress alternating from step to step means the explicit step is above the
  // stability limit of the lubricated network (docs/physics.md, Deviations 17): warn.
  const long sample_every = std::max(1L, std::lround(c.output.every / (gd * dt)));
  j["sample_window_steps"] = std::min<long>(sim.sample_window(), sample_every);
  double alt = 0;
  for (double v : acc.w_lubrication_alternation) alt += v;
  if (!acc.w_lubrication_alternation.empty()) alt /= static_cast<double>(acc.w_lubrication_alternation.size());
  r.lubrication_alternation = alt;
  j["lubrication_alternation"] = alt;
  if (alt > 0.05 * std::abs(tot.mean) && alt > 0)
    r.warnings.push_back(fmt::format(
        "the lubrication stress alternates from one DEM step to the next (mean amplitude {:.3g} in eta_r units, "
        "against eta_r = {:.3g}): particles.time_step = {:.3g} s is above the stability limit of the lubricated "
        "particle network. The samples average even windows of steps, which cancel the alternation in the means "
        "(docs/physics.md, Deviations 17), but the trajectory carries this numerical mode: to remove it, halve "
        "particles.time_step (`slurry check` prints the damping number)",
        alt, tot.mean, dt));
  j["warnings"] = r.warnings;

  // Convergence of the window (issue 6): eta_r over its first and second halves, each with its
  // own block error; they should agree within the errors for a converged average.
  const std::size_t half = acc.w_total.size() / 2;
  const MeanWithError h1 = block_average(std::vector<double>(acc.w_total.begin(), acc.w_total.begin() + static_cast<long>(half)));
  const MeanWithError h2 = block_average(std::vector<double>(acc.w_total.begin() + static_cast<long>(half), acc.w_total.end()));
  j["eta_r_first_half"] = half > 0 ? number_or_null(h1.mean) : nlohmann::json(nullptr);
  j["eta_r_first_half_err"] = half > 0 ? value_or_null(h1) : nlohmann::json(nullptr);
  j["eta_r_second_half"] = half > 0 ? number_or_null(h2.mean) : nlohmann::json(nullptr);
  j["eta_r_second_half_err"] = half > 0 ? value_or_null(h2) : nlohmann::json(nullptr);
  return j;
}

}  // namespace slurry
