// The threaded pair pass (interactions/force_buffers.hpp): a team splits the pair list into
// static blocks, writes its own particles' forces directly and a partner of another block
// through a small buffer. Checked against the one-thread pass (the same forces to round-off),
// and for reproducibility (a team of the same size gives the same bits every time, which the
// restart guarantee "bit-identical with the same thread count" needs).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "slurry/app/bench_systems.hpp"
#include "slurry/core/cpu_budget.hpp"
#include "slurry/core/parallel.hpp"
#include "slurry/core/team_barrier.hpp"
#include "slurry/sim/simulation.hpp"

using namespace slurry;

namespace {

struct State {
  std::vector<double> x, f, t;  // positions after the steps; forces and torques of the last step
  double shear_stress = 0;      // pair virial sigma_zx of a sampled step (all contributions)
  double contacts = 0;
};

// `steps` steps of `c` from `pk` with `threads` threads, the last one sampled.
State run(const Case& c, const Packing& pk, int threads, int steps) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  Simulation sim(c, pk);
  for (int k = 1; k < steps; ++k) sim.step();
  const StressSample s = sim.step_sampled();
  omp_set_num_threads(before);
  State out;
  const ParticleSet& p = sim.particles();
  for (std::size_t i = 0; i < p.owned(); ++i) {
    out.x.insert(out.x.end(), {p.x[i], p.y[i], p.z[i]});
    out.f.insert(out.f.end(), {p.fx[i], p.fy[i], p.fz[i]});
    out.t.insert(out.t.end(), {p.tx[i], p.ty[i], p.tz[i]});
  }
  out.shear_stress = s.shear(kContact) + s.shear(kLubrication) + s.shear(kRepulsion);
  out.contacts = s.contacts_per_particle;
  return out;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double a : v) m = std::max(m, std::abs(a));
  return m;
}

// Largest |a - b| relative to the largest |a|.
double worst(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d / std::max(1e-300, max_abs(a));
}

void check_threads(const Case& c) {
  Packing pk = Simulation::make_packing(c);
  // Moved 1% closer together (z about the middle, x, y about the origin, wrapped by the first
  // rebuild), so that the first steps have pairs in contact (a fresh packing has none) and every
  // contribution is summed.
  for (Vec3& x : pk.position) x = {0.99 * x.x, 0.99 * x.y, 0.5 * c.domain.size.z + 0.99 * (x.z - 0.5 * c.domain.size.z)};
  ASSERT_GE(pk.position.size(), 2048u);  // above kParallelThreshold: the team really splits the list
  constexpr int kSteps = 20;
  const State one = run(c, pk, 1, kSteps);
  ASSERT_GT(one.contacts, 0.1);  // pairs in contact (and lubricated, for the suspension) to sum
  for (int threads : {2, 3}) {
    SCOPED_TRACE(threads);
    const State a = run(c, pk, threads, kSteps), b = run(c, pk, threads, kSteps);
    // The same team size: the same bits.
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.f, b.f);
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.shear_stress, b.shear_stress);
    // Against one thread: the sums only in another order (a few steps do not amplify that).
    EXPECT_LT(worst(one.f, a.f), 1e-10);
    EXPECT_LT(worst(one.t, a.t), 1e-10);
    EXPECT_LT(worst(one.x, a.x), 1e-14);
    EXPECT_NEAR(a.shear_stress, one.shear_stress, 1e-10 * std::abs(one.shear_stress));
    EXPECT_EQ(a.contacts, one.contacts);
  }
}

}  // namespace

// Walls: the blocks' borders cut the cell-sorted list once (z-sorted rows).
TEST(ThreadedPairPass, GranularMatchesOneThreadAndIsReproducible) {
  Case c = bench::granular_case(2500);
  check_threads(c);
}

// Lees-Edwards: partners across the periodic sheared face lie in the farthest block.
TEST(ThreadedPairPass, LubricatedLeesEdwardsMatchesOneThreadAndIsReproducible) {
  Case c = bench::suspension_le_case(2500);
  check_threads(c);
}

