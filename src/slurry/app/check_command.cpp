// `slurry check CASE.toml [--json]`: derived quantities, no simulation (DESIGN.md §1).
#include <fmt/format.h>
#include <omp.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "slurry/analysis/scales.hpp"
#include "slurry/app/commands.hpp"
#include "slurry/core/case.hpp"

namespace slurry {
namespace {

// Rough throughput for the cost estimate (particle-steps per second per thread), measured with
// `slurry bench` on the development machine; see docs/performance.md.
constexpr double kThroughputPerThread = 2.0e6;

nlohmann::json to_json(const CaseScales& s, const Case& c) {
  nlohmann::json j;
  j["n_particles"] = s.n_particles;
  j["n_per_species"] = s.n_per_species;
  j["shear_rate"] = s.shear_rate;
  j["a"] = s.a;
  j["delta"] = s.delta;
  auto pairs = nlohmann::json::array();
  for (const auto& p : s.pairs)
    pairs.push_back({{"name", p.name}, {"radii", p.radii}, {"wall", p.wall}, {"r_eff", p.r_eff}, {"m_eff", p.m_eff},
                     {"contact_gap", p.contact_gap}, {"k_n", p.k_n}, {"gamma_n", p.gamma_n},
                     {"lubrication_damping", p.lubrication_damping}, {"dt_critical_A19", p.dt_critical_A19},
                     {"dt_critical_A8", p.dt_critical_A8}});
  j["pairs"] = pairs;
  j["dt_dem"] = s.dt_dem;
  j["dt_ratio"] = s.dt_ratio;
  j["dt_critical_min"] = s.dt_critical_min;
  j["coupling_interval"] = s.coupling_interval;
  j["gamma_dot_star"] = s.gamma_dot_star > 0 ? nlohmann::json(s.gamma_dot_star) : nlohmann::json(nullptr);
  j["rate_ratio"] = s.rate_ratio > 0 ? nlohmann::json(s.rate_ratio) : nlohmann::json(nullptr);
  j["F0"] = s.F0;
  j["eq49"] = {{"i_a_over_Lz", s.eq49_i}, {"ii_inertia", s.eq49_ii}, {"iii_stiffness", s.eq49_iii},
               {"iv_dt_ratio", s.dt_ratio}};
  j["stokes_number"] = s.stokes_number;
  j["stiffness_number"] = s.stiffness_number;
  j["steps"] = s.steps;
  j["particle_steps"] = s.particle_steps;
  j["estimated_seconds"] = s.particle_steps / (kThroughputPerThread * omp_get_max_threads());
  j["fluid_model"] = c.fluid.model;
  return j;
}

void print_text(const CaseScales& s, const Case& c) {
  std::cout << fmt::format("case {}: {} particles (", c.run.name, s.n_particles);
  for (size_t i = 0; i < s.n_per_species.size(); ++i)
    std::cout << fmt::format("{}{} of a = {:g} um", i ? ", " : "", s.n_per_species[i], c.particles.radii[i] * 1e6);
  std::cout << fmt::format("), phi = {:g}\n", c.particles.volume_fraction);
  std::cout << fmt::format("nominal shear rate {:.4g} 1/s; a = sqrt(a1 a2) = {:.4g} um, delta = {:.3g} nm\n",
                           s.shear_rate, s.a * 1e6, s.delta * 1e9);
  std::cout << "pair            k_n (N/m)   gamma_n (kg/s)  m* (kg)     damper c (kg/s)  dt_c A19 (s)  dt_c A8 (s)\n";
  for (const auto& p : s.pairs)
    std::cout << fmt::format("{:<15} {:<11.4g} {:<15.4g} {:<11.4g} {:<16.4g} {:<13.4g} {:.4g}\n", p.name, p.k_n,
                             p.gamma_n, p.m_eff, p.lubrication_damping, p.dt_critical_A19, p.dt_critical_A8);
  std::cout << fmt::format("Eq. (49): (i) a/Lz = {:.3g}  (ii) rho_p gd a^2/eta = {:.3g}  (iii) 6 pi eta a gd/k_n = "
                           "{:.3g}  (iv) dt/dt_c(A19) = {:.3g}\n",
                           s.eq49_i, s.eq49_ii, s.eq49_iii, s.dt_ratio);
  std::cout << fmt::format("DEM time step {:.4g} s; fluid time step {:.4g} s (coupling every {} steps)\n", s.dt_dem,
                           c.fluid.time_step, s.coupling_interval);
  if (s.F0 > 0)
    std::cout << fmt::format("repulsion: F0 = {:.4g} N, Debye length {:.4g} nm, gamma-dot* = {:.4g} 1/s (Eq. 52), "
                             "gamma-dot/gamma-dot* = {:.4g}\n",
                             s.F0, c.repulsion.debye_length * 1e9, s.gamma_dot_star, s.rate_ratio);
  else
    std::cout << "repulsion: off\n";
  const double secs = s.particle_steps / (kThroughputPerThread * omp_get_max_threads());
  std::cout << fmt::format("cost: {:.4g} steps x {} particles = {:.3g} particle-steps; about {:.3g} h on {} thread(s) "
                           "(at an assumed {:.2g} particle-steps/s per thread)\n",
                           s.steps, s.n_particles, s.particle_steps, secs / 3600, omp_get_max_threads(),
                           kThroughputPerThread);
  if (s.dt_ratio >= 1)
    std::cout << "UNSTABLE: the time step is above the critical one; `slurry run` refuses it (--force overrides)\n";
  else if (s.dt_ratio > 0.9)
    std::cout << "warning: the time step is within 10% of the critical one\n";
}

}  // namespace

void add_check_command(CLI::App& app) {
  struct Opts {
    std::string file;
    std::vector<std::string> sets;
    bool json = false, force = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("check", "derived quantities of a case, no simulation");
  cmd->add_option("case", o->file, "case file (TOML); without it, the built-in demo case");
  cmd->add_option("--set", o->sets, "override a key (repeatable)");
  cmd->add_flag("--json", o->json, "print JSON (stable names, DESIGN.md §1)");
  cmd->add_flag("--force", o->force, "exit 0 even when the time step is above the critical one");
  cmd->callback([o] {
    const Case c = o->file.empty() ? apply_overrides(default_case(), o->sets) : load_case(o->file, o->sets);
    const CaseScales s = compute_scales(c);
    if (o->json) std::cout << to_json(s, c).dump(2) << "\n";
    else print_text(s, c);
    check_time_step(c, s, o->force);
  });
}

}  // namespace slurry
