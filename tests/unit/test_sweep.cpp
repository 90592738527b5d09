// Sweeps: parsing, product/zip expansion and run names; bad input refused through the real
// binary (exit 2, nothing written); a real two-run sweep, its sweep.csv, a rerun that skips
// both, a failed run recorded, and SIGINT passed to the runs.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "slurry/campaign/sweep.hpp"
#include "slurry/core/error.hpp"
#include "support/run_binary.hpp"

using namespace slurry;
namespace fs = std::filesystem;

extern char** environ;

namespace {

// A case that runs in about a second (a few hundred steps of ~150 particles).
const char* kTinyBase =
    "[base.run]\nstrain = 0.01\naverage_from = 0.0\n"
    "[base.domain]\nsize = [\"60 um\", \"60 um\", \"100 um\"]\ncells = [1, 1, 5]\nshear_rate = \"3000 1/s\"\n"
    "[base.particles]\nvolume_fraction = 0.3\n"
    "[base.output]\nprofiles = false\n";

// A scratch folder of this test process, removed at the end unless the test failed.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("slurry_sweep_" + name + "_" + std::to_string(getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    if (!::testing::Test::HasFailure()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  operator const fs::path&() const { return path_; }
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
};

fs::path write(const fs::path& file, const std::string& text) {
  std::ofstream(file) << text;
  return file;
}

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

using test::Outcome;
using test::run_slurry;

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(Sweep, ProductExpansionAndNames) {
  const SweepSpec spec = parse_sweep_text(std::string(kTinyBase) +
                                              "[sweep]\n\"particles.volume_fraction\" = [0.30, 0.35]\n"
                                              "\"particles.friction\" = [0, 1.0]\n",
                                          "/somewhere/phi_mu.toml");
  EXPECT_EQ(spec.output, "out/phi_mu");
  EXPECT_FALSE(spec.zip);
  ASSERT_EQ(spec.axes.size(), 2u);
  EXPECT_EQ(spec.axes[0].key, "particles.volume_fraction");  // the file's order, not alphabetical
  EXPECT_EQ(spec.axes[1].key, "particles.friction");
  const auto runs = expand_sweep(spec);
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].name, "phi0.3_mu0");
  EXPECT_EQ(runs[1].name, "phi0.3_mu1");
  EXPECT_EQ(runs[2].name, "phi0.35_mu0");
  EXPECT_EQ(runs[3].name, "phi0.35_mu1");
  EXPECT_EQ(runs[3].overrides[0], "particles.volume_fraction=0.35");
  EXPECT_EQ(runs[3].overrides[1], "particles.friction=1.0");
  EXPECT_DOUBLE_EQ(runs[2].c.particles.volume_fraction, 0.35);
  EXPECT_DOUBLE_EQ(runs[2].c.particles.friction, 0.0);
  EXPECT_DOUBLE_EQ(runs[2].c.run.strain, 0.01);  // from [base]
  EXPECT_EQ(runs[2].c.run.name, "phi0.35_mu0");
}

TEST(Sweep, ZipNestedKeysAndLabels) {
  // Dotted keys written three ways; mode = "zip" pairs the lists.
  const SweepSpec spec = parse_sweep_text(std::string(kTinyBase) +
                                              "[sweep]\nmode = \"zip\"\n"
                                              "fluid.model = [\"prescribed\", \"none\"]\n"
                                              "\"lubrication.enabled\" = [false, true]\n"
                                              "[sweep.domain]\nshear_rate = [\"3000 1/s\", 2500]\n"
                                              "[sweep.particles]\nradii = [[\"5 um\", \"7 um\"], [\"6 um\", \"8 um\"]]\n",
                                          "z.toml");
  EXPECT_TRUE(spec.zip);
  const auto runs = expand_sweep(spec);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].name, "fluid-prescribed_lub-off_gd3000_1_s_a5um-7um");
  EXPECT_EQ(runs[1].name, "fluid-none_lub-on_gd2500_a6um-8um");
  EXPECT_EQ(runs[1].c.fluid.model, "none");
  EXPECT_TRUE(runs[1].c.lubrication.enabled);
  EXPECT_DOUBLE_EQ(runs[1].c.domain.shear_rate, 2500);
  EXPECT_DOUBLE_EQ(runs[1].c.particles.radii[1], 8e-6);
  EXPECT_EQ(runs[0].overrides[3], "particles.radii=[\"5 um\", \"7 um\"]");

  // Two keys with the same last part are named by the whole key.
  const SweepSpec clash = parse_sweep_text(std::string(kTinyBase) +
                                               "[sweep]\n\"lubrication.walls\" = [true]\n\"repulsion.walls\" = [false]\n",
                                           "c.toml");
  EXPECT_EQ(expand_sweep(clash)[0].name, "lubrication-walls-on_repulsion-walls-off");
}

