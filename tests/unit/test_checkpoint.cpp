// Checkpoint/restart (docs/checkpoint.md): a restored Simulation continues the same trajectory
// bit for bit; through the binary, a run stopped (by --stop-after-steps or by SIGTERM) and
// continued with --restart writes the same timeseries.csv and summary.json as an uninterrupted
// run; damaged or mismatched checkpoints are refused (exit status 2) and left as they were; a
// failed write never replaces a good checkpoint.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <csignal>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <span>
#include <sstream>
#include <string>
#include <thread>

#include "slurry/core/case.hpp"
#include "slurry/core/error.hpp"
#include "slurry/io/checkpoint.hpp"
#include "slurry/sim/run_checkpoint.hpp"
#include "slurry/sim/simulation.hpp"
#include "slurry/sim/simulation_checkpoint.hpp"
#include "support/run_binary.hpp"

using namespace slurry;
namespace fs = std::filesystem;

namespace {

// 38 particles between walls (or Lees-Edwards), a 1 x 1 x 6 fluid grid: milliseconds per run.
const std::vector<std::string> kTiny = {
    "run.strain=0.06",          "run.average_from=0.01",  "domain.size=[\"40 um\", \"40 um\", \"60 um\"]",
    "domain.cells=[1, 1, 6]",   "domain.shear_rate=3000", "fluid.model=prescribed",
    "particles.volume_fraction=0.3", "lubrication.enabled=true", "output.every=0.001",
    "output.checkpoint_every=0.01"};

Case tiny_case(const std::vector<std::string>& extra = {}) {
  std::vector<std::string> all = kTiny;
  all.insert(all.end(), extra.begin(), extra.end());
  return apply_overrides(Case{}, all);
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("slurry_ckpt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Index of the first entry where a and b differ, or -1 (EXPECT_EQ on whole vectors prints too much).
long first_difference(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size()) return 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) return static_cast<long>(i);
  return -1;
}

void expect_same_state(const Simulation& a, const Simulation& b) {
  const ParticleSet &p = a.particles(), &q = b.particles();
  ASSERT_EQ(p.size(), q.size());
  EXPECT_EQ(p.id, q.id);  // the same storage order
  EXPECT_EQ(first_difference(p.x, q.x), -1);
  EXPECT_EQ(first_difference(p.y, q.y), -1);
  EXPECT_EQ(first_difference(p.z, q.z), -1);
  EXPECT_EQ(first_difference(p.vx, q.vx), -1);
  EXPECT_EQ(first_difference(p.vy, q.vy), -1);
  EXPECT_EQ(first_difference(p.vz, q.vz), -1);
  EXPECT_EQ(first_difference(p.wx, q.wx), -1);
  EXPECT_EQ(first_difference(p.wy, q.wy), -1);
  EXPECT_EQ(first_difference(p.wz, q.wz), -1);
  EXPECT_EQ(first_difference(p.fx, q.fx), -1);
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(a.steps(), b.steps());
  EXPECT_EQ(a.neighbor_builds(), b.neighbor_builds());
}

// N steps uninterrupted against N/2, checkpoint, a fresh Simulation restored from it, N/2 more.
// Every 7th step is a sampled one (the tallies share the force pass), in both.
void check_restart_is_bit_identical(const Case& c, int half, const std::string& name) {
  const Packing pk = Simulation::make_packing(c);
  auto advance = [](Simulation& s, int from, int to) {
    for (int k = from; k < to; ++k) {
      if (k % 7 == 0) s.step_sampled();
      else s.step();
    }
  };
  Simulation whole(c, pk);
  advance(whole, 0, 2 * half);

  Simulation first(c, pk);
  advance(first, 0, half);
  const std::uint64_t builds_at_checkpoint = first.neighbor_builds();
  const fs::path file = temp_dir(name) / "state.h5";
  write_checkpoint_file(file, [&](CheckpointWriter& w) { save_simulation(w, first); });

  Hdf5File f = open_checkpoint_file(file);
  CheckpointReader r(f);
  Simulation second(c, checkpoint_packing(r));
  restore_simulation(r, second);
  expect_same_state(first, second);
  advance(second, half, 2 * half);
  expect_same_state(whole, second);
  EXPECT_GT(whole.neighbor_builds(), builds_at_checkpoint) << "no neighbour rebuild after the checkpoint";
  fs::remove_all(file.parent_path());
}

}  // namespace

