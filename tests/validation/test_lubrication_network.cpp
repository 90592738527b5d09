// Validation: the explicit step and a dense lubricated network (docs/physics.md, Deviations 17).
//
// Each lubricated pair alone is stable at Table I's dt = 1e-8 s (Eq. A19: dt_c = 1.85e-8 s for a
// 5-5 um pair), but a particle pressed by several neighbours at the inner cut-off sums their
// dampers, and the explicit velocity update then overshoots: the lubrication stress alternates
// from one DEM step to the next. The damping number (c + gamma_n) dt / m* of the worst pair is
// 0.93 at 1e-8 s and 0.46 at 5e-9 s; the alternation is measured large at the first and absent at
// the second. And: a sample averages a window of consecutive steps, so that its mean equals the
// mean of the single steps it spans and cannot alias with a motion periodic in the step.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "slurry/analysis/scales.hpp"
#include "slurry/core/case.hpp"
#include "slurry/sim/run.hpp"
#include "slurry/sim/simulation.hpp"

using namespace slurry;

namespace {

// phi = 0.55 frictionless Table I particles between walls, 60 x 60 x 120 um (310 particles),
// prescribed flow at Table I's 500 1/s.
Case dense_case(const std::string& dt) {
  return apply_overrides(default_case(), {"domain.size=[\"60 um\", \"60 um\", \"120 um\"]", "domain.cells=[2, 2, 4]",
                                          "fluid.model=\"prescribed\"", "domain.shear_rate=\"500 1/s\"",
                                          "particles.friction=0", "particles.volume_fraction=0.55",
                                          "particles.time_step=" + dt, "run.strain=0.05", "run.average_from=0.01",
                                          "output.every=0.001", "output.checkpoint_every=0"});
}

nlohmann::json run_and_read(const Case& c, const std::string& name) {
  RunOptions o;
  o.out = std::filesystem::temp_directory_path() / ("slurry_lub_network_" + name);
  o.progress = false;
  o.threads = 1;
  run_case(c, o);
  std::ifstream in(o.out / "summary.json");
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(LubricationNetwork, DampingNumberOfTheWorstPair) {
  // (c + gamma_n) dt / m* with c = 6 pi eta R*^2 / h_min: R* = 2.5 um, h_min = the 5 nm asperity
  // sum of a 5-5 um pair, m* = m/2 of a 5 um sphere of 1000 kg/m^3.
  const CaseScales s = compute_scales(dense_case("1e-8"));
  const double pi = 3.14159265358979323846;
  const double c = 6 * pi * 1e-3 * 2.5e-6 * 2.5e-6 / 5e-9;
  const double m_star = 0.5 * 1000 * 4.0 / 3.0 * pi * std::pow(5e-6, 3);
  EXPECT_EQ(s.damping_number_pair, "5um-5um");
  EXPECT_NEAR(s.damping_number_max, c * 1e-8 / m_star, 0.05 * c * 1e-8 / m_star);  // + the small dashpot
  EXPECT_FALSE(damping_number_warning(s).empty());
  EXPECT_TRUE(damping_number_warning(compute_scales(dense_case("5e-9"))).empty());
}

TEST(LubricationNetwork, StressAlternatesStepToStepAboveTheDampingLimitOnly) {
  const nlohmann::json coarse = run_and_read(dense_case("1e-8"), "coarse");
  const nlohmann::json fine = run_and_read(dense_case("5e-9"), "fine");
  const double eta_c = coarse["eta_r"], alt_c = coarse["lubrication_alternation"];
  const double eta_f = fine["eta_r"], alt_f = fine["lubrication_alternation"];
  std::printf("[network] dt 1e-8: eta_r %.4g, alternation %.3g; dt 5e-9: eta_r %.4g, alternation %.3g\n", eta_c, alt_c,
              eta_f, alt_f);
  // Measured: 10.0 against eta_r = 68 at 1e-8 s, 6e-4 at 5e-9 s.
  EXPECT_GT(alt_c, 0.05 * eta_c);
  EXPECT_FALSE(coarse["warnings"].empty());
  EXPECT_LT(alt_f, 1e-3 * eta_f);
  EXPECT_TRUE(fine["warnings"].empty());
}

TEST(LubricationNetwork, AWindowedSampleIsTheMeanOfItsSingleSteps) {
  const Case c = dense_case("1e-8");
  const Packing pk = Simulation::make_packing(c);
  Simulation single(c, pk), windowed(c, pk);
  const int w = windowed.sample_window();
  ASSERT_EQ(w, 10);  // the coupling interval (1e-7 s / 1e-8 s), even
  for (int k = 0; k < 300; ++k) {  // into the sheared state
    single.step();
    windowed.step();
  }
  std::vector<double> lub(w), contact(w), wall(w);
  for (int k = 0; k < w; ++k) {
    const StressSample s = single.step_sampled();  // no window open: one step
    EXPECT_EQ(s.window_steps, 1);
    lub[k] = s.shear(kLubrication);
    contact[k] = s.shear(kContact);
    wall[k] = s.wall_top_shear;
  }
  for (int k = 0; k + 1 < w; ++k) {
    windowed.step_tallied();
    EXPECT_TRUE(windowed.sampling_window_open());
  }
  const StressSample m = windowed.step_sampled();
  EXPECT_FALSE(windowed.sampling_window_open());
  EXPECT_EQ(m.window_steps, w);
  // Tallying does not change the trajectory.
  EXPECT_EQ(single.particles().x, windowed.particles().x);
  double ml = 0, mc = 0, mw = 0, alt = 0;
  for (int k = 0; k < w; ++k) {
    ml += lub[k] / w;
    mc += contact[k] / w;
    mw += wall[k] / w;
    alt += (k % 2 ? -1.0 : 1.0) * lub[k] / w;
  }
  const double tol = 1e-12 * (std::abs(ml) + std::abs(mc) + 1e-30);
  EXPECT_NEAR(m.shear(kLubrication), ml, tol);
  EXPECT_NEAR(m.shear(kContact), mc, tol);
  EXPECT_NEAR(m.wall_top_shear, mw, 1e-12 * std::abs(mw) + 1e-30);
  EXPECT_NEAR(m.lubrication_alternation, std::abs(alt), tol);
}
