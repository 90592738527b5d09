// `slurry bench [NAME...] [--quick] [--json] [--threads N] [--steps N] [--particles N]`:
// throughput of the standard benchmark systems (issue 7; docs/performance.md). For each system:
// build it (packing generation is not timed), pre-shear (not timed), then time a fixed number
// of steps, sampling the stresses ten times on the way as a run would.
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "slurry/app/bench_systems.hpp"
#include "slurry/app/commands.hpp"
#include "slurry/core/comm.hpp"
#include "slurry/core/cpu_budget.hpp"
#include "slurry/core/error.hpp"
#include "slurry/interactions/pair_forces.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {
namespace {

using Clock = std::chrono::steady_clock;

struct BenchOptions {
  std::vector<std::string> names;
  bool quick = false, json = false;
  int threads = 0;
  std::int64_t steps = 0, pre_steps = -1;
  std::size_t particles = 0;
  std::string write_lammps;
  std::string packing_cache;  // a folder: the packings are read from it if there, written otherwise
};

// The packing of a system, through `cache` (a folder; empty: none). The 1e6-particle granular
// packing takes 2-4 minutes to generate and the same seconds to read: A/B timings of the stepping
// at large N (docs/performance.md, "Linear cost and memory") would otherwise be mostly packing.
// The file holds the generated packing's bits, so the run is the same as without the cache.
Packing cached_packing(const Case& c, std::size_t n, const std::string& cache) {
  if (cache.empty()) return Simulation::make_packing(c);
  const std::filesystem::path file =
      std::filesystem::path(cache) / fmt::format("{}-{}-seed{}.packing", c.run.name, n, c.run.seed);
  constexpr char kMagic[8] = {'s', 'l', 'p', 'a', 'c', 'k', '1', '\n'};
  Packing pk;
  if (std::ifstream in(file, std::ios::binary); in) {
    char magic[8];
    std::uint64_t count = 0;
    in.read(magic, 8);
    in.read(reinterpret_cast<char*>(&count), sizeof count);
    if (in && std::equal(magic, magic + 8, kMagic)) {
      pk.position.resize(count);
      pk.radius.resize(count);
      pk.species.resize(count);
      in.read(reinterpret_cast<char*>(pk.position.data()), static_cast<std::streamsize>(count * sizeof(Vec3)));
      in.read(reinterpret_cast<char*>(pk.radius.data()), static_cast<std::streamsize>(count * sizeof(double)));
      in.read(reinterpret_cast<char*>(pk.species.data()), static_cast<std::streamsize>(count * sizeof(int)));
      in.read(reinterpret_cast<char*>(&pk.achieved_volume_fraction), sizeof(double));
      in.read(reinterpret_cast<char*>(&pk.max_overlap), sizeof(double));
      if (in) return pk;
    }
    throw InputError("--packing-cache", file.string(), "not a packing this slurry wrote (remove it)");
  }
  pk = Simulation::make_packing(c);
  std::filesystem::create_directories(cache);
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    const std::uint64_t count = pk.position.size();
    out.write(kMagic, 8);
    out.write(reinterpret_cast<const char*>(&count), sizeof count);
    out.write(reinterpret_cast<const char*>(pk.position.data()), static_cast<std::streamsize>(count * sizeof(Vec3)));
    out.write(reinterpret_cast<const char*>(pk.radius.data()), static_cast<std::streamsize>(count * sizeof(double)));
    out.write(reinterpret_cast<const char*>(pk.species.data()), static_cast<std::streamsize>(count * sizeof(int)));
    out.write(reinterpret_cast<const char*>(&pk.achieved_volume_fraction), sizeof(double));
    out.write(reinterpret_cast<const char*>(&pk.max_overlap), sizeof(double));
    if (!out) throw InputError("--packing-cache", tmp.string(), "could not write it");
  }
  std::filesystem::rename(tmp, file);  // whole or not at all: another run may be reading the folder
  return pk;
}

// Resident and peak memory of this process, bytes (Linux /proc/self/status; 0 elsewhere).
struct Memory {
  double rss = 0, peak = 0;
};
Memory memory_now() {
  Memory m;
  std::ifstream in("/proc/self/status");
  std::string key;
  double kb;
  std::string unit;
  while (in >> key) {
    if (key == "VmRSS:" && in >> kb >> unit) m.rss = kb * 1024.0;
    else if (key == "VmHWM:" && in >> kb >> unit) m.peak = kb * 1024.0;
    else in.ignore(1 << 20, '\n');
  }
  return m;
}

