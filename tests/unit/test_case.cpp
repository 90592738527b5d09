// Case files: units, strict validation, overrides; bad input through the real binary gives
// exit status 2, one message naming key, value and what is allowed, and no output folder.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

#include "slurry/core/case.hpp"
#include "slurry/core/error.hpp"
#include "slurry/core/units.hpp"
#include "support/run_binary.hpp"

using namespace slurry;
namespace fs = std::filesystem;

TEST(Units, ParsesQuantities) {
  EXPECT_DOUBLE_EQ(parse_quantity("5 um", Dimension::Length, "k"), 5e-6);
  EXPECT_DOUBLE_EQ(parse_quantity("2.5 nm", Dimension::Length, "k"), 2.5e-9);
  EXPECT_DOUBLE_EQ(parse_quantity("0.5 m/s", Dimension::Velocity, "k"), 0.5);
  EXPECT_DOUBLE_EQ(parse_quantity("1e-3 Pa s", Dimension::Viscosity, "k"), 1e-3);
  EXPECT_DOUBLE_EQ(parse_quantity("0.23 mm", Dimension::Length, "k"), 0.23e-3);
  EXPECT_DOUBLE_EQ(parse_quantity("500 1/s", Dimension::Rate, "k"), 500);
  EXPECT_THROW(parse_quantity("5 parsecs", Dimension::Length, "k"), InputError);
  EXPECT_THROW(parse_quantity("5 m/s", Dimension::Length, "k"), InputError);
  EXPECT_THROW(parse_quantity("fast", Dimension::Velocity, "k"), InputError);
}

TEST(CaseFile, OverridesAndResolvedRoundTrip) {
  Case c = apply_overrides(Case{}, {"particles.friction=0", "particles.radii=[\"4 um\", \"6 um\"]", "fluid.model=prescribed"});
  EXPECT_EQ(c.particles.friction, 0.0);
  EXPECT_DOUBLE_EQ(c.particles.radii[1], 6e-6);
  // The resolved TOML reads back to the same case.
  const fs::path f = fs::temp_directory_path() / "slurry_roundtrip.toml";
  std::ofstream(f) << to_toml(c);
  const Case d = load_case(f.string(), {});
  EXPECT_EQ(to_toml(c), to_toml(d));
}