TEST(CheckpointState, WallsPrescribedFlowIsBitIdentical) {
  check_restart_is_bit_identical(tiny_case({"particles.friction=0.5"}), 400, "walls");
}

TEST(CheckpointState, LeesEdwardsIsBitIdentical) {
  check_restart_is_bit_identical(tiny_case({"domain.boundary=lees-edwards", "repulsion.enabled=true",
                                            "repulsion.force=1e-9"}),
                                 400, "le");
}

TEST(CheckpointState, ResolvedFluidIsBitIdentical) {
  // 605: in the middle of a coupling interval (10 DEM steps per fluid step), and long enough for
  // a neighbour rebuild after the checkpoint (rebuilds are judged relative to the shear flow).
  const Case c = tiny_case({"fluid.model=resolved", "fluid.void_fraction_relaxation=10"});
  ASSERT_NE(std::lround(c.fluid.time_step / c.particles.time_step), 1);
  check_restart_is_bit_identical(c, 605, "resolved");
}

TEST(CheckpointState, CaseDifferencesNameTheKeys) {
  const std::string a = to_toml(tiny_case()), b = to_toml(tiny_case({"particles.friction=0.25", "run.strain=1"}));
  const auto d = case_differences(a, b, kRestartMayDiffer);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].find("particles.friction"), std::string::npos);
  EXPECT_TRUE(case_differences(a, a, {}).empty());
}

// A checkpoint written before a key existed (fluid.drag) lacks it: at its default the case is
// the same (a run can be continued with a newer slurry), at another value it differs.
TEST(CheckpointState, KeyNewerThanTheCheckpointCountsAtItsDefault) {
  std::string old = to_toml(tiny_case());
  const std::string line = "drag = \"di-felice\"\n";
  const auto at = old.find(line);
  ASSERT_NE(at, std::string::npos) << old;
  old.erase(at, line.size());
  EXPECT_TRUE(case_differences(old, to_toml(tiny_case()), kRestartMayDiffer).empty());
  const auto d = case_differences(old, to_toml(tiny_case({"fluid.drag=stokes"})), kRestartMayDiffer);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d[0].find("fluid.drag"), std::string::npos) << d[0];
}

// A failing write (here: the contents throw half-way) leaves the good checkpoint as it was and
// no temporary file; an unwritable place throws and creates nothing.
TEST(CheckpointFile, FailedWriteNeverReplacesAGoodCheckpoint) {
  const fs::path dir = temp_dir("atomic");
  const fs::path file = dir / "checkpoint.h5";
  write_checkpoint_file(file, [](CheckpointWriter& w) { w.value("answer", 42L); });
  const std::string good = read_text(file);
  EXPECT_THROW(write_checkpoint_file(file,
                                     [](CheckpointWriter& w) {
                                       w.array("big", std::vector<double>(1000, 1.0));
                                       throw std::runtime_error("injected failure");
                                     }),
               std::runtime_error);
  EXPECT_EQ(read_text(file), good);
  EXPECT_FALSE(fs::exists(dir / "checkpoint.h5.tmp"));
  Hdf5File f = open_checkpoint_file(file);
  EXPECT_EQ(f.attribute<std::int64_t>("/", "answer"), 42);

  EXPECT_THROW(write_checkpoint_file(dir / "no" / "such" / "dir" / "checkpoint.h5", [](CheckpointWriter&) {}),
               std::exception);
  EXPECT_FALSE(fs::exists(dir / "no"));
  fs::remove_all(dir);
}

