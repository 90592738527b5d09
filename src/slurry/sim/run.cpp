#include "slurry/sim/run.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <nlohmann/json.hpp>

#include "slurry/analysis/scales.hpp"
#include "slurry/core/error.hpp"
#include "slurry/io/atomic_file.hpp"
#include "slurry/io/pvd_collection.hpp"
#include "slurry/io/run_outputs.hpp"
#include "slurry/io/vtk_particles.hpp"
#include "slurry/rheology/profiles.hpp"
#include "slurry/rheology/time_average.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {
namespace {

using Clock = std::chrono::steady_clock;

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  if (t >= 3600) return fmt::format("{}h{:02d}m", t / 3600, (t % 3600) / 60);
  if (t >= 60) return fmt::format("{}m{:02d}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

nlohmann::json value_or_null(const MeanWithError& m) {
  return m.has_error ? nlohmann::json(m.error) : nlohmann::json(nullptr);
}

bool finite_sample(const StressSample& s) {
  for (const auto& t : s.sigma)
    for (double v : t.v)
      if (!std::isfinite(v)) return false;
  return std::isfinite(s.wall_top_shear) && std::isfinite(s.kinetic_energy);
}

}  // namespace

RunResult run_case(const Case& c, const RunOptions& opt) {
  const CaseScales scales = compute_scales(c);
  // Threads: as asked; by default all cores, except for small systems where the per-step
  // synchronisation costs more than the work (below ~1000 particles per thread).
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  else omp_set_num_threads(std::max(1, std::min(omp_get_num_procs(), static_cast<int>(scales.n_particles / 1000))));
  check_time_step(c, scales, opt.force);

  // Everything that can refuse the case happens before the output folder exists.
  const Packing packing = Simulation::make_packing(c);
  Simulation sim(c, packing);

  namespace fs = std::filesystem;
  fs::create_directories(opt.out);
  write_file_atomically(opt.out / "case.toml", to_toml(c));

  const double gd = sim.shear_rate(), dt = sim.time_step(), eta = c.fluid.viscosity;
  const long total_steps = static_cast<long>(std::ceil(c.run.strain / (gd * dt) - 1e-9));
  const long sample_every = std::max(1L, std::lround(c.output.every / (gd * dt)));
  const int bins = sim.profile_bins();
  SolidProfile profile(bins, c.domain.size.z, c.domain.size.x * c.domain.size.y);

  std::vector<double> w_total, w_fluid, w_contact, w_repulsion, w_lubrication, w_wall;
  std::string timeseries = timeseries_header();
  const auto t0 = Clock::now();
  auto last_report = t0;
  const double norm = 1.0 / (eta * gd);
  const int threads = omp_get_max_threads();

  // ParaView frames: particles every output.vtk_every strain (and at the start and the end).
  std::optional<PvdCollection> vtk;
  long vtk_every = 0;
  auto write_vtk = [&] {
    const std::string name = fmt::format("particles_{:06d}.vtu", vtk->frames());
    write_particles_vtu(opt.out / "vtk" / name, sim.particles(), sim.box(), sim.time(), sim.contact_counts());
    vtk->add_frame(sim.time(), name);
  };
  if (c.output.vtk) {
    fs::create_directories(opt.out / "vtk");
    vtk.emplace(opt.out / "vtk" / "particles.pvd");
    vtk_every = std::max(1L, std::lround(c.output.vtk_every / (gd * dt)));
    write_vtk();
  }

  if (opt.progress)
    std::cerr << fmt::format("slurry: {} particles, {} steps of {:.3g} s ({:.4g} strain), {} thread(s)\n",
                             sim.particles().size(), total_steps, dt, c.run.strain, threads);

  long samples_written = 0;
  // Separation statistics over the averaging window (Eq. 61 and the histogram of Fig. 6a).
  double hbar_num = 0, hbar_den = 0, separation_range = 0;
  std::vector<double> sep_count, sep_force;
  try {
  for (long s = 1; s <= total_steps; ++s) {
    if (s % sample_every == 0 || s == total_steps) {
      const StressSample smp = sim.step_sampled();
      if (!finite_sample(smp))
        throw RuntimeFailure(fmt::format("the stress became non-finite at strain {:.4g} (step {}): the run is "
                                         "unstable; check particles.time_step with `slurry check`",
                                         smp.strain, s));
      ViscositySample v;
      v.strain = smp.strain;
      v.fluid = smp.fluid_shear_stress * norm;
      v.contact = smp.shear(kContact) * norm;
      v.repulsion = smp.shear(kRepulsion) * norm;
      v.lubrication = smp.shear(kLubrication) * norm;
      // Top-wall stress: particles' contact/lubrication on the wall plus the fluid's own stress
      // there (resolved), or the imposed eta_BG gamma-dot (prescribed).
      v.wall = (smp.wall_top_shear + (sim.resolved() ? smp.fluid_wall_top_shear : smp.fluid_shear_stress)) * norm;
      timeseries += timeseries_row(smp, v);
      // Rewritten every 100 samples, so an interrupted or failed run keeps its history.
      if (++samples_written % 100 == 0) write_file_atomically(opt.out / "timeseries.csv", timeseries);
      if (smp.strain >= c.run.average_from) {
        w_total.push_back(v.total());
        w_fluid.push_back(v.fluid);
        w_contact.push_back(v.contact);
        w_repulsion.push_back(v.repulsion);
        w_lubrication.push_back(v.lubrication);
        w_wall.push_back(v.wall);
        profile.add_sample(sim.particles());
        profile.add_stress(smp.bin_shear);
        hbar_num += smp.hbar_num;
        hbar_den += smp.hbar_den;
        separation_range = smp.separation_range;
        sep_count.resize(smp.separation_count.size(), 0.0);
        sep_force.resize(smp.separation_force.size(), 0.0);
        for (std::size_t k = 0; k < sep_count.size(); ++k) {
          sep_count[k] += smp.separation_count[k];
          sep_force[k] += smp.separation_force[k];
        }
      }
    } else {
      sim.step();
    }
    // every vtk_every steps, and the last step unless a frame was written shortly before it
    if (vtk && (s % vtk_every == 0 || (s == total_steps && s % vtk_every > vtk_every / 2))) write_vtk();
    const auto now = Clock::now();
    if (opt.progress && std::chrono::duration<double>(now - last_report).count() > 2.0) {
      last_report = now;
      const double el = std::chrono::duration<double>(now - t0).count();
      const double rate = static_cast<double>(s) / el;
      std::cerr << fmt::format("  strain {:.3f}/{:.3g}  {:.3g} steps/s  {:.3g} particle-steps/s  left {}\n",
                               sim.strain(), c.run.strain, rate, rate * static_cast<double>(sim.particles().size()),
                               hms(static_cast<double>(total_steps - s) / rate));
    }
  }
  } catch (const std::exception&) {
    write_file_atomically(opt.out / "timeseries.csv", timeseries);  // what there is, for diagnosis
    throw;
  }
  const double wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  const MeanWithError tot = block_average(w_total), fl = block_average(w_fluid), co = block_average(w_contact),
                      re = block_average(w_repulsion), lu = block_average(w_lubrication), wa = block_average(w_wall);
  RunResult r;
  r.eta_r = tot.mean;
  r.eta_r_err = tot.error;
  r.fluid = fl.mean;
  r.contact = co.mean;
  r.repulsion = re.mean;
  r.lubrication = lu.mean;
  r.eta_r_wall = wa.mean;
  r.steps = total_steps;
  r.n_particles = sim.particles().size();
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
  j["phi"] = c.particles.volume_fraction;
  j["shear_rate"] = gd;
  j["rate_ratio"] = scales.rate_ratio > 0 ? nlohmann::json(scales.rate_ratio) : nlohmann::json(nullptr);
  // Eq. (61): force-weighted mean surface gap of the repulsive pairs over the averaging window.
  j["h_bar"] = hbar_den > 0 ? nlohmann::json(hbar_num / hbar_den) : nlohmann::json(nullptr);
  j["n_particles"] = r.n_particles;
  j["n_per_species"] = scales.n_per_species;
  j["steps"] = total_steps;
  j["time_step"] = dt;
  j["strain"] = sim.strain();
  j["average_from"] = c.run.average_from;
  j["samples_averaged"] = w_total.size();
  j["wall_seconds"] = wall_seconds;
  j["particle_steps_per_second"] = r.particle_steps_per_second;
  j["threads"] = threads;
  j["ranks"] = 1;
  j["neighbor_builds"] = sim.neighbor_builds();
  j["fluid_model"] = c.fluid.model;
  j["boundary"] = c.domain.boundary;
  j["notes"] = "relative viscosities are stress / (eta_e * nominal shear rate); shear stress = x-force across "
               "z-planes (sigma_zx of the pair virial); eta_r_wall = top-wall shear stress plus the fluid's "
               "eta_BG part";

  // Fluid columns of profiles.csv: the fluid at the end of the run (resolved; the grid's
  // layers when the bins are the grid's z-cells) or the imposed flow.
  std::vector<double> fluid_ux(bins), fluid_tau(bins, sim.bg_relative_viscosity() * eta * gd);
  for (int b = 0; b < bins; ++b) fluid_ux[b] = sim.fluid_velocity_x(profile.z_center(b));
  if (sim.resolved()) {
    const std::vector<double> tau = sim.fluid_shear_stress_profile();
    for (int b = 0; b < bins; ++b)
      fluid_tau[b] = tau[std::min(tau.size() - 1, static_cast<std::size_t>(b) * tau.size() / static_cast<std::size_t>(bins))];
  }
  write_file_atomically(opt.out / "timeseries.csv", timeseries);
  if (c.output.profiles) write_file_atomically(opt.out / "profiles.csv", profiles_csv(profile, fluid_ux, c.domain.size.z, fluid_tau, eta * gd));
  if (!sep_count.empty() && separation_range > 0) {
    // separations.csv: the gaps of the repulsive pairs, h (bin centre, m), the mean number of
    // pairs per sample in the bin, and the mean |f^i| (N) per sample in the bin.
    std::string sep = "h,pairs_per_sample,repulsive_force_per_sample\n";
    const double dh = separation_range / static_cast<double>(sep_count.size());
    const double ns = static_cast<double>(std::max<std::size_t>(1, w_total.size()));
    for (std::size_t k = 0; k < sep_count.size(); ++k)
      sep += fmt::format("{:.6g},{:.6g},{:.6g}\n", (static_cast<double>(k) + 0.5) * dh, sep_count[k] / ns, sep_force[k] / ns);
    write_file_atomically(opt.out / "separations.csv", sep);
  }
  write_file_atomically(opt.out / "summary.json", j.dump(2) + "\n");
  return r;
}

}  // namespace slurry
