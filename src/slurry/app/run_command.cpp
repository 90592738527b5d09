// `slurry run [CASE.toml] [--set key=value]... [--threads N] [--out DIR] [--restart] [--stop-after-steps N]`
#include <fmt/format.h>

#include <filesystem>

#include <iostream>
#include <memory>
#include <optional>

#include "slurry/app/commands.hpp"
#include "slurry/core/case.hpp"
#include "slurry/core/comm.hpp"
#include "slurry/sim/run.hpp"

namespace slurry {

void add_run_command(CLI::App& app) {
  struct Opts {
    std::string file;
    std::vector<std::string> sets;
    int threads = 0;
    std::string out;
    bool force = false, quiet = false, restart = false;
    long stop_after_steps = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("run", "run one case (without CASE: the built-in demo case, about a minute)");
  cmd->add_option("case", o->file, "case file (TOML)");
  cmd->add_option("--set", o->sets, "override a key: --set particles.friction=0 (repeatable)");
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: all the CPUs this process can use, its affinity mask and CPU quota; fewer for small systems)")->check(CLI::Range(1, 4096));
  cmd->add_option("--out", o->out, "output folder (default: the case's run.output)");
  cmd->add_flag("--force", o->force, "run even if the time step is above the critical one");
  cmd->add_flag("--quiet", o->quiet, "no progress on stderr");
  cmd->add_flag("--restart", o->restart,
                "continue the run in the output folder from its checkpoint.h5 (without CASE: with the folder's "
                "case.toml)");
  cmd->add_option("--stop-after-steps", o->stop_after_steps,
                  "stop cleanly after N steps with a checkpoint, as on SIGTERM (exit status 143)")
      ->check(CLI::PositiveNumber);
  cmd->callback([o] {
    // --restart without CASE: the case of the run being continued (its resolved case.toml).
    std::string file = o->file;
    if (file.empty() && o->restart) {
      const std::filesystem::path own = std::filesystem::path(o->out.empty() ? default_case().run.output : o->out) / "case.toml";
      if (std::filesystem::exists(own)) file = own.string();
    }
    const Case c = file.empty() ? apply_overrides(default_case(), o->sets) : load_case(file, o->sets);
    RunOptions ro;
    ro.out = o->out.empty() ? c.run.output : o->out;
    ro.restart = o->restart;
    ro.stop_after_steps = o->stop_after_steps;
    ro.threads = o->threads;
    ro.force = o->force;
    ro.progress = !o->quiet;
    const RunResult r = run_case(c, ro);
    if (!Comm::world().root()) return;  // a distributed run: rank 0 reports
    if (r.already_complete) {
      std::cout << fmt::format("{}: already complete ({} steps); results in {}/\n", c.run.name, r.steps, ro.out.string());
      return;
    }
    std::cout << fmt::format(
        "{}: phi = {:.3f}, shear rate = {:.4g} 1/s, {} particles, {} steps in {:.1f} s ({:.3g} particle-steps/s)\n",
        c.run.name, c.particles.volume_fraction, c.nominal_shear_rate(), r.n_particles, r.steps, r.wall_seconds,
        r.particle_steps_per_second);
    if (r.eta_r_err > 0)
      std::cout << fmt::format("relative viscosity eta_r = {:.4g} +- {:.2g}\n", r.eta_r, r.eta_r_err);
    else
      std::cout << fmt::format("relative viscosity eta_r = {:.4g} (no error bar: fewer than 4 samples averaged)\n", r.eta_r);

    std::cout << fmt::format("  contributions: fluid {:.4g}, contact {:.4g}, repulsion {:.4g}, "
                             "lubrication {:.4g}\n",
                             r.fluid, r.contact, r.repulsion, r.lubrication);
    std::cout << fmt::format("  from the top-wall stress: {:.4g}\n", r.eta_r_wall);
    for (const auto& w : r.warnings) std::cerr << "slurry: WARNING: " << w << "\n";
    const double per_strain = r.wall_seconds / c.run.strain;
    std::cout << fmt::format("  wall time per unit strain {:.3g} s: 50 strains would take {:.3g} h at this speed\n",
                             per_strain, 50 * per_strain / 3600);
    std::cout << "results in " << ro.out.string() << "/ (summary.json, timeseries.csv, profiles.csv, case.toml, checkpoint.h5)\n";
  });
}

}  // namespace slurry