// Simulation::run_steps keeps the team in one parallel region for many steps (two spinning
// barriers per step, each thread owning its block of rows for the whole step). It must give the
// trajectory of step() with the same team to the bit, through neighbour rebuilds (where it
// leaves the region and finishes the step outside), walls, Lees-Edwards, drag and lubrication.
namespace {

struct Trajectory {
  std::vector<double> x, v, f;
  double time = 0;
  std::int64_t steps = 0;
  std::uint64_t builds = 0;
};

Trajectory trajectory(const Case& c, const Packing& pk, int threads, int steps, bool batched) {
  const int before = omp_get_max_threads();
  omp_set_num_threads(threads);
  Simulation sim(c, pk);
  for (std::size_t i = 0; i < sim.particles().owned(); ++i)  // sheared from the start, as bench does
    sim.particles().vx[i] = sim.shear_rate() * sim.particles().z[i];
  const std::uint64_t builds0 = sim.neighbor_builds();
  if (batched) {
    sim.run_steps(steps / 3);  // in pieces, as the run loop calls it between samples
    sim.run_steps(steps - steps / 3);
  } else {
    for (int k = 0; k < steps; ++k) sim.step();
  }
  omp_set_num_threads(before);
  Trajectory out;
  const ParticleSet& p = sim.particles();
  for (std::size_t i = 0; i < p.owned(); ++i) {
    out.x.insert(out.x.end(), {p.x[i], p.y[i], p.z[i]});
    out.v.insert(out.v.end(), {p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i]});
    out.f.insert(out.f.end(), {p.fx[i], p.fy[i], p.fz[i], p.tx[i], p.ty[i], p.tz[i]});
  }
  out.time = sim.time();
  out.steps = sim.steps();
  out.builds = sim.neighbor_builds() - builds0;
  return out;
}

void check_run_steps(Case c, int steps) {
  // A thin skin, so that the steps hold several rebuilds (each one leaves the team's region).
  c.particles.skin = 0.02 * c.particles.radii[0];
  Packing pk = Simulation::make_packing(c);
  for (Vec3& x : pk.position) x = {0.99 * x.x, 0.99 * x.y, 0.5 * c.domain.size.z + 0.99 * (x.z - 0.5 * c.domain.size.z)};
  ASSERT_GE(pk.position.size(), 2048u);  // above kParallelThreshold: run_steps uses the team
  for (int threads : {1, 2, 3}) {  // one thread: the same loop without barriers
    SCOPED_TRACE(threads);
    const Trajectory a = trajectory(c, pk, threads, steps, false), b = trajectory(c, pk, threads, steps, true);
    EXPECT_GE(a.builds, 2u);  // rebuilds inside the batched steps, not only at the start
    EXPECT_EQ(a.builds, b.builds);
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.time, b.time);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.v, b.v);
    EXPECT_EQ(a.f, b.f);
  }
}

}  // namespace

TEST(RunSteps, GranularBetweenWallsBitIdenticalToStep) { check_run_steps(bench::granular_case(2500), 600); }

TEST(RunSteps, LubricatedLeesEdwardsBitIdenticalToStep) { check_run_steps(bench::suspension_le_case(2500), 300); }

// The paper's pair model with the prescribed flow's drag between walls (the packed pass).
TEST(RunSteps, SuspensionWithDragBitIdenticalToStep) { check_run_steps(bench::suspension_case(0.05, 2500), 300); }

// A team that is not given its threads (run_steps inside another parallel region) steps alone.
TEST(RunSteps, InsideAParallelRegionFallsBackToStep) {
  Case c = bench::granular_case(2500);
  const Packing pk = Simulation::make_packing(c);
  const Trajectory a = trajectory(c, pk, 1, 50, false);
  Trajectory b;
  const int before = omp_get_max_threads();
  omp_set_num_threads(2);
#pragma omp parallel num_threads(2)
  {
#pragma omp single
    b = trajectory(c, pk, 1, 50, true);
  }
  omp_set_num_threads(before);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.v, b.v);
}

// The resolved fluid: the steps between couplings in the team (the drag rows per thread), each
// coupling step finished outside the region (to_fluid, the fluid step, the sampling).
TEST(RunSteps, ResolvedFluidBitIdenticalToStep) {
  for (const bench::BenchSystem& s : bench::standard_systems(2500))
    if (s.name == "cfd-dem") {
      Case c = s.c;
      c.fluid.gravity = {0.0, 0.0, -9.81};  // the weight loop too
      check_run_steps(c, 120);
      return;
    }
  FAIL() << "no cfd-dem bench system";
}

