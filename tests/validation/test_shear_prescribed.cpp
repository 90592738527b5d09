// Short sheared suspensions with the prescribed simple-shear flow (the paper's comparison
// model): the viscosity rises with phi, contacts are negligible when dilute, and (issue 3) the
// lubrication stress of Eq. (17) is positive and grows with phi.
#include <gtest/gtest.h>

#include <filesystem>

#include "slurry/core/case.hpp"
#include "slurry/sim/run.hpp"

using namespace slurry;

namespace {

RunResult shear(double phi, const std::vector<std::string>& extra, const std::string& tag) {
  std::vector<std::string> sets = {"fluid.model=prescribed", "particles.volume_fraction=" + std::to_string(phi),
                                   "domain.size=[\"50 um\", \"50 um\", \"100 um\"]", "run.strain=3",
                                   "run.average_from=1"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  const Case c = apply_overrides(default_case(), sets);
  RunOptions o;
  o.out = std::filesystem::temp_directory_path() / ("slurry_shear_" + tag);
  o.progress = false;
  o.threads = 1;
  return run_case(c, o);
}

}  // namespace

TEST(PrescribedShear, ViscosityRisesWithPhiAndContactsVanishWhenDilute) {
  const RunResult r10 = shear(0.10, {}, "10");
  const RunResult r30 = shear(0.30, {}, "30");
  const RunResult r45 = shear(0.45, {}, "45");
  const RunResult r55 = shear(0.55, {}, "55");
  EXPECT_LT(r30.eta_r + r30.eta_r_err, r45.eta_r - r45.eta_r_err);
  EXPECT_LT(r45.eta_r + r45.eta_r_err, r55.eta_r - r55.eta_r_err);
  EXPECT_LT(r10.contact, 0.05 * r10.eta_r) << "contact share at phi = 0.1";
  // The fluid part is Eq. (42) exactly.
  EXPECT_NEAR(r30.fluid, 1 + 2.5 * 0.3 + 7.6 * 0.09, 1e-12);
}

TEST(PrescribedShear, LubricationStressPositiveAndGrowingWithPhi) {
  const std::vector<std::string> lub = {"particles.friction=0", "lubrication.enabled=true"};
  const RunResult r30 = shear(0.30, lub, "lub30");
  const RunResult r40 = shear(0.40, lub, "lub40");
  const RunResult r50 = shear(0.50, lub, "lub50");
  EXPECT_GT(r30.lubrication, 0.0);
  EXPECT_GT(r40.lubrication, r30.lubrication);
  EXPECT_GT(r50.lubrication, r40.lubrication);
}