struct Split {  // seconds
  double pairs = 0, walls = 0, neighbors = 0, integration = 0, fluid = 0, coupling = 0, output = 0, other = 0;
};

struct BenchResult {
  std::string name, description;
  bool available = true;
  std::string reason;
  std::size_t n_particles = 0;
  int threads = 1;  // per rank
  int ranks = 1;    // MPI ranks (docs/mpi.md); the split is rank 0's, the wall time the slowest rank's
  std::int64_t pre_steps = 0, steps = 0;
  double dt = 0, shear_rate = 0;
  double packing_seconds = 0, build_seconds = 0, pre_shear_seconds = 0, wall_seconds = 0;
  double particle_steps_per_second = 0, per_thread = 0, seconds_per_particle_strain = 0;
  Split split;
  // Physics, averaged over the samples of the timed window, for the cross-code comparison.
  int samples = 0;
  double contacts_per_particle = 0;
  double shear_stress = 0;  // total pair virial, sigma_zx (x-force across z-planes), Pa
  double shear_contact = 0, shear_repulsion = 0, shear_lubrication = 0, wall_top_shear = 0;
  double max_overlap = 0;
  std::uint64_t neighbor_builds = 0;
  std::size_t pair_list_size = 0;
  double rss_before = 0, rss_after = 0, peak = 0, bytes_per_particle = 0;
  std::vector<std::string> warnings;
};