TEST(CheckpointFile, OtherVersionsAndFormatsAreRefused) {
  const fs::path dir = temp_dir("version");
  {
    Hdf5File f = Hdf5File::create(dir / "v2.h5");
    f.set_string_attribute("/", "format", kCheckpointFormat);
    f.set_attribute<std::int64_t>("/", "version", kCheckpointVersion + 1);
    f.close();
    Hdf5File g = Hdf5File::create(dir / "other.h5");
    g.set_attribute<std::int64_t>("/", "version", 1);
    g.close();
  }
  try {
    open_checkpoint_file(dir / "v2.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("version 2"), std::string::npos) << e.what();
  }
  try {
    open_checkpoint_file(dir / "other.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a slurry checkpoint"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// ---- through the binary ----------------------------------------------------------------

namespace {

using test::Outcome;
using test::run_slurry;

// summary.json without the wall-clock fields.
nlohmann::json summary_without_timing(const fs::path& dir) {
  nlohmann::json j = nlohmann::json::parse(read_text(dir / "summary.json"));
  j.erase("wall_seconds");
  j.erase("particle_steps_per_second");
  return j;
}

class RestartThroughBinary : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = temp_dir("binary");
    case_file_ = root_ / "tiny.toml";
    std::ofstream(case_file_) << to_toml(tiny_case());
    const Outcome o = run_slurry(args(root_ / "whole"));
    ASSERT_EQ(o.status, 0) << o.output;
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static std::string args(const fs::path& out, const std::string& extra = "") {
    return "run " + case_file_.string() + " --out " + out.string() + " --threads 1 --quiet " + extra;
  }
  static void expect_same_as_whole(const fs::path& dir) {
    EXPECT_EQ(read_text(dir / "timeseries.csv"), read_text(root_ / "whole" / "timeseries.csv"));
    EXPECT_EQ(read_text(dir / "profiles.csv"), read_text(root_ / "whole" / "profiles.csv"));
    EXPECT_EQ(summary_without_timing(dir), summary_without_timing(root_ / "whole"));
  }

  static inline fs::path root_, case_file_;
};

}  // namespace

TEST_F(RestartThroughBinary, StopAfterStepsThenRestartMatchesAnUninterruptedRun) {
  const fs::path dir = root_ / "stopped";
  Outcome o = run_slurry(args(dir, "--stop-after-steps 777"));
  ASSERT_EQ(o.status, 143) << o.output;
  EXPECT_NE(o.output.find("--restart"), std::string::npos) << o.output;
  EXPECT_TRUE(fs::exists(dir / "checkpoint.h5"));
  EXPECT_TRUE(fs::exists(dir / "timeseries.csv"));  // the partial outputs
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  o = run_slurry(args(dir, "--restart"));
  ASSERT_EQ(o.status, 0) << o.output;
  expect_same_as_whole(dir);

  // Restarting the finished run does nothing (exit 0) and says so.
  const std::string summary = read_text(dir / "summary.json");
  o = run_slurry(args(dir, "--restart"));
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("already complete"), std::string::npos) << o.output;
  EXPECT_EQ(read_text(dir / "summary.json"), summary);
}

TEST_F(RestartThroughBinary, SigtermWritesACheckpointAndTheRunContinues) {
  const fs::path dir = root_ / "signalled";
  fs::create_directories(dir);
  const fs::path err = dir / "stderr.txt";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 2);
    ::dup2(fd, 1);
    execl(SLURRY_BINARY, SLURRY_BINARY, "run", case_file_.c_str(), "--out", dir.c_str(), "--threads", "1",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // SIGTERM as soon as the first periodic checkpoint is there (written whole, then renamed):
  // the run is then about 17% done.
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(dir / "checkpoint.h5") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(pid, SIGTERM);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  const std::string message = read_text(err);
  ASSERT_TRUE(WIFEXITED(st)) << message;
  ASSERT_EQ(WEXITSTATUS(st), 143) << "the run was not stopped by SIGTERM (did it finish first?)\n" << message;
  EXPECT_NE(message.find("stopped by SIGTERM"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  const Outcome o = run_slurry(args(dir, "--restart"));
  ASSERT_EQ(o.status, 0) << o.output;
  expect_same_as_whole(dir);
}

TEST_F(RestartThroughBinary, DamagedOrMismatchedCheckpointsAreRefused) {
  const fs::path stopped = root_ / "refuse_src";
  ASSERT_EQ(run_slurry(args(stopped, "--stop-after-steps 100")).status, 143);
  struct Variant {
    std::string name, extra, expect;
    std::function<void(const fs::path&)> damage;
  };
  const std::vector<Variant> variants = {
      {"truncated", "", "damaged",
       [](const fs::path& f) { fs::resize_file(f, fs::file_size(f) / 2); }},
      {"garbage", "", "not an HDF5 file", [](const fs::path& f) { std::ofstream(f, std::ios::trunc) << "garbage"; }},
      {"other_case", "--set particles.friction=0.5", "particles.friction", [](const fs::path&) {}},
      {"other_phi", "--set particles.volume_fraction=0.25", "particles.volume_fraction", [](const fs::path&) {}},
      {"missing", "", "no checkpoint", [](const fs::path& f) { fs::remove(f); }},
  };
  for (const auto& v : variants) {
    SCOPED_TRACE(v.name);
    const fs::path dir = root_ / ("refuse_" + v.name);
    fs::copy(stopped, dir, fs::copy_options::recursive);
    v.damage(dir / "checkpoint.h5");
    const std::string before = fs::exists(dir / "checkpoint.h5") ? read_text(dir / "checkpoint.h5") : "";
    const std::string ts = read_text(dir / "timeseries.csv");
    const Outcome o = run_slurry(args(dir, "--restart " + v.extra));
    EXPECT_EQ(o.status, 2) << o.output;
    EXPECT_NE(o.output.find(v.expect), std::string::npos) << o.output;
    // Nothing was overwritten.
    if (!before.empty()) {
      EXPECT_EQ(read_text(dir / "checkpoint.h5"), before);
    }
    EXPECT_EQ(read_text(dir / "timeseries.csv"), ts);
    EXPECT_FALSE(fs::exists(dir / "summary.json"));
  }
}

// A restart may move run.average_from to the checkpoint's strain or later: the run then averages
// over the new window only (the mean of the timeseries rows in it), and an earlier start, which
// would need samples already summed to be taken out, is refused naming the key.
TEST_F(RestartThroughBinary, AveragingWindowMovesOnlyPastTheCheckpoint) {
  const fs::path stopped = root_ / "window_src";
  const Outcome first = run_slurry(args(stopped, "--stop-after-steps 777"));
  ASSERT_EQ(first.status, 143) << first.output;
  const auto at = first.output.find("at strain ");
  ASSERT_NE(at, std::string::npos) << first.output;
  const double s = std::stod(first.output.substr(at + 10));
  ASSERT_GT(s, 0.011);  // past the case's run.average_from = 0.01, so the old window had samples
  ASSERT_LT(s, 0.05);

  const fs::path early = root_ / "window_early";
  fs::copy(stopped, early, fs::copy_options::recursive);
  Outcome o = run_slurry(args(early, fmt::format("--restart --set run.average_from={}", s / 2)));
  EXPECT_EQ(o.status, 2) << o.output;
  EXPECT_NE(o.output.find("run.average_from"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(early / "summary.json"));

  // Between two samples (every 0.001), so that the window's first sample is unambiguous.
  const double from = s + 0.0035;
  o = run_slurry(args(stopped, fmt::format("--restart --set run.average_from={}", from)));
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("averaging window now starts"), std::string::npos) << o.output;
  std::istringstream ts(read_text(stopped / "timeseries.csv"));
  std::string line;
  std::getline(ts, line);  // header: strain,time,eta_r,...
  double sum = 0;
  int n = 0, all = 0;
  while (std::getline(ts, line)) {
    ++all;
    const double strain = std::stod(line);
    const auto c1 = line.find(','), c2 = line.find(',', c1 + 1);
    if (strain >= from) sum += std::stod(line.substr(c2 + 1)), ++n;
  }
  ASSERT_GT(n, 10);
  ASSERT_GT(all, n + 10);  // the timeseries keeps the samples before the window
  const nlohmann::json j = nlohmann::json::parse(read_text(stopped / "summary.json"));
  EXPECT_NEAR(j["eta_r"].get<double>(), sum / n, 1e-5 * std::abs(sum / n));  // the csv's 6 digits
  EXPECT_NEAR(j["average_from"].get<double>(), from, 1e-12);
  // The uninterrupted run (window from 0.01) averaged other samples.
  const nlohmann::json whole = nlohmann::json::parse(read_text(root_ / "whole" / "summary.json"));
  EXPECT_GT(std::abs(whole["eta_r"].get<double>() - sum / n), 1e-4 * std::abs(sum / n));
}