TEST(Sweep, RefusesBadSweepFiles) {
  const auto refused = [](const std::string& text, const std::string& key, const std::string& allowed) {
    try {
      expand_sweep(parse_sweep_text(text, "bad.toml"));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(allowed), std::string::npos) << e.what();
    }
  };
  const std::string b = kTinyBase;
  refused(b + "[sweep]\nmode = \"zip\"\n\"particles.friction\" = [0, 1]\n\"run.seed\" = [1, 2, 3]\n", "run.seed",
          "every list needs as many values");
  refused(b + "[sweep]\nmode = \"zigzag\"\n\"particles.friction\" = [0]\n", "mode", "\"zip\"");
  refused(b + "[sweep]\n\"particles.friction\" = 0.5\n", "particles.friction", "expected a list");
  refused(b + "[sweep]\n\"particles.friction\" = []\n", "particles.friction", "at least one value");
  refused(b + "[sweep]\n\"particles.friction\" = [0.5, 0.5]\n", "mu0.5", "appears twice");
  refused(b + "[sweep]\n\"run.output\" = [\"a\"]\n", "run.output", "not sweepable");
  refused(b + "[sweep]\n\"particles.frction\" = [0.5]\n", "particles.frction", "unknown key");
  refused(b + "[sweep]\n\"particles.volume_fraction\" = [0.3, 0.8]\n", "particles.volume_fraction = 0.8",
          "0 < phi < 0.74 (sweep run phi0.8");
  refused(b + "[sweep]\n\"particles.time_step\" = [1e-9, 5e-8]\n", "particles.time_step", "critical time step");
  refused(b + "[sweep]\n\"particles.friction\" = [{ a = 1 }]\n", "particles.friction[0]", "expected a number");
  refused("extra = 1\n" + b + "[sweep]\n\"particles.friction\" = [0]\n", "extra", "unknown top-level key");
  refused("[sweep]\n\"particles.friction\" = [0]\n", "base", "base = \"case.toml\"");
  refused("base = \"nowhere.toml\"\n[sweep]\n\"particles.friction\" = [0]\n", "base", "no such case file");
  refused(b + "[base.fluid]\nviscosity = -1\n[sweep]\n\"run.seed\" = [1]\n", "fluid.viscosity",
          "the sweep's [base] table");
  refused(b + "[sweep\n", "bad.toml", "not valid TOML");
}

