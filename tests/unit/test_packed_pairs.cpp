// The packed pair pass (interactions/pair_forces.cpp: two pairs per SSE2 register or four per AVX2
// one, for the steps without stress tallies) against the one-loop pass (which the sampled steps use): the same
// operations lane by lane, so the same forces, torques, histories and trajectories to the bit.
// Two runs from one packing: one with plain steps (packed), one sampling every step (one loop).
#include <gtest/gtest.h>
#include <omp.h>

#include <cstdio>
#include <string>
#include <vector>

#include "slurry/app/bench_systems.hpp"
#include "slurry/core/error.hpp"
#include "slurry/interactions/pair_forces.hpp"
#include "slurry/sim/simulation.hpp"

using namespace slurry;

namespace {

struct State {
  std::vector<double> x, v, w, f, t;
  double contacts = 0;
};

State run(const Case& c, const Packing& pk, int steps, bool sample_every_step) {
  Simulation sim(c, pk);
  double contacts = 0;
  for (int k = 0; k < steps; ++k) {
    if (sample_every_step || k + 1 == steps) contacts = sim.step_sampled().contacts_per_particle;
    else sim.step();
  }
  State out;
  const ParticleSet& p = sim.particles();
  for (std::size_t i = 0; i < p.owned(); ++i) {
    out.x.insert(out.x.end(), {p.x[i], p.y[i], p.z[i]});
    out.v.insert(out.v.end(), {p.vx[i], p.vy[i], p.vz[i]});
    out.w.insert(out.w.end(), {p.wx[i], p.wy[i], p.wz[i]});
    out.f.insert(out.f.end(), {p.fx[i], p.fy[i], p.fz[i]});
    out.t.insert(out.t.end(), {p.tx[i], p.ty[i], p.tz[i]});
  }
  out.contacts = contacts;
  return out;
}

// Every packed width this CPU has (2: SSE2; 4: AVX2; 8: AVX-512) against the one loop.
void check_packed_equals_one_loop(const Case& c, int threads) {
  const int before = omp_get_max_threads(), lanes_before = packed_pair_lanes();
  omp_set_num_threads(threads);
  Packing pk = Simulation::make_packing(c);
  // 1% closer together, as in test_threads.cpp, so that pairs touch from the first steps (a fresh
  // packing has no contact) and every branch of the packed pass (contact lanes with history,
  // repulsion plateau and tail, lubrication at and above the inner cut-off) is taken.
  for (Vec3& x : pk.position) x = {0.99 * x.x, 0.99 * x.y, 0.5 * c.domain.size.z + 0.99 * (x.z - 0.5 * c.domain.size.z)};
  constexpr int kSteps = 30;
  const State one_loop = run(c, pk, kSteps, true);
  for (int lanes : {2, 4, 8}) {
    if (!packed_pair_lanes_available(lanes)) {
      std::printf("[ note     ] %d lanes: not on this CPU\n", lanes);
      continue;
    }
    SCOPED_TRACE(std::to_string(lanes) + " lanes");
    set_packed_pair_lanes(lanes);
    const State packed = run(c, pk, kSteps, false);
    ASSERT_GT(packed.contacts, 0.05);
    // Also with -march=native: pair_forces.cpp is built with -ffp-contract=off, so no width
    // forms a fused multiply-add the one loop does not have.
    EXPECT_EQ(packed.x, one_loop.x);
    EXPECT_EQ(packed.v, one_loop.v);
    EXPECT_EQ(packed.w, one_loop.w);
    EXPECT_EQ(packed.f, one_loop.f);
    EXPECT_EQ(packed.t, one_loop.t);
    EXPECT_EQ(packed.contacts, one_loop.contacts);
  }
  set_packed_pair_lanes(lanes_before);
  omp_set_num_threads(before);
}

}  // namespace

// The paper's pair model between walls: contact, friction, repulsion (Debye 0.005 a), lubrication.
TEST(PackedPairPass, SuspensionBetweenWallsBitIdenticalToOneLoop) {
  check_packed_equals_one_loop(bench::suspension_case(0.005, 1200), 1);
}

// Lees-Edwards images (the velocity shift of s) and lubrication relative to the undisturbed shear
// (lubrication.frame = "flow": the affine difference and the flow's rotation subtracted).
TEST(PackedPairPass, LeesEdwardsFlowFrameBitIdenticalToOneLoop) {
  Case c = bench::suspension_le_case(1200);
  c.lubrication.frame = "flow";
  c.repulsion.enabled = true;
  c.repulsion.debye_length = 0.05 * std::sqrt(5e-6 * 7e-6);
  c.repulsion.rate_ratio = 1.0;
  validate_case(c);
  check_packed_equals_one_loop(c, 1);
}

// A team of two: the pairs of the other thread's block go through the foreign buffer.
TEST(PackedPairPass, TwoThreadsBitIdenticalToOneLoop) {
  check_packed_equals_one_loop(bench::suspension_case(0.05, 2500), 2);
}

// Bad values of the width switch are refused with the allowed ones named.
TEST(PackedPairPass, LaneWidthSwitchRefusesOtherWidths) {
  EXPECT_THROW(set_packed_pair_lanes(3), InputError);
  EXPECT_THROW(set_packed_pair_lanes(16), InputError);
  if (!packed_pair_lanes_available(4)) {
    EXPECT_THROW(set_packed_pair_lanes(4), InputError);
  }
}

// The resolved fluid with lubrication.frame = "flow": the fluid's velocity and rotation at each
// centre (AmbientShear::flow_velocity / flow_rotation) gathered into the lanes.
TEST(PackedPairPass, ResolvedFluidFlowFrameBitIdenticalToOneLoop) {
  Case c = bench::suspension_case(0.005, 1200);
  c.fluid.model = "resolved";
  c.domain.cells = {2, 2, 3};
  c.lubrication.frame = "flow";
  validate_case(c);
  check_packed_equals_one_loop(c, 1);
}
