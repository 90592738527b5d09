#pragma once
// Sweeps (`slurry sweep SWEEP.toml`, README "Sweeps"): a base case plus lists of values of any
// case keys, expanded into runs (Cartesian product, or zipped lists), each validated through
// the case schema before anything runs, named from its varied values (phi0.45_mu1), with its
// state on disk (new / partial / done) and the sweep.csv that collects the runs' summaries.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slurry/core/case.hpp"

namespace slurry {

// One swept key: its values as TOML text (what `--set key=TEXT` takes) and as name labels.
struct SweepAxis {
  std::string key;                  // "particles.volume_fraction"
  std::vector<std::string> values;  // "0.45", "\"5 um\"", "[1, 2]", "true"
  std::vector<std::string> labels;  // "0.45", "5um", "1-2", "on"
  std::string short_name;           // "phi": the prefix of the run names
};

struct SweepSpec {
  std::filesystem::path file;                 // the sweep file
  std::optional<std::filesystem::path> base;  // base = "case.toml" (resolved against the sweep file)
  std::vector<std::string> base_overrides;    // an inline [base] table, as key=TEXT
  std::vector<SweepAxis> axes;                // in the order of the file
  bool zip = false;                           // [sweep] mode = "zip": paired lists
  std::string output;                         // top-level output = "...", or "out/<file stem>"
};

// Reads a sweep file. InputError (exit status 2) naming the key, the value and what is allowed.
SweepSpec parse_sweep_file(const std::filesystem::path& file);
// The same from TOML text; `file` only names it and anchors a relative base path.
SweepSpec parse_sweep_text(const std::string& text, const std::filesystem::path& file);

struct SweepRun {
  std::string name;                    // "phi0.45_mu1"
  std::vector<std::string> overrides;  // "particles.volume_fraction=0.45", in axis order
  std::vector<std::string> values;     // the varied values, one per axis (TOML text)
  Case c;                              // resolved and validated; run.name = name
};

// The runs of a sweep, each case validated (schema, ranges, combinations and the time step of
// Eq. A19 unless `force`). InputError naming the key, the value, what is allowed and the run.
std::vector<SweepRun> expand_sweep(const SweepSpec& spec, bool force = false);

// A run's name from its labels: "<short><label>" joined by "_" (strings and booleans get a "-").
std::string sweep_run_name(const std::vector<SweepAxis>& axes, const std::vector<std::size_t>& index);

enum class RunState { New, Partial, Done, Changed, Extend };
const char* to_string(RunState s);

// The state of a run folder for case `c`: Done (summary.json and the same case.toml), Partial
// (a checkpoint and the same case.toml), Changed (summary or checkpoint of a different case), New,
// Extend (a checkpoint of the same case run to a smaller run.strain: the sweep asks for a longer
// window, and the run continues from its checkpoint as `slurry run --restart` allows).
// "The same" ignores run.output, output.checkpoint_every, output.vtk and output.vtk_every, which
// do not change a run's results.
RunState run_state(const std::filesystem::path& run_dir, const Case& c, std::string* difference = nullptr);
// The restart data a run folder holds (checkpoint.h5 or checkpoint/), if any.
std::optional<std::filesystem::path> find_checkpoint(const std::filesystem::path& run_dir);

// One row of sweep.csv: the run, its status and (if done) its summary.json.
struct SweepRow {
  const SweepRun* run = nullptr;
  std::string status;  // done, failed, interrupted, running, partial, pending
  std::optional<int> exit_code;
  nlohmann::json summary;  // null unless done
};
std::string sweep_csv(const std::vector<SweepAxis>& axes, const std::vector<SweepRow>& rows);

}  // namespace slurry
