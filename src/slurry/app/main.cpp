// slurry: Eulerian-Lagrangian simulations of dense suspensions (DESIGN.md §1).
// Exit status: 0 success, 2 bad input (the message names the key, the value and what is
// allowed), 3 a run that could not go on, 130/143 a run stopped by SIGINT/SIGTERM (or
// --stop-after-steps) with a checkpoint to --restart from, 1 anything else.
#include <CLI/CLI.hpp>

#include <iostream>

#include "slurry/app/commands.hpp"
#include "slurry/core/comm.hpp"
#include "slurry/core/error.hpp"

namespace {
// A distributed run: bad input is refused the same way by every rank before any work (rank 0
// says so); any other failure may be one rank's alone, and the others would wait for it in
// their next collective, so it ends all of them (MPI_Abort with the same exit status).
int fail(int status, const std::string& message, bool every_rank_sees_it) {
  const slurry::Comm& w = slurry::Comm::world();
  if (!w.distributed()) {
    std::cerr << message << "\n";
    return status;
  }
  if (w.root() || !every_rank_sees_it) std::cerr << (w.root() ? "" : "[rank " + std::to_string(w.rank()) + "] ") << message << "\n";
  if (every_rank_sees_it) return status;
  slurry::MpiSession::abort_all(status);
}
}  // namespace

int main(int argc, char** argv) {
  slurry::MpiSession mpi(argc, argv);
  CLI::App app{"slurry " SLURRY_VERSION ": CFD-DEM rheology of dense suspensions (Dahmen, Ness & Mazzei 2026)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", SLURRY_VERSION);
  slurry::add_run_command(app);
  slurry::add_check_command(app);
  slurry::add_validate_command(app);
  slurry::add_keys_command(app);
  slurry::add_bench_command(app);
  slurry::add_analyze_command(app);
  slurry::add_sweep_command(app);
  try {
    // Of the sub-commands only `run` and `bench` are distributed; the others would repeat their
    // work and their output on every rank.
    if (slurry::Comm::world().distributed() &&
        (argc < 2 || (std::string(argv[1]) != "run" && std::string(argv[1]) != "bench")))
      throw slurry::InputError("mpirun -np", std::to_string(slurry::Comm::world().size()),
                               "one rank for every sub-command but `slurry run` and `slurry bench` (docs/mpi.md)");
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = slurry::Comm::world().root() ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 1);
    return rc == 0 ? 0 : 2;
  } catch (const slurry::InputError& e) {
    return fail(2, std::string("slurry: error: ") + e.what(), true);
  } catch (const slurry::RuntimeFailure& e) {
    return fail(3, std::string("slurry: run failed: ") + e.what(), false);
  } catch (const slurry::RunInterrupted& e) {
    return fail(e.exit_status(), std::string("slurry: ") + e.what(), true);
  } catch (const std::exception& e) {
    return fail(1, std::string("slurry: ") + e.what(), false);
  }
  return 0;
}
