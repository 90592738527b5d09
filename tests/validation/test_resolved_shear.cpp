// The two-way coupled shear cell (fluid.model = "resolved") runs stably: finite stresses, small
// overlaps, and the fluid follows the walls.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "slurry/core/case.hpp"
#include "slurry/sim/run.hpp"

using namespace slurry;

TEST(ResolvedShear, DemoCaseRunsStablyWithTheCoupledFluid) {
  const Case c = apply_overrides(default_case(), {"fluid.model=resolved", "run.strain=1.5", "run.average_from=0.5"});
  RunOptions o;
  o.out = std::filesystem::temp_directory_path() / "slurry_resolved_demo";
  o.progress = false;
  o.threads = 1;
  const RunResult r = run_case(c, o);
  EXPECT_TRUE(std::isfinite(r.eta_r));
  EXPECT_GT(r.eta_r, 1.0);
  EXPECT_GT(r.fluid, 0.0);
  // Largest overlap over the run stays far below the radius (a blow-up reaches 10%).
  std::ifstream ts(o.out / "timeseries.csv");
  std::string line;
  std::getline(ts, line);
  double worst = 0;
  while (std::getline(ts, line)) worst = std::max(worst, std::stod(line.substr(line.rfind(',') + 1)));
  EXPECT_LT(worst, 2e-3);
}
