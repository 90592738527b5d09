// `slurry check CASE.toml [--json]`: derived quantities, no simulation (DESIGN.md §1).
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "slurry/analysis/scales.hpp"
#include "slurry/app/commands.hpp"
#include "slurry/core/case.hpp"
#include "slurry/core/cpu_budget.hpp"
#include "slurry/core/parallel.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {
namespace {

// Rough throughput for the cost estimate (particle-steps per second per thread): the resolved
// Table I cell measured on the development machine (session 6: `slurry check
// examples/paper/table1.toml --measure 2000` 5.2e6 on 1 thread, 9.0e6 on 2; docs/performance.md,
// "Rebuilds"), rounded down; `--measure` gives the real number for a case.
constexpr double kThroughputPerThread = 4.0e6;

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
                     {"dt_critical_A8", p.dt_critical_A8}, {"damping_number", p.damping_number}});
  j["pairs"] = pairs;
  j["dt_dem"] = s.dt_dem;
  j["dt_ratio"] = s.dt_ratio;
  j["dt_critical_min"] = s.dt_critical_min;
  j["coupling_interval"] = s.coupling_interval;
  j["damping_number_max"] = s.damping_number_max;
  j["damping_number_limit"] = CaseScales::kDampingNumberLimit;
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
  std::cout << fmt::format("damping number (c + gamma_n) dt/m*: {:.3g} ({} pair; the lubricated network stays smooth "
                           "below about {:g})\n",
                           s.damping_number_max, s.damping_number_pair, CaseScales::kDampingNumberLimit);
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

// Builds the case (packing, fluid) and times `steps` DEM steps after a warm-up of a tenth of
// them (at least one coupling interval): the speed a run of this case will have on this machine.
nlohmann::json measure_throughput(const Case& c, long steps, int threads) {
  const CaseScales s = compute_scales(c);
  // The threads `slurry run` would use (or --threads).
  omp_set_num_threads(threads > 0 ? threads : default_run_threads(s.n_particles, usable_cpus()));
  if (const std::string w = oversubscription_warning(omp_get_max_threads(), usable_cpus()); !w.empty())
    std::cerr << "slurry: WARNING: " << w << "\n";
  const auto t_build = std::chrono::steady_clock::now();
  Simulation sim(c, Simulation::make_packing(c));
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_build).count();
  const long warm = std::max<long>(s.coupling_interval, steps / 10);
  sim.run_steps(warm);
  const auto t0 = std::chrono::steady_clock::now();
  sim.run_steps(steps);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = static_cast<double>(sim.particles().size());
  const double rate = static_cast<double>(steps) * n / secs;
  const double per_strain = n / (sim.shear_rate() * sim.time_step()) / rate;  // s per unit strain
  nlohmann::json j;
  j["measured_steps"] = steps;
  j["warmup_steps"] = warm;
  j["threads"] = omp_get_max_threads();
  j["setup_seconds"] = build_s;
  j["particle_steps_per_second"] = rate;
  j["seconds_per_strain"] = per_strain;
  j["run_hours"] = per_strain * c.run.strain / 3600;
  j["hours_for_50_strains"] = per_strain * 50 / 3600;
  return j;
}

void print_measurement(const nlohmann::json& j, const Case& c) {
  const double per_strain = j["seconds_per_strain"];
  std::cout << fmt::format("measured: {} DEM steps (after {} warm-up) on {} thread(s): {:.3g} particle-steps/s "
                           "(setup {:.3g} s)\n",
                           j["measured_steps"].get<long>(), j["warmup_steps"].get<long>(), j["threads"].get<int>(),
                           j["particle_steps_per_second"].get<double>(), j["setup_seconds"].get<double>());
  std::cout << fmt::format("projected: {:.3g} s per unit strain; this run ({:g} strains) {:.3g} h; 50 strains {:.3g} h\n",
                           per_strain, c.run.strain, per_strain * c.run.strain / 3600, per_strain * 50 / 3600);
}

}  // namespace

void add_check_command(CLI::App& app) {
  struct Opts {
    std::string file;
    std::vector<std::string> sets;
    bool json = false, force = false;
    long measure = 0;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("check", "derived quantities of a case, no simulation");
  cmd->add_option("case", o->file, "case file (TOML); without it, the built-in demo case");
  cmd->add_option("--set", o->sets, "override a key (repeatable)");
  cmd->add_flag("--json", o->json, "print JSON (stable names, DESIGN.md §1)");
  cmd->add_flag("--force", o->force, "exit 0 even when the time step is above the critical one");
  cmd->add_option("--measure", o->measure,
                  "also build the case and time this many DEM steps: the measured particle-steps/s and the "
                  "projected time of the run and of 50 strains")
      ->check(CLI::Range(1L, 100000000L));
  cmd->add_option("--threads", o->threads, "OpenMP threads for --measure (default: as `slurry run`)")->check(CLI::Range(1, 4096));
  cmd->callback([o] {
    const Case c = o->file.empty() ? apply_overrides(default_case(), o->sets) : load_case(o->file, o->sets);
    const CaseScales s = compute_scales(c);
    const auto warn = [&] {
      if (const std::string w = damping_number_warning(s); !w.empty()) std::cerr << "slurry: WARNING: " << w << "\n";
    };
    if (o->json) {
      nlohmann::json j = to_json(s, c);
      check_time_step(c, s, o->force);
      warn();
      if (o->measure > 0) j["measured"] = measure_throughput(c, o->measure, o->threads);
      std::cout << j.dump(2) << "\n";
      return;
    }
    print_text(s, c);
    check_time_step(c, s, o->force);
    warn();
    if (o->measure > 0) print_measurement(measure_throughput(c, o->measure, o->threads), c);
  });
}

}  // namespace slurry