TEST(Sweep, RunStateFromTheFolder) {
  const ScratchDir d("state");
  const auto runs = expand_sweep(parse_sweep_text(std::string(kTinyBase) + "[sweep]\n\"particles.friction\" = [0, 1]\n", "s.toml"));
  Case c = runs[0].c;
  c.run.output = (d / "r").string();
  EXPECT_EQ(run_state(d / "r", c), RunState::New);
  fs::create_directories(d / "r");
  write(d / "r" / "case.toml", to_toml(c));
  EXPECT_EQ(run_state(d / "r", c), RunState::New);  // a case.toml alone is nothing to keep
  write(d / "r" / "checkpoint.h5", "x");
  EXPECT_EQ(run_state(d / "r", c), RunState::Partial);
  write(d / "r" / "summary.json", "{}");
  EXPECT_EQ(run_state(d / "r", c), RunState::Done);
  Case moved = c;
  moved.run.output = "elsewhere";  // the folder may move, checkpoints and VTK frames change: not a difference
  moved.output.checkpoint_every = 0.5;
  moved.output.vtk = true;
  EXPECT_EQ(run_state(d / "r", moved), RunState::Done);
  std::string diff;
  Case other = runs[1].c;
  other.run.name = c.run.name;
  EXPECT_EQ(run_state(d / "r", other, &diff), RunState::Changed);
  EXPECT_NE(diff.find("particles.friction"), std::string::npos) << diff;
  // A longer run.strain, nothing else: the finished run continues from its checkpoint.
  Case longer = c;
  longer.run.strain = 2 * c.run.strain;
  EXPECT_EQ(run_state(d / "r", longer), RunState::Extend);
  Case shorter = c;
  shorter.run.strain = 0.5 * c.run.strain;  // the checkpoint is beyond it: a different run
  EXPECT_EQ(run_state(d / "r", shorter), RunState::Changed);
  // ... and with it the averaging window may move to the old end or later (a new window wholly
  // after the old run), not into the old run (its samples cannot be taken out of the sums).
  Case later_window = longer;
  later_window.run.average_from = c.run.strain;
  EXPECT_EQ(run_state(d / "r", later_window), RunState::Extend);
  Case earlier_window = longer;
  earlier_window.run.average_from = 0.5 * c.run.strain;
  ASSERT_NE(earlier_window.run.average_from, c.run.average_from);
  EXPECT_EQ(run_state(d / "r", earlier_window), RunState::Changed);
  Case window_only = c;
  window_only.run.average_from = 0.5 * c.run.strain;  // the same length, another window: another run
  EXPECT_EQ(run_state(d / "r", window_only), RunState::Changed);
  Case longer_other = other;
  longer_other.run.strain = 2 * c.run.strain;  // a longer window of another case is still another case
  EXPECT_EQ(run_state(d / "r", longer_other), RunState::Changed);
  fs::remove(d / "r" / "checkpoint.h5");  // nothing to continue from
  EXPECT_EQ(run_state(d / "r", longer), RunState::Changed);
}

TEST(Sweep, CsvColumns) {
  const SweepSpec spec = parse_sweep_text(std::string(kTinyBase) +
                                              "[sweep]\n\"particles.radii\" = [[\"5 um\", \"7 um\"]]\n\"fluid.model\" = [\"none\"]\n",
                                          "s.toml");
  const auto runs = expand_sweep(spec);
  SweepRow row;
  row.run = &runs[0];
  row.status = "done";
  row.exit_code = 0;
  row.summary = nlohmann::json::parse(R"({"eta_r": 2.5, "eta_r_err": null, "contributions": {"fluid": 1.5, "contact": 1.0},
      "contributions_err": {"fluid": 0.01}, "eta_r_wall": 2.4, "phi": 0.3, "n_particles": 150, "h_bar": null,
      "rate_ratio": null, "wall_seconds": 1.25})");
  const std::string csv = sweep_csv(spec.axes, {row});
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  std::getline(in, line);
  EXPECT_EQ(header,
            "name,particles.radii,fluid.model,status,exit_code,eta_r,eta_r_err,eta_fluid,eta_fluid_err,eta_lubrication,"
            "eta_lubrication_err,eta_contact,eta_contact_err,eta_repulsion,eta_repulsion_err,eta_r_wall,eta_r_wall_err,"
            "eta_r_wall_bottom,eta_r_wall_bottom_err,eta_r_field,eta_r_field_err,eta_r_first_half,eta_r_first_half_err,"
            "eta_r_second_half,eta_r_second_half_err,h_bar,lubrication_alternation,rate_ratio,phi,n_particles,wall_seconds,dir");
  EXPECT_EQ(line, "a5um-7um_fluid-none,\"[\"\"5 um\"\", \"\"7 um\"\"]\",none,done,0,2.5,,1.5,0.01,,,1,,,,2.4,,,,,,,,,,,,,0.3,150,1.25,"
                  "runs/a5um-7um_fluid-none");
}

