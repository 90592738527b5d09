// `slurry bench`: the standard systems are the ones issue 7 names, and the binary's --json
// output parses and carries the keys users' scripts read. No timing assertions (DESIGN.md §4:
// benchmarks measure; tests don't time).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include "slurry/app/bench_systems.hpp"
#include "slurry/interactions/interaction_model.hpp"
#include "slurry/particles/packing.hpp"

using namespace slurry;
namespace fs = std::filesystem;

namespace {

struct Output {
  int status = -1;
  std::string out;
};

// stdout only (stderr carries progress lines).
Output run_binary(const std::string& args) {
  const std::string cmd = std::string(SLURRY_BINARY) + " " + args + " 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  Output o;
  if (!pipe) return o;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) o.out.append(buf, n);
  const int st = pclose(pipe);
  o.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return o;
}

}  // namespace

TEST(BenchSystems, ReferenceCellIsTheIssuesCube) {
  EXPECT_NEAR(bench::cube_side_for(4000), 177.4e-6, 0.05e-6);
  const Case c = bench::granular_case();
  PackingRequest r;
  r.box = c.domain.size;
  r.radii = c.particles.radii;
  r.volume_shares = c.particles.volume_shares;
  r.volume_fraction = c.particles.volume_fraction;
  const auto counts = species_counts(r);
  ASSERT_EQ(counts.size(), 2u);
  EXPECT_EQ(counts[0], 2932u);
  EXPECT_EQ(counts[1], 1068u);
  EXPECT_EQ(c.fluid.model, "none");
  EXPECT_DOUBLE_EQ(c.particles.time_step, 1e-8);
  EXPECT_DOUBLE_EQ(c.nominal_shear_rate(), 500.0);
  EXPECT_DOUBLE_EQ(c.particles.friction, 1.0);
}

TEST(BenchSystems, LubricationCutoffsMatchTheLammpsTwin) {
  // Inner gap 0.01 (a_r + a_s), outer centre distance 1.25 (a_r + a_s), both as gaps over the
  // pair's mean radius; the model must accept them (h_max <= mean radius).
  const Case c = bench::suspension_le_case();
  EXPECT_TRUE(c.lees_edwards());
  const InteractionModel m = make_interaction_model(c);
  for (int r = 0; r < 2; ++r)
    for (int s = 0; s < 2; ++s) {
      const double sum = m.species[r].radius + m.species[s].radius;
      EXPECT_NEAR(m.pair[r][s].lub_h_min, 0.01 * sum, 1e-12 * sum);
      EXPECT_NEAR(m.pair[r][s].lub_h_max, 0.25 * sum, 1e-12 * sum);
    }
  EXPECT_NO_THROW(bench::suspension_case(0.005));
  EXPECT_NO_THROW(bench::suspension_case(0.05));
  const auto all = bench::standard_systems();
  ASSERT_EQ(all.size(), 6u);
  for (std::size_t k : {all.size() - 2, all.size() - 1}) {  // cfd-dem, cfd-dem-table1: the resolved model
    EXPECT_TRUE(all[k].available);
    EXPECT_EQ(all[k].c.fluid.model, "resolved");
  }
  // The whole Table I cell (examples/paper/table1.toml): 0.23 x 0.23 x 1 mm, 7 x 7 x 33 cells.
  EXPECT_EQ(all.back().name, "cfd-dem-table1");
  EXPECT_DOUBLE_EQ(all.back().c.domain.size.z, 1e-3);
  EXPECT_EQ(all.back().c.domain.cells[2], 33);
}

TEST(BenchCommand, JsonHasTheRequiredKeys) {
  const Output o = run_binary("bench granular --quick --json --steps 50 --threads 1");
  ASSERT_EQ(o.status, 0) << o.out;
  const nlohmann::json j = nlohmann::json::parse(o.out);  // one system: one object
  ASSERT_TRUE(j.is_object()) << o.out;
  for (const char* k : {"particle_steps_per_second", "seconds_per_particle_strain", "threads", "n_particles", "steps",
                        "split", "contacts_per_particle", "shear_stress"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_GT(j["particle_steps_per_second"].get<double>(), 0.0);
  EXPECT_GT(j["seconds_per_particle_strain"].get<double>(), 0.0);
  EXPECT_EQ(j["n_particles"].get<long>(), 4000);
  EXPECT_EQ(j["steps"].get<long>(), 50);
  EXPECT_EQ(j["threads"].get<int>(), 1);
  for (const char* k : {"pairs", "neighbors", "integration", "fluid", "coupling", "output"})
    EXPECT_TRUE(j["split"].contains(k)) << k;
}

TEST(BenchCommand, CfdDemRunsAndUnknownNameRefused) {
  const Output o = run_binary("bench cfd-dem --json --steps 10 --pre-steps 0 --threads 1");
  ASSERT_EQ(o.status, 0) << o.out;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_TRUE(j["available"].get<bool>());
  EXPECT_GT(j["particle_steps_per_second"].get<double>(), 0.0);
  EXPECT_EQ(run_binary("bench no-such-system").status, 2);
}

TEST(BenchCommand, WritesTheLammpsDataFile) {
  const fs::path dir = fs::temp_directory_path() / "slurry_test_bench";
  fs::create_directories(dir);
  const fs::path data = dir / "granular.data";
  const Output o = run_binary("bench granular --write-lammps " + data.string());
  ASSERT_EQ(o.status, 0);
  std::ifstream in(data);
  std::string line;
  bool atoms = false;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.find("4000 atoms") != std::string::npos) atoms = true;
    if (line.rfind("Atoms", 0) == 0) {
      std::getline(in, line);
      while (std::getline(in, line) && !line.empty()) ++rows;
    }
  }
  EXPECT_TRUE(atoms);
  EXPECT_EQ(rows, 4000);
  fs::path vars = data;
  vars += ".vars";
  EXPECT_TRUE(fs::exists(vars));
  fs::remove_all(dir);
}
