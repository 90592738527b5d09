#pragma once
// A whole run: the schedule of steps, samples and outputs of one case (DESIGN.md §1), with
// progress and the time left on stderr.
#include <filesystem>
#include <string>

#include "slurry/core/case.hpp"

namespace slurry {

struct RunOptions {
  std::filesystem::path out;  // output folder
  int threads = 0;            // 0: OpenMP's default
  bool progress = true;
  bool force = false;         // run a time step above the critical one anyway
};

struct RunResult {
  double eta_r = 0, eta_r_err = 0;
  double contact = 0, repulsion = 0, lubrication = 0, fluid = 0;
  double eta_r_wall = 0;
  double particle_steps_per_second = 0;
  double wall_seconds = 0;
  long steps = 0;
  std::size_t n_particles = 0;
};

RunResult run_case(const Case& c, const RunOptions& options);

}  // namespace slurry
