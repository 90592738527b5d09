// The two-way coupled shear cell (fluid.model = "resolved", the default) runs stably: finite
// stresses, small overlaps; in the steady state the bottom and top walls carry the same mean
// shear stress (momentum balance) and the fluid-particle exchange of Eq. (19) closes to
// round-off at every coupling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>

#include "slurry/core/case.hpp"
#include "slurry/sim/run.hpp"

using namespace slurry;

TEST(ResolvedShear, DemoCaseRunsStablyWithTheCoupledFluid) {
  const Case c = apply_overrides(default_case(), {"run.strain=1.5", "run.average_from=0.5"});
  ASSERT_EQ(c.fluid.model, "resolved");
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
  // The max_overlap column, found by its name in the header.
  const auto split = [](const std::string& row) {
    std::vector<std::string> out;
    std::stringstream in(row);
    for (std::string f; std::getline(in, f, ',');) out.push_back(f);
    return out;
  };
  const std::vector<std::string> names = split(line);
  const auto k_overlap = std::find(names.begin(), names.end(), "max_overlap") - names.begin();
  ASSERT_LT(k_overlap, static_cast<long>(names.size())) << line;
  double worst = 0;
  while (std::getline(ts, line)) worst = std::max(worst, std::stod(split(line)[k_overlap]));
  EXPECT_LT(worst, 2e-3);
}

TEST(ResolvedShear, BottomAndTopWallStressesAgreeAndTheExchangeCloses) {
  // The demo case as `./run demo` runs it (6 strains, averaged over strains 2-6).
  const Case c = default_case();
  RunOptions o;
  o.out = std::filesystem::temp_directory_path() / "slurry_resolved_walls";
  o.progress = false;
  o.threads = 1;
  run_case(c, o);
  std::ifstream in(o.out / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const double top = j["eta_r_wall"], bottom = j["eta_r_wall_bottom"];
  const double et = j["eta_r_wall_err"], eb = j["eta_r_wall_bottom_err"];
  std::printf("[walls] eta_r from the top wall %.4g +- %.2g, bottom wall %.4g +- %.2g, bulk %.4g +- %.2g\n", top, et,
              bottom, eb, j["eta_r"].get<double>(), j["eta_r_err"].get<double>());
  // Within two combined standard errors (the block errors are ~5% here).
  EXPECT_LT(std::abs(top - bottom), 2 * std::hypot(et, eb));
  // The exchange closes to round-off relative to the force the wall transmits.
  const double residual = j["momentum_exchange_residual_max"], force = j["wall_shear_force"];
  std::printf("[walls] max |particle drag + fluid drag| %.3g N, top-wall shear force %.3g N\n", residual, force);
  EXPECT_LT(residual, 1e-10 * force);
  // The viscosity field of Eq. (47) exists and is finite.
  EXPECT_TRUE(j["eta_r_field"].is_number());
  EXPECT_TRUE(j["eta_r_field_ratio"].is_number());
}