// ordered_totals (core/parallel.hpp): each thread's contiguous block summed in order, the blocks
// added in thread order. On values whose sum depends on the order of additions (1e16 and small
// terms), the totals must be that exact sum for every team size, in every repetition.
TEST(Threads, OrderedTotalsAreTheBlocksInThreadOrder) {
  const std::size_t n = 3 * kParallelThreshold + 17;
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i % 97 == 0 ? (i % 2 ? 1e16 : -1e16) : 0.25 + 1e-3 * static_cast<double>(i % 13);
  const int threads_before = omp_get_max_threads();
  for (const int team : {1, 2, 3, 4}) {
    omp_set_num_threads(team);
    std::array<double, 2> expected{};
    for (int t = 0; t < team; ++t) {
      std::array<double, 2> block{};
      for (std::size_t i = n * t / team; i < n * (t + 1) / team; ++i) {
        block[0] += v[i];
        block[1] += 2.0 * v[i];
      }
      expected[0] += block[0];
      expected[1] += block[1];
    }
    for (int again = 0; again < 20; ++again) {
      const std::array<double, 2> got = ordered_totals<2>(n, [&](std::size_t i, double* acc) {
        acc[0] += v[i];
        acc[1] += 2.0 * v[i];
      });
      ASSERT_EQ(got[0], expected[0]) << team << " threads, repetition " << again;
      ASSERT_EQ(got[1], expected[1]) << team << " threads, repetition " << again;
    }
  }
  omp_set_num_threads(threads_before);
  // Below the threshold: one block, in order.
  double serial = 0;
  for (std::size_t i = 0; i < 100; ++i) serial += v[i];
  EXPECT_EQ((ordered_totals<1>(100, [&](std::size_t i, double* acc) { acc[0] += v[i]; })[0]), serial);
}

// core/cpu_budget.hpp: the CPUs a quota leaves, rounded up; no quota, no number.
TEST(CpuBudget, CgroupQuotasGiveTheirCpusRoundedUp) {
  EXPECT_EQ(cpus_of_cgroup_v2("200000 100000"), 2);
  EXPECT_EQ(cpus_of_cgroup_v2("150000 100000"), 2);
  EXPECT_EQ(cpus_of_cgroup_v2("50000 100000"), 1);
  EXPECT_EQ(cpus_of_cgroup_v2("max 100000"), std::nullopt);
  EXPECT_EQ(cpus_of_cgroup_v2(""), std::nullopt);
  EXPECT_EQ(cpus_of_cgroup_v2("2e5 100000"), std::nullopt);
  EXPECT_EQ(cpus_of_cgroup_v1(300000, 100000), 3);
  EXPECT_EQ(cpus_of_cgroup_v1(-1, 100000), std::nullopt);
  EXPECT_EQ(cpus_of_cgroup_v1(100000, 0), std::nullopt);
  EXPECT_EQ(cpus_of_cgroup_v1(9000000000000000000L, 1), 1000000);  // no overflow
  EXPECT_GE(usable_cpus(), 1);
  EXPECT_LE(usable_cpus(), std::max(1, omp_get_num_procs()));
}

TEST(CpuBudget, MoreThreadsThanCpusAreWarnedOfByName) {
  EXPECT_EQ(oversubscription_warning(2, 2), "");
  EXPECT_EQ(oversubscription_warning(1, 4), "");
  const std::string w = oversubscription_warning(4, 2);
  EXPECT_NE(w.find("4 threads (--threads or OMP_NUM_THREADS)"), std::string::npos) << w;
  EXPECT_NE(w.find("can use 2 CPU(s)"), std::string::npos) << w;
  EXPECT_NE(w.find("use --threads 2 or fewer"), std::string::npos) << w;
}

// A waiter yields its CPU after a few pauses when the team outnumbers the CPUs, whatever
// OMP_WAIT_POLICY says (4 threads on 2 CPUs ran granular 30x slower than 2 with the active
// policy's millisecond of spinning); otherwise the policy decides.
TEST(CpuBudget, TheBarrierSpinsBrieflyWhenTheTeamOutnumbersTheCpus) {
  EXPECT_EQ(TeamBarrier::spin_budget("active", 4, 2), 16u);
  EXPECT_EQ(TeamBarrier::spin_budget(nullptr, 3, 2), 16u);
  EXPECT_EQ(TeamBarrier::spin_budget("active", 2, 2), 1u << 15);
  EXPECT_EQ(TeamBarrier::spin_budget("ACTIVE", 2, 8), 1u << 15);
  EXPECT_EQ(TeamBarrier::spin_budget(nullptr, 2, 2), 1u << 11);
  EXPECT_EQ(TeamBarrier::spin_budget("passive", 2, 2), 16u);
}
