#pragma once
// Runs a sweep's runs as child processes of this executable (`slurry run CASE --out RUNDIR
// --threads T --quiet`, spawned without a shell), several at once, collecting sweep.csv after
// each; SIGINT/SIGTERM are forwarded to the runs, which are waited for (README "Sweeps").
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "slurry/campaign/sweep.hpp"

namespace slurry {

// How this build's `slurry run` continues from a checkpoint: not at all, `--restart`, or
// `--restart RUNDIR`.
enum class RestartStyle { None, Flag, Folder };

struct SweepRunnerOptions {
  std::filesystem::path out;  // the sweep's folder: runs/<name>/, sweep.csv
  std::filesystem::path exe;  // the slurry executable
  int jobs = 1, threads = 1;  // runs at once, OpenMP threads per run
  bool force = false;         // passed on to `slurry run`
  RestartStyle restart = RestartStyle::None;
};

struct SweepOutcome {
  int total = 0, skipped = 0, done = 0, failed = 0, interrupted = 0;
  int signal = 0;  // the SIGINT/SIGTERM that stopped the sweep, 0 if none
  std::vector<std::string> failed_names;
  std::vector<std::filesystem::path> done_dirs;  // every finished run, this time or before
};

// `runs[i].c.run.output` is the run's folder; `states` as run_state() found them (no Changed).
SweepOutcome run_sweep(const SweepSpec& spec, const std::vector<SweepRun>& runs, const std::vector<RunState>& states,
                       const SweepRunnerOptions& options, std::ostream& log);

// Spawns argv (argv[0] a path, or looked up in PATH when it has no '/'), waits, returns the exit
// status (128 + signal when killed; 127 if it could not start).
int spawn_and_wait(const std::vector<std::string>& argv);

}  // namespace slurry
