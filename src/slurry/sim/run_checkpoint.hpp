#pragma once
// The checkpoint of a whole run (docs/checkpoint.md): DIR/checkpoint.h5 with the run's case,
// the Simulation's state and the run loop's accumulators; and the checks that a checkpoint
// belongs to the case it is asked to continue.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/io/checkpoint.hpp"
#include "slurry/sim/run_state.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {

struct GatheredSimulation;

inline constexpr const char* kCheckpointFile = "checkpoint.h5";

// What the root of a checkpoint says about it.
struct CheckpointInfo {
  std::string case_toml;       // the resolved case (to_toml) of the run that wrote it
  long step = 0;               // last completed step of the run loop
  double strain = 0;
  std::size_t n_particles = 0;
  int threads = 0;             // OpenMP threads of the run (bit-identity needs the same count)
  std::string reason;          // "periodic", "end", "SIGINT", "SIGTERM", "stop-after-steps"
  std::string slurry_version;
};

// Writes `file` atomically (a failure leaves an existing checkpoint as it was).
// A distributed run: rank 0 writes, with `whole` from gather_simulation (collective) and the
// accumulators' profile sums reduced over the ranks; the file is then the one a one-rank run
// would write (root attribute `ranks` says how many wrote it) and continues on any rank count.
void write_run_checkpoint(const std::filesystem::path& file, const Case& c, const Simulation& sim,
                          const RunAccumulators& acc, int threads, const std::string& reason,
                          const GatheredSimulation* whole = nullptr);

// Opens `file` and checks it against the case: format and version, the case's keys (all but
// kRestartMayDiffer must be equal), the particle count (n_particles_expected; 0 = unknown).
// Throws InputError naming the file and what differs.
Hdf5File open_run_checkpoint(const std::filesystem::path& file, const Case& c, std::size_t n_particles_expected);
CheckpointInfo read_checkpoint_info(const Hdf5File& f);
void restore_accumulators(const Hdf5File& f, RunAccumulators& acc);

// Keys a restart may change: the length of the run, where it writes, how often it checkpoints,
// how it is cut among MPI ranks.
inline const std::vector<std::string> kRestartMayDiffer = {"run.strain", "run.output", "output.checkpoint_every",
                                                            "domain.decomposition", "fluid.partition"};

// Whether the case moves the start of the averaging window (run.average_from) away from the
// checkpoint's. open_run_checkpoint accepts that only to the checkpoint's strain or later; the run
// then empties its window accumulators (RunAccumulators::clear_window) and averages afresh.
bool moves_averaging_window(const std::string& checkpoint_toml, const Case& c);

// The keys whose values differ between two resolved cases (to_toml texts), as
// "key = A in the checkpoint, B here" (keys in only one of them included), except `ignore`.
std::vector<std::string> case_differences(const std::string& checkpoint_toml, const std::string& current_toml,
                                          const std::vector<std::string>& ignore);

}  // namespace slurry