TEST(Sweep, BadInputThroughTheBinaryWritesNothing) {
  const ScratchDir d("bad");
  const fs::path out = d / "out";
  const fs::path f = write(d / "bad.toml", std::string(kTinyBase) + "[sweep]\n\"particles.volume_fraction\" = [0.3, 0.9]\n");
  Outcome o = run_slurry("sweep " + f.string() + " --out " + out.string());
  EXPECT_EQ(o.status, 2) << o.output;
  EXPECT_NE(o.output.find("particles.volume_fraction = 0.9"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("0 < phi < 0.74"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists("out/bad"));
  const fs::path g = write(d / "key.toml", std::string(kTinyBase) + "[sweep]\n\"particles.frction\" = [0.5]\n");
  o = run_slurry("sweep " + g.string() + " --out " + out.string() + " --dry-run");
  EXPECT_EQ(o.status, 2) << o.output;
  EXPECT_NE(o.output.find("particles.frction = 0.5: unknown key"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(out));
  o = run_slurry("sweep " + (d / "missing.toml").string());
  EXPECT_EQ(o.status, 2) << o.output;
}

TEST(Sweep, RunsResumesAndRecordsFailures) {
  const ScratchDir d("real");
  const fs::path out = d / "out";
  const fs::path f = write(d / "two.toml", std::string(kTinyBase) + "[sweep]\n\"particles.friction\" = [0, 1]\n");
  const std::string cmd = "sweep " + f.string() + " --out " + out.string() + " --jobs 2";

  Outcome o = run_slurry(cmd + " --dry-run");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_EQ(count(o.output, " new "), 2) << o.output;
  EXPECT_FALSE(fs::exists(out));

  o = run_slurry(cmd);
  ASSERT_EQ(o.status, 0) << o.output;
  for (const char* name : {"mu0", "mu1"}) {
    EXPECT_TRUE(fs::exists(out / "runs" / name / "summary.json")) << o.output;
    EXPECT_TRUE(fs::exists(out / "runs" / name / "case.toml"));
    EXPECT_NE(read(out / "runs" / name / "sweep.log").find("done"), std::string::npos);
  }
  std::istringstream csv(read(out / "sweep.csv"));
  std::vector<std::string> lines;
  for (std::string l; std::getline(csv, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 3u) << read(out / "sweep.csv");
  EXPECT_EQ(lines[0].rfind("name,particles.friction,status,exit_code,eta_r,", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("mu0,0,done,0,", 0), 0u) << lines[1];
  EXPECT_NE(o.output.find("[2/2]"), std::string::npos) << o.output;
  EXPECT_EQ(lines[2].rfind("mu1,1,done,0,", 0), 0u) << lines[2];

  // The rerun skips both: nothing is rewritten.
  const auto stamp = fs::last_write_time(out / "runs" / "mu0" / "summary.json");
  o = run_slurry(cmd);
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_EQ(count(o.output, "skipped"), 3) << o.output;  // two runs, and the closing line
  EXPECT_EQ(fs::last_write_time(out / "runs" / "mu0" / "summary.json"), stamp);
  o = run_slurry(cmd + " --dry-run");
  EXPECT_EQ(count(o.output, " done "), 2) << o.output;

  // The same folder with a different base case is refused before anything runs.
  const fs::path g = write(d / "other.toml", std::string(kTinyBase) + "[base.fluid]\nviscosity = 2e-3\n"
                                                                      "[sweep]\n\"particles.friction\" = [0, 1]\n");
  o = run_slurry("sweep " + g.string() + " --out " + out.string());
  EXPECT_EQ(o.status, 2) << o.output;
  EXPECT_NE(o.output.find("fluid.viscosity"), std::string::npos) << o.output;
  EXPECT_EQ(fs::last_write_time(out / "runs" / "mu0" / "summary.json"), stamp);

  // A run that passes validation but fails at run time (its packing file does not exist) is
  // recorded; the others go on; the sweep's exit status says so.
  const fs::path h = write(d / "fail.toml", std::string(kTinyBase) + "[sweep]\n\"run.packing\" = [\"generate\", \"" +
                                                (d / "no_such_packing.txt").string() + "\"]\n");
  const fs::path out2 = d / "out2";
  o = run_slurry("sweep " + h.string() + " --out " + out2.string() + " --jobs 1");
  EXPECT_EQ(o.status, 3) << o.output;
  EXPECT_NE(o.output.find("1 of 2 runs failed"), std::string::npos) << o.output;
  const std::string table = read(out2 / "sweep.csv");
  EXPECT_NE(table.find("packing-generate,generate,done,0,"), std::string::npos) << table;
  EXPECT_NE(table.find(",failed,2,"), std::string::npos) << table;
  const std::string log = read(out2 / "runs" / "packing-no_such_packing" / "sweep.log");
  EXPECT_NE(log.find("exit status 2"), std::string::npos) << log;
  EXPECT_NE(log.find("run.packing"), std::string::npos) << log;  // the run's stderr tail
}

TEST(Sweep, InterruptPassesTheSignalToTheRuns) {
  const ScratchDir d("signal");
  const fs::path out = d / "out";
  // Long enough not to finish before the signal.
  std::string base = kTinyBase;
  base.replace(base.find("strain = 0.01"), 13, "strain = 5.0");
  const fs::path f = write(d / "long.toml", base + "[sweep]\n\"particles.friction\" = [0, 1]\n");
  const std::string log = (d / "sweep.out").string();
  std::vector<std::string> args = {SLURRY_BINARY, "sweep", f.string(), "--out", out.string(), "--jobs", "2"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, SLURRY_BINARY, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  // Wait until both runs have started, then interrupt.
  for (int k = 0; k < 200 && count(read(log), "started") < 2; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(pid, SIGINT);
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st)) << read(log);
  EXPECT_EQ(WEXITSTATUS(st), 128 + SIGINT) << read(log);
  const std::string table = read(out / "sweep.csv");
  EXPECT_EQ(count(table, ",interrupted,"), 2) << table << read(log);
  EXPECT_FALSE(fs::exists(out / "runs" / "mu0" / "summary.json"));
  // The dry run of the same command shows what a rerun would do: continue both from their
  // checkpoints (where this slurry run writes one on SIGINT).
  const Outcome o = run_slurry("sweep " + f.string() + " --out " + out.string() + " --dry-run");
  EXPECT_EQ(o.status, 0) << o.output;
  // (A run interrupted before its loop began has no checkpoint and starts anew: on a slow or
  // loaded machine, e.g. under ASan, the signal can come that early for one of them.)
  int with_checkpoint = 0;
  for (const char* r : {"mu0", "mu1"}) with_checkpoint += fs::exists(out / "runs" / r / "checkpoint.h5") ? 1 : 0;
  EXPECT_EQ(count(o.output, " partial "), with_checkpoint) << o.output;
}

TEST(Sweep, ResumesAPartialRunWithRestart) {
  if (run_slurry("run --help").output.find("--stop-after-steps") == std::string::npos)
    GTEST_SKIP() << "this slurry run has no --stop-after-steps/--restart";
  const ScratchDir d("resume");
  const fs::path out = d / "out";
  const fs::path f = write(d / "one.toml", std::string(kTinyBase) + "[sweep]\n\"particles.friction\" = [0, 1]\n");
  // mu0 stopped part way (as by a signal): case.toml and checkpoint.h5, no summary.json.
  auto runs = expand_sweep(parse_sweep_file(f));
  const fs::path dir = out / "runs" / "mu0";
  runs[0].c.run.output = dir.string();
  const fs::path case_file = write(d / "mu0.toml", to_toml(runs[0].c));
  Outcome o = run_slurry("run " + case_file.string() + " --out " + dir.string() + " --quiet --threads 1 --stop-after-steps 50");
  ASSERT_EQ(o.status, 143) << o.output;
  ASSERT_TRUE(fs::exists(dir / "checkpoint.h5")) << o.output;
  ASSERT_FALSE(fs::exists(dir / "summary.json"));

  const std::string cmd = "sweep " + f.string() + " --out " + out.string();
  o = run_slurry(cmd + " --dry-run");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_EQ(count(o.output, " partial "), 1) << o.output;
  EXPECT_EQ(count(o.output, " new "), 1) << o.output;
  o = run_slurry(cmd);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("mu0: started (resuming)"), std::string::npos) << o.output;
  EXPECT_NE(read(dir / "sweep.log").find("--restart"), std::string::npos) << read(dir / "sweep.log");
  EXPECT_TRUE(fs::exists(dir / "summary.json"));
  EXPECT_EQ(read(out / "runs" / "mu1" / "sweep.log").find("--restart"), std::string::npos);
}

// A finished sweep asked for a longer run.strain continues each run from its end checkpoint,
// and the result is the uninterrupted longer run's (same thread count: bit-identical).
TEST(Sweep, ExtendsFinishedRunsToALongerStrain) {
  if (run_slurry("run --help").output.find("--restart") == std::string::npos)
    GTEST_SKIP() << "this slurry run has no --restart";
  const ScratchDir d("extend");
  const fs::path out = d / "out";
  // Samples every 0.005 strain: the short run's last sample (its end, 0.01) is a regular sample of
  // the longer run too (a run's end is always sampled; ending elsewhere adds that one sample).
  const std::string every = "every = 0.005\n";
  const fs::path shorter = write(d / "short.toml", std::string(kTinyBase) + every + "[sweep]\n\"particles.friction\" = [1]\n");
  std::string base = kTinyBase;
  base.replace(base.find("strain = 0.01"), 13, "strain = 0.02");
  const fs::path longer = write(d / "long.toml", base + every + "[sweep]\n\"particles.friction\" = [1]\n");
  Outcome o = run_slurry("sweep " + shorter.string() + " --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.output;
  o = run_slurry("sweep " + longer.string() + " --out " + out.string() + " --dry-run");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_EQ(count(o.output, " extend "), 1) << o.output;
  // An extension that fails (here: a damaged checkpoint) leaves the run partial, not done: the
  // shorter run's summary is kept aside, and a rerun retries the extension.
  const fs::path run_dir = out / "runs" / "mu1";
  const std::string good_checkpoint = read(run_dir / "checkpoint.h5");
  write(run_dir / "checkpoint.h5", "damaged");
  o = run_slurry("sweep " + longer.string() + " --out " + out.string());
  EXPECT_EQ(o.status, 3) << o.output;
  EXPECT_FALSE(fs::exists(run_dir / "summary.json"));
  EXPECT_TRUE(fs::exists(run_dir / "summary_strain_0.01.json")) << read(run_dir / "sweep.log");
  write(run_dir / "checkpoint.h5", good_checkpoint);
  o = run_slurry("sweep " + longer.string() + " --out " + out.string() + " --dry-run");
  EXPECT_EQ(count(o.output, " partial "), 1) << o.output;
  o = run_slurry("sweep " + longer.string() + " --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("mu1: started (resuming)"), std::string::npos) << o.output;
  // The same longer sweep from scratch in another folder.
  const fs::path fresh = d / "fresh";
  o = run_slurry("sweep " + longer.string() + " --out " + fresh.string());
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_EQ(read(out / "runs" / "mu1" / "timeseries.csv"), read(fresh / "runs" / "mu1" / "timeseries.csv"));
  const auto summary = [](const fs::path& p) { return nlohmann::json::parse(read(p / "runs" / "mu1" / "summary.json")); };
  EXPECT_EQ(summary(out)["eta_r"], summary(fresh)["eta_r"]);
  EXPECT_EQ(summary(out)["eta_r_err"], summary(fresh)["eta_r_err"]);
  EXPECT_NEAR(summary(out)["strain"].get<double>(), 0.02, 1e-4);  // whole steps of dt
}