BenchResult run_system(const bench::BenchSystem& sys, const BenchOptions& o) {
  BenchResult r;
  r.name = sys.name;
  r.description = sys.description;
  if (!sys.available) {
    r.available = false;
    r.reason = sys.unavailable_reason;
    return r;
  }
  const bench::Schedule sched = o.quick ? sys.quick : sys.full;
  r.pre_steps = o.pre_steps >= 0 ? o.pre_steps : sched.pre_steps;
  r.steps = o.steps > 0 ? o.steps : sched.steps;
  r.threads = omp_get_max_threads();
  const Comm& comm = Comm::world();
  r.ranks = comm.size();

  auto t0 = Clock::now();
  const Packing packing = cached_packing(sys.c, o.particles > 0 ? o.particles : bench::kReferenceParticles, o.packing_cache);
  auto t1 = Clock::now();
  r.packing_seconds = std::chrono::duration<double>(t1 - t0).count();
  r.rss_before = memory_now().rss;
  Simulation sim(sys.c, packing);
  if (sys.affine_start) {
    ParticleSet& p = sim.particles();
    for (std::size_t i = 0; i < p.owned(); ++i) p.vx[i] = sim.shear_rate() * p.z[i];
  }
  r.build_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
  r.n_particles = sim.global_particles();
  r.dt = sim.time_step();
  r.shear_rate = sim.shear_rate();

  t1 = Clock::now();
  sim.run_steps(r.pre_steps);
  r.pre_shear_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
  const Memory mem = memory_now();
  r.rss_after = mem.rss;
  r.peak = mem.peak;
  r.bytes_per_particle = (r.rss_after - r.rss_before) / static_cast<double>(std::max<std::size_t>(1, sim.particles().owned()));

  // Timed window: ten sampling steps spread over it (the "output" share of a real run).
  const std::int64_t sample_every = std::max<std::int64_t>(1, r.steps / 10);
  sim.reset_timers();
  const std::uint64_t builds0 = sim.neighbor_builds();
  t1 = Clock::now();
  for (std::int64_t i = 1; i <= r.steps; ++i) {
    if (i % sample_every != 0) {  // the plain steps up to the next sample (or the end) at once
      const std::int64_t next = std::min(r.steps + 1, (i / sample_every + 1) * sample_every);
      sim.run_steps(next - i);
      i = next - 1;
      continue;
    }
    const StressSample s = sim.step_sampled();
    ++r.samples;
    r.contacts_per_particle += s.contacts_per_particle;
    r.shear_contact += s.shear(kContact);
    r.shear_repulsion += s.shear(kRepulsion);
    r.shear_lubrication += s.shear(kLubrication);
    r.wall_top_shear += s.wall_top_shear;
    r.max_overlap = std::max(r.max_overlap, s.max_overlap);
  }
  r.wall_seconds = comm.max(std::chrono::duration<double>(Clock::now() - t1).count());  // the slowest rank's
  r.neighbor_builds = sim.neighbor_builds() - builds0;
  r.pair_list_size = static_cast<std::size_t>(comm.sum(static_cast<long long>(sim.pair_list_size())));
  if (r.samples > 0) {
    const double k = 1.0 / r.samples;
    r.contacts_per_particle *= k;
    r.shear_contact *= k;
    r.shear_repulsion *= k;
    r.shear_lubrication *= k;
    r.wall_top_shear *= k;
  }
  r.shear_stress = r.shear_contact + r.shear_repulsion + r.shear_lubrication;

  const StepTimers& tm = sim.timers();
  r.split = {tm.pairs, tm.walls, tm.neighbors, tm.integration, tm.fluid, tm.coupling, tm.sampling, 0.0};
  const double counted =
      tm.pairs + tm.walls + tm.neighbors + tm.integration + tm.fluid + tm.coupling + tm.sampling;
  r.split.other = std::max(0.0, r.wall_seconds - counted);

  const double particle_steps = static_cast<double>(r.n_particles) * static_cast<double>(r.steps);
  r.particle_steps_per_second = r.wall_seconds > 0 ? particle_steps / r.wall_seconds : 0.0;
  r.per_thread = r.particle_steps_per_second / (r.threads * r.ranks);
  const double strain = static_cast<double>(r.steps) * r.dt * r.shear_rate;
  r.seconds_per_particle_strain = r.wall_seconds / (static_cast<double>(r.n_particles) * strain);

  // A benchmark of a broken state is no benchmark: finite numbers, overlaps well below 5% of the
  // smaller radius (the Hooke contacts here stay near 1e-4).
  bool sane = std::isfinite(r.shear_stress) && std::isfinite(r.contacts_per_particle) && r.max_overlap < 0.05;
  for (std::size_t i = 0; i < sim.particles().owned() && sane; ++i)
    sane = std::isfinite(sim.particles().x[i]) && std::isfinite(sim.particles().vx[i]);
  sane = !comm.any(!sane);
  if (!sane) {
    if (sys.c.lees_edwards()) {
      // Lees-Edwards is new in the engine: refuse to print a number for a state that went wrong.
      r.available = false;
      r.reason = fmt::format("the Lees-Edwards run failed its sanity check (max overlap {:.3g} of the smaller radius, "
                             "shear stress {:.3g} Pa)",
                             r.max_overlap, r.shear_stress);
    } else {
      r.warnings.push_back(fmt::format("physics check failed: max overlap {:.3g} of the smaller radius, shear stress "
                                       "{:.3g} Pa; the throughput is not meaningful",
                                       r.max_overlap, r.shear_stress));
    }
  }
  // A speed measured with more threads than CPUs says more about the waits than about the code.
  if (const std::string w = oversubscription_warning(r.threads, usable_cpus()); !w.empty()) r.warnings.push_back(w);
  return r;
}