TEST(CaseFile, ErrorsNameKeyValueAndAllowed) {
  try {
    apply_overrides(Case{}, {"particles.frction=1"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "particles.frction");
    EXPECT_NE(std::string(e.what()).find("friction"), std::string::npos);  // lists the known keys
  }
  try {
    apply_overrides(Case{}, {"particles.volume_fraction=0.8"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "particles.volume_fraction");
    EXPECT_NE(std::string(e.what()).find("0 < phi < 0.74"), std::string::npos);
  }
}

// Issue 5: the paper's two-way coupled model is the default, for case files and the demo; the
// Lees-Edwards box (no wall to drive a resolved fluid) asks for the prescribed flow by name.
TEST(CaseFile, ResolvedFluidIsTheDefaultAndLeesEdwardsNamesTheFix) {
  EXPECT_EQ(Case{}.fluid.model, "resolved");
  EXPECT_EQ(default_case().fluid.model, "resolved");
  try {
    apply_overrides(Case{}, {"domain.boundary=lees-edwards"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "fluid.model");
    EXPECT_NE(std::string(e.what()).find("fluid.model = \"prescribed\""), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(apply_overrides(Case{}, {"domain.boundary=lees-edwards", "fluid.model=prescribed"}));
}

// fluid.drag: Di Felice's by default (results unchanged), "stokes" for the prescribed flow only;
// a bad value names the key, the value and the allowed ones.
TEST(CaseFile, DragLawOfThePrescribedFlow) {
  EXPECT_EQ(Case{}.fluid.drag, "di-felice");
  EXPECT_EQ(default_case().fluid.drag, "di-felice");
  const Case c = apply_overrides(Case{}, {"fluid.model=prescribed", "fluid.drag=stokes"});
  EXPECT_EQ(c.fluid.drag, "stokes");
  EXPECT_NE(to_toml(c).find("drag = \"stokes\""), std::string::npos);
  try {
    apply_overrides(Case{}, {"fluid.model=prescribed", "fluid.drag=stoke"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "fluid.drag");
    EXPECT_EQ(e.value(), "\"stoke\"");
    EXPECT_NE(std::string(e.what()).find("\"di-felice\", \"stokes\""), std::string::npos) << e.what();
  }
  try {
    apply_overrides(Case{}, {"fluid.model=resolved", "fluid.drag=stokes"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "fluid.drag");
    EXPECT_NE(std::string(e.what()).find("fluid.model = \"prescribed\""), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(apply_overrides(Case{}, {"fluid.model=resolved", "fluid.drag=di-felice"}));
}

namespace {

using test::Outcome;
using test::run_slurry;

}  // namespace

TEST(CaseFile, BadInputThroughTheBinary) {
  const fs::path dir = fs::temp_directory_path() / "slurry_bad_input";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path good = dir / "good.toml";
  std::ofstream(good) << "[run]\nstrain = 0.01\naverage_from = 0.0\n[domain]\nsize = [\"60 um\", \"60 um\", \"100 um\"]\n"
                         "cells = [1, 1, 5]\nshear_rate = \"3000 1/s\"\n[particles]\nvolume_fraction = 0.3\n";
  struct Bad {
    std::string set, key, allowed;
  };
  const std::vector<Bad> cases = {
      {"particles.frcition=1", "particles.frcition", "unknown key"},
      {"particles.friction='high'", "particles.friction", "expected a plain number"},
      {"particles.radii='[\"5 parsec\", \"7 um\"]'", "particles.radii[0]", "unknown unit"},
      {"particles.radii='[-5e-6, 7e-6]'", "particles.radii[0]", "radius > 0"},
      {"particles.volume_fraction=0.8", "particles.volume_fraction", "0 < phi < 0.74"},
      {"particles.volume_fraction=0", "particles.volume_fraction", "0 < phi < 0.74"},
      {"particles.friction=-0.1", "particles.friction", "mu >= 0"},
      {"particles.restitution=0", "particles.restitution", "0 < e <= 1"},
      {"particles.restitution=1.5", "particles.restitution", "0 < e <= 1"},
      {"domain.size='[\"10 um\", \"60 um\", \"100 um\"]'", "domain.size[0]", "too small"},
      {"particles.time_step=5e-8", "particles.time_step", "critical time step"},
  };
  for (const auto& b : cases) {
    const fs::path out = dir / "out";
    const Outcome o = run_slurry("run " + good.string() + " --quiet --out " + out.string() + " --set " + b.set);
    EXPECT_EQ(o.status, 2) << b.set << ": " << o.output;
    EXPECT_NE(o.output.find(b.key), std::string::npos) << b.set << ": " << o.output;
    EXPECT_NE(o.output.find(b.allowed), std::string::npos) << b.set << ": " << o.output;
    EXPECT_FALSE(fs::exists(out)) << b.set << ": an output folder was made";
    EXPECT_EQ(std::count(o.output.begin(), o.output.end(), '\n'), 1) << "one message: " << o.output;
  }
  // A file that is not TOML, and a missing file.
  const fs::path broken = dir / "broken.toml";
  std::ofstream(broken) << "[particles\nfriction = 1\n";
  Outcome o = run_slurry("check " + broken.string());
  EXPECT_EQ(o.status, 2) << o.output;
  EXPECT_NE(o.output.find("not valid TOML"), std::string::npos) << o.output;
  o = run_slurry("check " + (dir / "missing.toml").string());
  EXPECT_EQ(o.status, 2) << o.output;
  // The good case runs.
  o = run_slurry("run " + good.string() + " --quiet --out " + (dir / "ok").string());
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_TRUE(fs::exists(dir / "ok" / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "ok" / "case.toml"));
}
