// slurry: Eulerian-Lagrangian simulations of dense suspensions (DESIGN.md §1).
// Exit status: 0 success, 2 bad input (the message names the key, the value and what is
// allowed), 3 a run that could not go on, 130/143 a run stopped by SIGINT/SIGTERM (or
// --stop-after-steps) with a checkpoint to --restart from, 1 anything else.
#include <CLI/CLI.hpp>

#include <iostream>

#include "slurry/app/commands.hpp"
#include "slurry/core/error.hpp"

int main(int argc, char** argv) {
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
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const slurry::InputError& e) {
    std::cerr << "slurry: error: " << e.what() << "\n";
    return 2;
  } catch (const slurry::RuntimeFailure& e) {
    std::cerr << "slurry: run failed: " << e.what() << "\n";
    return 3;
  } catch (const slurry::RunInterrupted& e) {
    std::cerr << "slurry: " << e.what() << "\n";
    return e.exit_status();
  } catch (const std::exception& e) {
    std::cerr << "slurry: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