nlohmann::json to_json(const BenchResult& r) {
  nlohmann::json j;
  j["name"] = r.name;
  j["available"] = r.available;
  if (!r.available) {
    j["reason"] = r.reason;
    return j;
  }
  j["n_particles"] = r.n_particles;
  j["threads"] = r.threads;
  j["pair_lanes"] = packed_pair_lanes();  // the packed pair kernel's width (SLURRY_SIMD)
  j["ranks"] = r.ranks;
  j["steps"] = r.steps;
  j["pre_steps"] = r.pre_steps;
  j["time_step"] = r.dt;
  j["shear_rate"] = r.shear_rate;
  j["wall_seconds"] = r.wall_seconds;
  j["particle_steps_per_second"] = r.particle_steps_per_second;
  j["particle_steps_per_second_per_thread"] = r.per_thread;
  j["seconds_per_particle_strain"] = r.seconds_per_particle_strain;
  const Split& s = r.split;
  j["split"] = {{"pairs", s.pairs},       {"walls", s.walls},     {"neighbors", s.neighbors},
                {"integration", s.integration}, {"fluid", s.fluid}, {"coupling", s.coupling},
                {"output", s.output},     {"other", s.other}};
  j["contacts_per_particle"] = r.contacts_per_particle;
  j["shear_stress"] = r.shear_stress;
  j["shear_stress_by_contribution"] = {
      {"contact", r.shear_contact}, {"repulsion", r.shear_repulsion}, {"lubrication", r.shear_lubrication}};
  j["wall_top_shear_stress"] = r.wall_top_shear;
  j["samples"] = r.samples;
  j["max_overlap"] = r.max_overlap;
  j["neighbor_builds"] = r.neighbor_builds;
  j["pair_list_size"] = r.pair_list_size;
  j["memory"] = {{"rss_before_build", r.rss_before},
                 {"rss_after_build", r.rss_after},
                 {"peak_rss", r.peak},
                 {"bytes_per_particle", r.bytes_per_particle}};
  j["packing_seconds"] = r.packing_seconds;
  j["warnings"] = r.warnings;
  return j;
}

void print_text(const BenchResult& r) {
  if (!r.available) {
    std::cout << fmt::format("{}: not available yet ({})\n\n", r.name, r.reason);
    return;
  }
  std::cout << fmt::format("{}: {}\n", r.name, r.description);
  std::cout << fmt::format("  {} particles, {}{} thread(s), {} timed steps after {} pre-shear steps (dt {:g} s, {:g} 1/s)\n",
                           r.n_particles, r.ranks > 1 ? fmt::format("{} ranks x ", r.ranks) : "", r.threads, r.steps, r.pre_steps, r.dt, r.shear_rate);
  std::cout << fmt::format("  throughput {:.3g} particle-steps/s ({:.3g} per thread); {:.3g} s per particle per strain; "
                           "{:.3g} s timed\n",
                           r.particle_steps_per_second, r.per_thread, r.seconds_per_particle_strain, r.wall_seconds);
  const Split& s = r.split;
  const double T = r.wall_seconds > 0 ? r.wall_seconds : 1.0;
  auto pct = [&](double x) { return 100.0 * x / T; };
  std::cout << fmt::format("  split: pairs {:.0f}%, walls {:.0f}%, neighbour build {:.0f}% ({} builds), integration "
                           "{:.0f}%, fluid {:.0f}%, coupling {:.0f}%, output {:.0f}%, other {:.0f}%\n",
                           pct(s.pairs), pct(s.walls), pct(s.neighbors), r.neighbor_builds, pct(s.integration),
                           pct(s.fluid), pct(s.coupling), pct(s.output), pct(s.other));
  std::cout << fmt::format("  physics ({} samples): {:.3g} contacts per particle; shear stress {:.4g} Pa (contact {:.4g}, "
                           "repulsion {:.4g}, lubrication {:.4g}); top wall {:.4g} Pa; max overlap {:.2g}\n",
                           r.samples, r.contacts_per_particle, r.shear_stress, r.shear_contact, r.shear_repulsion,
                           r.shear_lubrication, r.wall_top_shear, r.max_overlap);
  std::cout << fmt::format("  memory: {:.0f} bytes per particle ({:.1f} MB for the simulation), process RSS {:.1f} MB, "
                           "peak {:.1f} MB; {} listed pairs ({:.1f} per particle); packing took {:.1f} s (not timed)\n",
                           r.bytes_per_particle, (r.rss_after - r.rss_before) / 1e6, r.rss_after / 1e6, r.peak / 1e6,
                           r.pair_list_size, static_cast<double>(r.pair_list_size) / static_cast<double>(r.n_particles),
                           r.packing_seconds);
  for (const auto& w : r.warnings) std::cout << "  WARNING: " << w << "\n";
  std::cout << "\n";
}

