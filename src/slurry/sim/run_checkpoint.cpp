#include "slurry/sim/run_checkpoint.hpp"
#include "slurry/sim/simulation_checkpoint.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <map>
#include <sstream>

#include "slurry/core/error.hpp"

namespace slurry {
namespace {

// "section.key" -> value text of a to_toml() text.
std::map<std::string, std::string> flatten(const std::string& toml) {
  std::map<std::string, std::string> out;
  std::istringstream in(toml);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    out[section + "." + line.substr(0, eq)] = line.substr(eq + 3);
  }
  return out;
}

}  // namespace

std::vector<std::string> case_differences(const std::string& checkpoint_toml, const std::string& current_toml,
                                          const std::vector<std::string>& ignore) {
  const auto a = flatten(checkpoint_toml), b = flatten(current_toml);
  std::vector<std::string> diff;
  auto skip = [&](const std::string& k) { return std::find(ignore.begin(), ignore.end(), k) != ignore.end(); };
  for (const auto& [k, v] : a) {
    if (skip(k)) continue;
    const auto it = b.find(k);
    if (it == b.end()) diff.push_back(fmt::format("{} = {} in the checkpoint, not set here", k, v));
    else if (it->second != v) diff.push_back(fmt::format("{} = {} in the checkpoint, {} here", k, v, it->second));
  }
  // A key that slurry gained after the checkpoint was written (e.g. fluid.drag) is absent from
  // its case; at its built-in default it describes what that run did, so it is no difference.
  const auto defaults = flatten(to_toml(Case{}));
  for (const auto& [k, v] : b) {
    if (skip(k) || a.count(k)) continue;
    const auto d = defaults.find(k);
    if (d != defaults.end() && d->second == v) continue;
    diff.push_back(fmt::format("{} not set in the checkpoint, {} here", k, v));
  }
  return diff;
}

void write_run_checkpoint(const std::filesystem::path& file, const Case& c, const Simulation& sim,
                          const RunAccumulators& acc, int threads, const std::string& reason,
                          const GatheredSimulation* whole) {
  write_checkpoint_file(file, [&](CheckpointWriter& w) {
    Hdf5File& f = w.file();
    f.set_string_attribute("/", "slurry_version", SLURRY_VERSION);
    f.set_string_attribute("/", "reason", reason);
    f.set_attribute<std::int64_t>("/", "step", acc.step);
    f.set_attribute<double>("/", "strain", sim.strain());
    f.set_attribute<std::uint64_t>("/", "n_particles", sim.global_particles());
    f.set_attribute<std::int32_t>("/", "threads", threads);
    f.set_attribute<std::int32_t>("/", "ranks", sim.comm().size());
    f.write_string("/case", to_toml(c));
    save_simulation(w, sim, whole);
    // The visitor takes non-const references for both directions; the writer only reads them.
    w.group("run", [&] { const_cast<RunAccumulators&>(acc).io(w); });
  });
}

CheckpointInfo read_checkpoint_info(const Hdf5File& f) {
  CheckpointInfo info;
  try {
    info.case_toml = f.read_string("/case");
    info.step = f.attribute<std::int64_t>("/", "step");
    info.strain = f.attribute<double>("/", "strain");
    info.n_particles = f.attribute<std::uint64_t>("/", "n_particles");
    info.threads = f.attribute<std::int32_t>("/", "threads");
    info.reason = f.string_attribute("/", "reason");
    info.slurry_version = f.string_attribute("/", "slurry_version");
  } catch (const Hdf5Error& e) {
    throw InputError("--restart", "the checkpoint", std::string("damaged: ") + e.what());
  }
  return info;
}

bool moves_averaging_window(const std::string& checkpoint_toml, const Case& c) {
  const std::string key = "run.average_from";
  auto a = flatten(checkpoint_toml), b = flatten(to_toml(c));
  return a[key] != b[key];
}

Hdf5File open_run_checkpoint(const std::filesystem::path& file, const Case& c, std::size_t n_particles_expected) {
  Hdf5File f = open_checkpoint_file(file);
  const CheckpointInfo info = read_checkpoint_info(f);
  std::vector<std::string> may_differ = kRestartMayDiffer;
  if (moves_averaging_window(info.case_toml, c)) {
    // Samples already averaged cannot be taken out again, so the window may only move to where
    // none of its samples has been taken: the checkpoint's strain or later. The checkpoint of a
    // run that ended at strain S lies a fraction of a step past S (whole steps of dt), so
    // 1e-6 S below it counts as "at" it.
    if (c.run.average_from < info.strain * (1 - 1e-6))
      throw InputError("run.average_from", fmt::format("{:g}", c.run.average_from),
                       fmt::format("the checkpoint {} is at strain {:.10g} and averaged from run.average_from = {}; "
                                   "a restart may move the averaging window only to start at or after the "
                                   "checkpoint (the window then starts afresh): expected run.average_from = {} or "
                                   ">= {:.10g}",
                                   file.string(), info.strain, flatten(info.case_toml)["run.average_from"],
                                   flatten(info.case_toml)["run.average_from"], info.strain));
    may_differ.push_back("run.average_from");
  }
  const std::vector<std::string> diff = case_differences(info.case_toml, to_toml(c), may_differ);
  if (!diff.empty()) {
    std::string list;
    for (std::size_t k = 0; k < diff.size() && k < 8; ++k) list += (k ? "; " : "") + diff[k];
    if (diff.size() > 8) list += fmt::format("; and {} more", diff.size() - 8);
    throw InputError("--restart", file.string(),
                     fmt::format("the checkpoint was written for a different case: {}. Only {} may change on a "
                                 "restart; restart with the run's own case (its case.toml) or start a new run "
                                 "in another folder",
                                 list, fmt::join(may_differ, ", ")));
  }
  if (n_particles_expected > 0 && info.n_particles != n_particles_expected)
    throw InputError("--restart", file.string(),
                     fmt::format("the checkpoint holds {} particles, this case has {}", info.n_particles,
                                 n_particles_expected));
  return f;
}

void restore_accumulators(const Hdf5File& f, RunAccumulators& acc) {
  CheckpointReader r(f);
  try {
    r.group("run", [&] { acc.io(r); });
  } catch (const Hdf5Error& e) {
    throw InputError("--restart", "the checkpoint", std::string("damaged: ") + e.what());
  }
}

}  // namespace slurry
