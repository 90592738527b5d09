// `slurry bench`: the standard systems are the ones issue 7 names, and the binary's --json
// output parses and carries the keys users' scripts read. No timing assertions (DESIGN.md §4:
// benchmarks measure; tests don't time).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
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
  ASSERT_EQ(all.size(), 7u);
  for (std::size_t k : {all.size() - 2, all.size() - 1}) {  // cfd-dem, cfd-dem-table1: the resolved model
    EXPECT_TRUE(all[k].available);
    EXPECT_EQ(all[k].c.fluid.model, "resolved");
  }
  // The whole Table I cell (examples/paper/table1.toml): 0.23 x 0.23 x 1 mm, 7 x 7 x 33 cells.
  EXPECT_EQ(all.back().name, "cfd-dem-table1");
  EXPECT_DOUBLE_EQ(all.back().c.domain.size.z, 1e-3);
  EXPECT_EQ(all.back().c.domain.cells[2], 33);
}

TEST(BenchSystems, StokesTwinIsSuspensionLeWithoutLubricationAndWithStokesDrag) {
  const Case le = bench::suspension_le_case(), st = bench::suspension_le_stokes_case();
  EXPECT_EQ(st.fluid.drag, "stokes");
  EXPECT_EQ(le.fluid.drag, "di-felice");
  EXPECT_FALSE(st.lubrication.enabled);
  // Otherwise the same case: the same particles, box, flow and contact model.
  Case same = st;
  same.run.name = le.run.name;
  same.fluid.drag = le.fluid.drag;
  same.lubrication.enabled = true;
  EXPECT_EQ(to_toml(same), to_toml(le));
  const auto all = bench::standard_systems();
  const auto it = std::find_if(all.begin(), all.end(), [](const auto& s) { return s.name == "suspension-le-stokes"; });
  ASSERT_NE(it, all.end());
  const auto ref = std::find_if(all.begin(), all.end(), [](const auto& s) { return s.name == "suspension-le"; });
  EXPECT_EQ(it->full.pre_steps, ref->full.pre_steps);
  EXPECT_EQ(it->full.steps, ref->full.steps);
  EXPECT_EQ(it->quick.pre_steps, ref->quick.pre_steps);
  EXPECT_EQ(it->quick.steps, ref->quick.steps);
}

// bench/compare/suspension-le-stokes.case.toml is the benchmark system as a case file (the
// physics check's time series in docs/performance.md): the same case apart from the run's
// length, output and sampling, hence the same packing.
TEST(BenchSystems, StokesTwinCaseFileIsTheBenchmarkCase) {
  Case f = load_case(std::string(SLURRY_SOURCE_DIR) + "/bench/compare/suspension-le-stokes.case.toml", {});
  const Case b = bench::suspension_le_stokes_case();
  f.run.output = b.run.output;
  f.run.strain = b.run.strain;
  f.run.average_from = b.run.average_from;
  f.output = b.output;
  EXPECT_EQ(to_toml(f), to_toml(b));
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

// The Stokes twin's variables: fix langevin's damp = m/(6 pi eta a) of species 1 and the scale
// of species 2 (damp_2/damp_1, = (7/5)^2 for equal densities); Lees-Edwards velocities in LAMMPS'
// frame, gamma-dot (z - zlo).
TEST(BenchCommand, WritesTheStokesTwinsVariables) {
  const fs::path dir = fs::temp_directory_path() / "slurry_test_bench_stokes";
  fs::create_directories(dir);
  const fs::path data = dir / "suspension-le-stokes.data";
  ASSERT_EQ(run_binary("bench suspension-le-stokes --write-lammps " + data.string()).status, 0);
  fs::path vars = data;
  vars += ".vars";
  std::ifstream in(vars);
  std::map<std::string, double> v;
  std::string word, name, equal;
  double value;
  while (in >> word) {
    if (word != "variable") {
      in.ignore(1 << 20, '\n');
      continue;
    }
    in >> name >> equal >> value;
    v[name] = value;
  }
  const Case c = bench::suspension_le_stokes_case();
  const InteractionModel m = make_interaction_model(c);
  for (int s = 0; s < 2; ++s)
    EXPECT_NEAR(v.at("stokes_damp_" + std::to_string(s + 1)),
                m.species[s].mass / (6 * M_PI * c.fluid.viscosity * m.species[s].radius),
                1e-12 * v.at("stokes_damp_1"));
  EXPECT_DOUBLE_EQ(v.at("stokes_scale_1"), 1.0);
  EXPECT_NEAR(v.at("stokes_scale_2"), 1.96, 1e-12);
  // Velocities: every particle on gamma-dot (z - zlo) (the box is centred on 0).
  std::ifstream d(data);
  std::string line;
  std::map<long, double> z, vx;
  int section = 0;
  while (std::getline(d, line)) {
    if (line.rfind("Atoms", 0) == 0) section = 1;
    else if (line.rfind("Velocities", 0) == 0) section = 2;
    else if (!line.empty() && section > 0) {
      std::istringstream ls(line);
      long id;
      double a, b, cc, x, y, zz;
      if (section == 1 && ls >> id >> a >> b >> cc >> x >> y >> zz) z[id] = zz;
      if (section == 2 && ls >> id >> x) vx[id] = x;
    }
  }
  ASSERT_EQ(z.size(), 4000u);
  ASSERT_EQ(vx.size(), 4000u);
  const double L = c.domain.size.z, rate = c.nominal_shear_rate();
  for (const auto& [id, zz] : z) ASSERT_NEAR(vx[id], rate * (zz + 0.5 * L), 1e-12 * rate * L) << id;
  fs::remove_all(dir);
}