std::vector<bench::BenchSystem> select(const std::vector<bench::BenchSystem>& all, const std::vector<std::string>& names) {
  std::vector<bench::BenchSystem> out;
  if (names.empty()) {
    for (const auto& s : all)
      if (!s.only_when_named) out.push_back(s);
    return out;
  }
  for (const auto& n : names) {
    bool found = false;
    for (const auto& s : all)
      // "suspension" alone selects both Debye-length variants.
      if (s.name == n || (n == "suspension" && s.name.rfind("suspension-d", 0) == 0)) {
        out.push_back(s);
        found = true;
      }
    if (!found) {
      std::string list;
      for (const auto& s : all) list += (list.empty() ? "" : ", ") + s.name;
      throw InputError("bench NAME", "\"" + n + "\"", "expected one of " + list + " (or \"suspension\" for both variants)");
    }
  }
  return out;
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  auto* cmd = app.add_subcommand("bench", "throughput (particle-steps per second) of the standard benchmark systems");
  cmd->add_option("names", o->names,
                  "systems to run: granular, suspension-le, suspension-le-stokes, suspension-d0.05, suspension-d0.005 (or "
                  "suspension), cfd-dem, cfd-dem-table1 (default: all but cfd-dem-table1)");
  cmd->add_flag("--quick", o->quick, "short schedules (the whole set in under a minute on 2 cores)");
  cmd->add_flag("--json", o->json, "machine-readable output (one object per system in a list, or one object)");
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: OMP_NUM_THREADS, else all the CPUs this process can use)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--steps", o->steps, "timed steps (overrides the system's schedule)")->check(CLI::Range(1, 1000000000));
  cmd->add_option("--pre-steps", o->pre_steps, "untimed pre-shear steps (overrides the system's schedule)")
      ->check(CLI::Range(0, 1000000000));
  cmd->add_option("--particles", o->particles,
                  "particle count (the cube is scaled at fixed phi; for the linear-cost check, e.g. 1e4, 1e5, 1e6)")
      ->check(CLI::Range(100.0, 1e9));
  cmd->add_option("--packing-cache", o->packing_cache,
                  "folder for the generated packings: read from it if there, written to it otherwise (not timed "
                  "either way; for repeated runs at large --particles)");
  // For bench/compare/run: writes the system's initial packing as a LAMMPS data file (and FILE.vars)
  // and exits without benchmarking.
  cmd->add_option("--write-lammps", o->write_lammps, "")->group("");
  cmd->callback([o] {
    // Several MPI ranks: each runs its brick of every system; rank 0 reports.
    const Comm& comm = Comm::world();
    if (!comm.root()) std::cout.setstate(std::ios::failbit);
    // By default OMP_NUM_THREADS, else the CPUs this process can use (fewer than the cores where a
    // container or batch system sets a CPU quota: core/cpu_budget.hpp).
    if (o->threads > 0) omp_set_num_threads(o->threads);
    else if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(usable_cpus());
    const std::size_t n = o->particles > 0 ? o->particles : bench::kReferenceParticles;
    const auto systems = select(bench::standard_systems(n), o->names);
    if (!o->write_lammps.empty()) {
      if (systems.size() != 1 || !systems[0].available)
        throw InputError("--write-lammps", o->write_lammps, "expected exactly one available system NAME");
      const Packing pk = Simulation::make_packing(systems[0].c);
      bench::write_lammps_data(systems[0].c, pk, o->write_lammps);
      std::cerr << fmt::format("wrote {} ({} particles) and {}.vars\n", o->write_lammps, pk.position.size(),
                               o->write_lammps);
      return;
    }
    if (!o->json)
      std::cout << fmt::format("slurry bench: {}{} thread(s) of {} usable CPUs{}; pair kernel {} lanes ({})\n\n",
                               comm.distributed() ? fmt::format("{} MPI ranks x ", comm.size()) : "", omp_get_max_threads(),
                               usable_cpus(), o->quick ? ", quick schedules" : "", packed_pair_lanes(),
                               packed_pair_lanes() == 8 ? "AVX-512" : packed_pair_lanes() == 4 ? "AVX2" : "SSE2");
    auto list = nlohmann::json::array();
    for (const auto& s : systems) {
      if (s.available && comm.root()) std::cerr << "bench: " << s.name << " ...\n";
      const BenchResult r = run_system(s, *o);
      if (o->json) list.push_back(to_json(r));
      else {
        print_text(r);
        std::cout.flush();
      }
    }
    if (o->json) std::cout << (list.size() == 1 ? list[0] : list).dump(2) << "\n";
  });
}

}  // namespace slurry
