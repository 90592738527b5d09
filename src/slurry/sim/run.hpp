#pragma once
// A whole run: the schedule of steps, samples and outputs of one case (DESIGN.md §1), with
// progress and the time left on stderr.
#include <filesystem>
#include <string>
#include <vector>

#include "slurry/core/case.hpp"

namespace slurry {

struct RunOptions {
  std::filesystem::path out;  // output folder
  int threads = 0;            // 0: OpenMP's default
  bool progress = true;
  bool force = false;         // run a time step above the critical one anyway
  // Continue from out/checkpoint.h5 (docs/checkpoint.md). Throws InputError if there is none, or
  // it is damaged or belongs to another case; returns already_complete for a finished run.
  bool restart = false;
  // Stop cleanly after this many steps (0: never), with a checkpoint, as on SIGTERM: throws
  // RunInterrupted. For tests and for splitting a run into time-limited jobs.
  long stop_after_steps = 0;
};

struct RunResult {
  double eta_r = 0, eta_r_err = 0;
  double contact = 0, repulsion = 0, lubrication = 0, fluid = 0;
  double eta_r_wall = 0, eta_r_wall_bottom = 0;
  double eta_r_field = 0, eta_r_field_err = 0;  // Eq. (47) averaged over the cells (resolved fluid)
  double particle_steps_per_second = 0;
  double wall_seconds = 0;
  long steps = 0;
  std::size_t n_particles = 0;
  double lubrication_alternation = 0;  // mean step-to-step alternation of the lubrication stress (relative)
  std::vector<std::string> warnings;   // also in summary.json
  bool already_complete = false;  // restart of a finished run: nothing was done
};

// Throws InputError (bad case or checkpoint), RuntimeFailure (the run cannot go on) or
// RunInterrupted (stopped by a signal or stop_after_steps, with a checkpoint written).
RunResult run_case(const Case& c, const RunOptions& options);

}  // namespace slurry
