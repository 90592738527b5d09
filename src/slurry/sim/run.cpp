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
#include "slurry/core/comm.hpp"
#include "slurry/core/cpu_budget.hpp"
#include "slurry/core/error.hpp"
#include "slurry/core/parallel.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/io/atomic_file.hpp"
#include "slurry/io/pvd_collection.hpp"
#include "slurry/io/run_outputs.hpp"
#include "slurry/io/vtk_particles.hpp"
#include "slurry/neighbors/particle_halo.hpp"
#include "slurry/rheology/profiles.hpp"
#include "slurry/rheology/time_average.hpp"
#include "slurry/sim/interrupt.hpp"
#include "slurry/sim/run_checkpoint.hpp"
#include "slurry/sim/run_state.hpp"
#include "slurry/sim/run_summary.hpp"
#include "slurry/sim/simulation.hpp"
#include "slurry/sim/simulation_checkpoint.hpp"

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

// A distributed run's VTK frame: every rank's own particles (with their contact counts) gathered
// to rank 0, which writes one file as a one-rank run would (sorted by id there).
void gather_particles(const Simulation& sim, ParticleSet& all, std::vector<int>& contacts) {
  const ParticleSet& p = sim.particles();
  const std::vector<int> mine_contacts = sim.contact_counts();
  constexpr std::size_t kFields = 21;
  std::vector<double> mine;
  mine.reserve(kFields * p.owned());
  for (std::size_t i = 0; i < p.owned(); ++i)
    mine.insert(mine.end(), {static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i],
                             p.wy[i], p.wz[i], p.fx[i], p.fy[i], p.fz[i], p.tx[i], p.ty[i], p.tz[i], p.radius[i],
                             p.inv_mass[i], p.inv_inertia[i], static_cast<double>(p.species[i]),
                             static_cast<double>(mine_contacts[i])});
  const std::vector<double> got = sim.comm().gather(mine, 0);
  const std::size_t n = got.size() / kFields;
  std::vector<std::size_t> by_id(n);
  for (std::size_t k = 0; k < n; ++k) by_id[k] = k;
  std::sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return got[kFields * a] < got[kFields * b]; });
  all = ParticleSet{};
  all.resize(n);
  contacts.assign(n, 0);
  for (std::size_t q = 0; q < n; ++q) {
    const double* r = &got[kFields * by_id[q]];
    all.id[q] = static_cast<std::int64_t>(r[0]);
    all.set_position(q, {r[1], r[2], r[3]});
    all.set_velocity(q, {r[4], r[5], r[6]});
    all.set_angular_velocity(q, {r[7], r[8], r[9]});
    all.fx[q] = r[10], all.fy[q] = r[11], all.fz[q] = r[12];
    all.tx[q] = r[13], all.ty[q] = r[14], all.tz[q] = r[15];
    all.radius[q] = r[16], all.inv_mass[q] = r[17], all.inv_inertia[q] = r[18];
    all.species[q] = static_cast<int>(r[19]);
    contacts[q] = static_cast<int>(r[20]);
  }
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
  // Threads: as asked; by default all the CPUs the process can use (core/cpu_budget.hpp), except
  // for small systems where the per-step synchronisation costs more than the work (below ~1000
  // particles per thread).
  // On several ranks the cores of a node are shared among its ranks.
  const Comm& comm = Comm::world();
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  else
    omp_set_num_threads(default_run_threads(scales.n_particles / static_cast<std::size_t>(comm.size()),
                                            std::max(1, usable_cpus() / comm.local_size())));
  // Distributed runs (docs/mpi.md): every rank runs the loop on its brick and holds the same
  // (globally reduced) samples; rank 0 alone writes (VTK frames and checkpoints: the particles
  // gathered to it, in the one-rank layout, so that a checkpoint continues on any rank count).
  const bool root = comm.root();

  check_time_step(c, scales, opt.force);
  if (const std::string w = oversubscription_warning(omp_get_max_threads(), usable_cpus()); root && !w.empty())
    std::cerr << "slurry: WARNING: " << w << "\n";
  if (const std::string w = damping_number_warning(scales); root && !w.empty()) std::cerr << "slurry: WARNING: " << w << "\n";

  // Everything that can refuse the case (or the checkpoint it continues) happens before the
  // output folder is written to.
  namespace fs = std::filesystem;
  const fs::path checkpoint_path = opt.out / kCheckpointFile;
  std::optional<Hdf5File> checkpoint;
  if (opt.restart)
    checkpoint.emplace(open_run_checkpoint(checkpoint_path, c, c.run.packing == "generate" ? scales.n_particles : 0));
  const Packing packing = checkpoint ? checkpoint_packing(CheckpointReader(*checkpoint)) : Simulation::make_packing(c);
  Simulation sim(c, packing);

  const double gd = sim.shear_rate(), dt = sim.time_step(), eta = c.fluid.viscosity;
  const long total_steps = static_cast<long>(std::ceil(c.run.strain / (gd * dt) - 1e-9));
  const long sample_every = std::max(1L, std::lround(c.output.every / (gd * dt)));
  const long checkpoint_every =
      c.output.checkpoint_every > 0 ? std::max(1L, std::lround(c.output.checkpoint_every / (gd * dt))) : 0;
  const int bins = sim.profile_bins();
  const int threads = omp_get_max_threads();

  // The loop's accumulators (sim/run_state.hpp): fresh, or those of the checkpoint.
  RunAccumulators acc;
  acc.profile = SolidProfile(bins, c.domain.size.z, c.domain.size.x * c.domain.size.y);
  acc.timeseries = timeseries_header();
  if (checkpoint) {
    CheckpointReader reader(*checkpoint);
    restore_simulation(reader, sim);
    restore_accumulators(*checkpoint, acc);
    keep_profile_sums_on_root(acc.profile, root);  // a distributed run sums them per rank
    const CheckpointInfo info = read_checkpoint_info(*checkpoint);
    checkpoint.reset();
    // run.average_from moved to the checkpoint's strain or later (open_run_checkpoint checked):
    // the new window starts empty.
    const bool new_window = moves_averaging_window(info.case_toml, c);
    if (new_window) acc.clear_window(bins, c.domain.size.z, c.domain.size.x * c.domain.size.y);
    if (acc.step > total_steps)
      throw InputError("run.strain", fmt::format("{:g}", c.run.strain),
                       fmt::format("the checkpoint in {} is at strain {:.6g} (step {}), beyond this run.strain; "
                                   "expected run.strain >= {:.6g}",
                                   opt.out.string(), sim.strain(), acc.step, sim.strain()));
    if (acc.step == total_steps && fs::exists(opt.out / "summary.json")) {
      if (opt.progress && root)
        std::cerr << fmt::format("slurry: the run in {} is already complete (strain {:.6g}, {} steps); nothing to do\n",
                                 opt.out.string(), sim.strain(), total_steps);
      RunResult done;
      done.already_complete = true;
      done.steps = total_steps;
      done.n_particles = sim.particles().size();
      return done;
    }
    if (info.threads != threads && root)
      std::cerr << fmt::format("slurry: WARNING: the checkpoint was written with {} thread(s), this run uses {}: it "
                               "continues statistically, not bit for bit (use --threads {})\n",
                               info.threads, threads, info.threads);
    if (opt.progress && root)
      std::cerr << fmt::format("slurry: continuing {} from its checkpoint at strain {:.6g} (step {} of {})\n",
                               opt.out.string(), sim.strain(), acc.step, total_steps);
    if (new_window && root)
      std::cerr << fmt::format("slurry: the averaging window now starts at strain {:g} (run.average_from); the "
                               "earlier window's averages are discarded, timeseries.csv keeps every sample\n",
                               c.run.average_from);
  }

  // Rank 0 writes every file; the other ranks' copies of the outputs are the same numbers.
  const auto write_out = [&](const fs::path& file, const std::string& text) {
    if (root) write_file_atomically(file, text);
  };
  if (root) fs::create_directories(opt.out);
  write_out(opt.out / "case.toml", to_toml(c));

  const auto t0 = Clock::now();
  const double wall_before = acc.wall_seconds;
  // fatal = false (the periodic ones): a failure is reported and the run goes on.
  auto save_checkpoint = [&](const std::string& reason, bool fatal) {
    acc.wall_seconds = wall_before + std::chrono::duration<double>(Clock::now() - t0).count();
    GatheredSimulationPtr whole;
    std::optional<RunAccumulators> reduced;
    if (comm.distributed()) {  // collective: the particles to rank 0, the profile sums reduced
      whole = gather_simulation(sim);
      reduced.emplace(acc);
      reduced->profile.reduce(comm);
      if (!root) return;
    }
    try {
      write_run_checkpoint(checkpoint_path, c, sim, reduced ? *reduced : acc, threads, reason, whole.get());
    } catch (const std::exception& e) {
      if (fatal) throw RuntimeFailure(std::string("cannot write the checkpoint: ") + e.what());
      std::cerr << "slurry: WARNING: cannot write the checkpoint (the previous one is kept): " << e.what() << "\n";
    }
  };
  auto last_report = t0;
  const double norm = 1.0 / (eta * gd);

  // ParaView frames: particles every output.vtk_every strain (and at the start and the end).
  std::optional<PvdCollection> vtk;
  long vtk_every = 0;
  auto write_vtk = [&] {
    const std::string name = fmt::format("particles_{:06d}.vtu", vtk->frames());
    if (comm.distributed()) {
      ParticleSet all;
      std::vector<int> contacts;
      gather_particles(sim, all, contacts);
      if (root) write_particles_vtu(opt.out / "vtk" / name, all, sim.box(), sim.time(), contacts);
    } else {
      write_particles_vtu(opt.out / "vtk" / name, sim.particles(), sim.box(), sim.time(), sim.contact_counts());
    }
    if (root) vtk->add_frame(sim.time(), name);  // the collection file: rank 0's
    acc.vtk_times.push_back(sim.time());
  };
  if (c.output.vtk) {
    if (root) fs::create_directories(opt.out / "vtk");
    vtk.emplace(opt.out / "vtk" / "particles.pvd");
    vtk_every = std::max(1L, std::lround(c.output.vtk_every / (gd * dt)));
    if (acc.step == 0) write_vtk();
    else  // a restart: the frames written before the checkpoint stay in the collection
      for (double t : acc.vtk_times) vtk->add_frame(t, fmt::format("particles_{:06d}.vtu", vtk->frames()));
  }

  const bool progress = opt.progress && root;
  if (progress)
    std::cerr << fmt::format("slurry: {} particles, {} steps of {:.3g} s ({:.4g} strain), {} thread(s)\n",
                             sim.global_particles(), total_steps, dt, c.run.strain, threads);
  if (comm.distributed() && progress)
    std::cerr << fmt::format("slurry: {} MPI ranks, domain decomposition {}{}\n", comm.size(),
                             sim.halo()->decomposition().describe(),
                             sim.fluid() ? ", fluid grid " + sim.fluid()->describe_partition() : std::string());

  const long first_step = acc.step + 1;
  std::string stopped_by;  // why the loop stopped early (a signal, --stop-after-steps)
  int stop_status = 0;
  // Each sample averages the `window` steps ending at its sampling step (Simulation::
  // sample_window); the steps before it in the window are tallied.
  const long window = std::min<long>(sim.sample_window(), sample_every);
  const auto in_window = [&](long s) {
    const long to_sample = std::min(total_steps - s, (sample_every - s % sample_every) % sample_every);
    return to_sample < window;
  };
  bool checkpoint_due = false;  // a periodic checkpoint waits for the open window to close
  try {
  InterruptGuard interrupt_guard;  // SIGINT/SIGTERM only set a flag, looked at after each step
  for (long s = first_step; s <= total_steps; ++s) {
    if (s % sample_every != 0 && s != total_steps && in_window(s)) {
      sim.step_tallied();
    } else if (s % sample_every == 0 || s == total_steps) {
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
      v.lubrication_alternation = smp.lubrication_alternation * norm;
      // Top-wall stress: particles' contact/lubrication on the wall plus the fluid's own stress
      // there (resolved), or the imposed eta_BG gamma-dot (prescribed).
      v.wall = (smp.wall_top_shear + (sim.resolved() ? smp.fluid_wall_top_shear : smp.fluid_shear_stress)) * norm;
      v.wall_bottom =
          (smp.wall_bottom_shear + (sim.resolved() ? smp.fluid_wall_bottom_shear : smp.fluid_shear_stress)) * norm;
      v.field = smp.has_field ? smp.field.mean_eta : std::nan("");
      v.field_ratio = smp.has_field ? smp.field.ratio_eta : std::nan("");
      // Instantaneous layer profiles at the strains asked for (Fig. 2): the first sample at or
      // past each.
      // Several strains passed within one sample interval share that one file (the first's name).
      const auto& snaps = c.output.profile_snapshots;
      const auto due = [&] {
        return acc.snapshots_written < static_cast<long>(snaps.size()) && smp.strain >= snaps[acc.snapshots_written] - 1e-9;
      };
      if (smp.has_field && due()) {
        write_out(opt.out / fmt::format("profiles_strain_{:g}.csv", snaps[acc.snapshots_written]),
                              field_snapshot_csv(smp.field, c.domain.size.z, smp.strain, gd, c.top_wall_velocity()));
        while (due()) ++acc.snapshots_written;
      }
      acc.timeseries += timeseries_row(smp, v);
      // Rewritten every 100 samples, so an interrupted or failed run keeps its history.
      if (++acc.samples_written % 100 == 0) write_out(opt.out / "timeseries.csv", acc.timeseries);
      if (smp.strain >= c.run.average_from) {
        acc.w_total.push_back(v.total());
        acc.w_fluid.push_back(v.fluid);
        acc.w_contact.push_back(v.contact);
        acc.w_repulsion.push_back(v.repulsion);
        acc.w_lubrication.push_back(v.lubrication);
        acc.w_wall.push_back(v.wall);
        acc.w_wall_bottom.push_back(v.wall_bottom);
        acc.w_lubrication_alternation.push_back(v.lubrication_alternation);
        if (smp.has_field) {
          acc.w_field.push_back(v.field);
          acc.w_field_ratio.push_back(v.field_ratio);
          acc.field.add(smp.field, smp.fluid_shear_layers);
        }
        acc.profile.add_sample(sim.particles());
        acc.profile.add_stress(smp.bin_shear);
        acc.hbar_num += smp.hbar_num;
        acc.hbar_den += smp.hbar_den;
        acc.separation_range = smp.separation_range;
        acc.sep_count.resize(smp.separation_count.size(), 0.0);
        acc.sep_force.resize(smp.separation_force.size(), 0.0);
        for (std::size_t k = 0; k < acc.sep_count.size(); ++k) {
          acc.sep_count[k] += smp.separation_count[k];
          acc.sep_force[k] += smp.separation_force[k];
        }
      }
    } else {
      // The plain steps from s to e at once (Simulation::run_steps keeps one parallel region for
      // them): none of them samples, and the loop's per-step work below (a frame, a checkpoint,
      // a stop) can fall only on e. At most kBatch steps, so that signals and progress are seen.
      constexpr long kBatch = 256;
      const auto plain = [&](long q) { return q < total_steps && q % sample_every != 0 && !in_window(q); };
      const auto boundary = [&](long q) {
        return (vtk && q % vtk_every == 0) || (checkpoint_every > 0 && q % checkpoint_every == 0) ||
               (opt.stop_after_steps > 0 && q - first_step + 1 >= opt.stop_after_steps);
      };
      long e = s;
      while (e - s + 1 < kBatch && !boundary(e) && plain(e + 1)) ++e;
      sim.run_steps(e - s + 1);
      s = e;
    }
    // every vtk_every steps, and the last step unless a frame was written shortly before it
    if (vtk && (s % vtk_every == 0 || (s == total_steps && s % vtk_every > vtk_every / 2))) write_vtk();
    const auto now = Clock::now();
    if (progress && std::chrono::duration<double>(now - last_report).count() > 2.0) {
      last_report = now;
      const double el = std::chrono::duration<double>(now - t0).count();
      const double rate = static_cast<double>(s - first_step + 1) / el;
      std::cerr << fmt::format("  strain {:.3f}/{:.3g}  {:.3g} steps/s  {:.3g} particle-steps/s  left {}\n",
                               sim.strain(), c.run.strain, rate, rate * static_cast<double>(sim.global_particles()),
                               hms(static_cast<double>(total_steps - s) / rate));
    }
    acc.step = s;
    // End of the step: stop cleanly on a signal (or after --stop-after-steps), else checkpoint
    // every output.checkpoint_every strain. The last step just finishes the run. Inside an open
    // sampling window both wait for its end (at most sample_window() - 1 steps), so that a
    // checkpoint never holds half a window (the window schedule is the same on every rank).
    if (checkpoint_every > 0 && s % checkpoint_every == 0) checkpoint_due = true;
    if (s < total_steps && !sim.sampling_window_open()) {
      // A signal reaches the ranks at different steps: they stop together at the first step
      // any of them saw it (one reduction per step, on several ranks only).
      int sig = interrupt_signal();
      if (comm.distributed()) sig = static_cast<int>(comm.max(static_cast<double>(sig)));
      if (sig != 0) {
        stopped_by = signal_name(sig);
        stop_status = 128 + sig;
        break;
      }
      if (opt.stop_after_steps > 0 && s - first_step + 1 >= opt.stop_after_steps) {
        stopped_by = fmt::format("--stop-after-steps {}", opt.stop_after_steps);
        stop_status = kStopAfterStepsStatus;
        break;
      }
      if (checkpoint_due) {
        save_checkpoint("periodic", false);
        checkpoint_due = false;
      }
    }
  }
  } catch (const std::exception&) {
    write_out(opt.out / "timeseries.csv", acc.timeseries);  // what there is, for diagnosis
    throw;
  }
  if (!stopped_by.empty()) {
    save_checkpoint(stopped_by, true);
    write_out(opt.out / "timeseries.csv", acc.timeseries);
    throw RunInterrupted(
        fmt::format("stopped by {} at strain {:.6g} (step {} of {}); the checkpoint and timeseries.csv are in {}; "
                    "continue with: slurry run CASE --out {} --restart",
                    stopped_by, sim.strain(), acc.step, total_steps, opt.out.string(), opt.out.string()),
        stop_status);
  }
  save_checkpoint("end", true);

  // The solid profiles were summed over each rank's own particles.
  if (comm.distributed()) acc.profile.reduce(comm);
  RunResult r;
  const nlohmann::json j = run_summary(c, scales, sim, acc, total_steps, threads, r);

  // Fluid columns of profiles.csv: the imposed flow, or (resolved) the time averages over the
  // window of the grid's layers (the layer holding each bin's centre), with the field columns.
  std::vector<double> fluid_ux(bins), fluid_tau(bins, sim.bg_relative_viscosity() * eta * gd);
  for (int b = 0; b < bins; ++b) fluid_ux[b] = sim.fluid_velocity_x(acc.profile.z_center(b));
  const FieldProfile* field = sim.resolved() && !acc.field.empty() ? &acc.field : nullptr;
  if (field) {
    for (int b = 0; b < bins; ++b) {
      const int k = std::min(field->layers() - 1, b * field->layers() / bins);
      fluid_ux[b] = field->fluid_ux(k);
      fluid_tau[b] = field->fluid_shear_stress(k);
    }
  }
  write_out(opt.out / "timeseries.csv", acc.timeseries);
  if (c.output.profiles) write_out(opt.out / "profiles.csv", profiles_csv(acc.profile, fluid_ux, c.domain.size.z, fluid_tau, eta * gd, field));
  if (!acc.sep_count.empty() && acc.separation_range > 0) {
    // separations.csv: the gaps of the repulsive pairs, h (bin centre, m), the mean number of
    // pairs per sample in the bin, and the mean |f^i| (N) per sample in the bin.
    std::string sep = "h,pairs_per_sample,repulsive_force_per_sample\n";
    const double dh = acc.separation_range / static_cast<double>(acc.sep_count.size());
    const double ns = static_cast<double>(std::max<std::size_t>(1, acc.w_total.size()));
    for (std::size_t k = 0; k < acc.sep_count.size(); ++k)
      sep += fmt::format("{:.6g},{:.6g},{:.6g}\n", (static_cast<double>(k) + 0.5) * dh, acc.sep_count[k] / ns, acc.sep_force[k] / ns);
    write_out(opt.out / "separations.csv", sep);
  }
  write_out(opt.out / "summary.json", j.dump(2) + "\n");
  return r;
}

}  // namespace slurry
