// lubrication.frame = "flow" with the resolved fluid (issue 5): the relative velocities of
// Eqs. (15)-(16) are taken against the fluid's own velocity and rotation at each centre. A pair
// that moves and spins exactly with a linear shear of the fluid then feels no lubrication at all;
// with the particles' own velocities (the default) it does.
#include <gtest/gtest.h>

#include <cmath>

#include "slurry/core/case.hpp"
#include "support/two_body.hpp"

using namespace slurry;

namespace {

// Two 5 um spheres 50 nm apart across z in the middle of a 60 um cell, the fluid on its initial
// simple shear (u = gd z e_x), the particles moving with it at their centres, spinning at gd/2.
double lubrication_shear_virial(const std::string& frame) {
  Case c = test::dry_case(1e-9);
  c.fluid.model = "resolved";
  c.domain.cells = {1, 1, 3};
  c.domain.shear_rate = 1000.0;
  c.lubrication.enabled = true;
  c.lubrication.walls = false;
  c.lubrication.frame = frame;
  const double gd = 1000.0, a = 5e-6, gap = 50e-9;
  const Vec3 xr{30e-6, 30e-6, 30e-6 - a - gap / 2}, xs{31e-6, 30e-6, 30e-6 + a + gap / 2};
  const Vec3 w{0, 0.5 * gd, 0};
  Simulation sim = test::make_sim(c, {{xr, {gd * xr.z, 0, 0}, w}, {xs, {gd * xs.z, 0, 0}, w}});
  PairTally t;
  sim.compute_forces(&t, nullptr);
  return t.virial[kLubrication](2, 0);
}

}  // namespace

TEST(LubricationFrame, PairMovingWithTheResolvedFlowFeelsNoLubricationInTheFlowFrame) {
  const double own = lubrication_shear_virial("particles");
  const double flow = lubrication_shear_virial("flow");
  EXPECT_GT(std::abs(own), 0.0);
  // The fluid field is exactly linear (its initial state), and trilinear interpolation
  // reproduces it: only round-off is left.
  EXPECT_LT(std::abs(flow), 1e-9 * std::abs(own)) << "own " << own << " flow " << flow;
}
