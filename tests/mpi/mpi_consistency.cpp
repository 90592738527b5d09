// A distributed run against the one-rank run of the same case (docs/mpi.md): started by
// `mpirun -np N mpi_consistency VARIANT` (ctest: tests/CMakeLists.txt, label "mpi"). Every
// rank runs its brick; rank 0 also runs the whole case alone (a one-rank communicator in the
// same process) and compares, after 200 DEM steps of the full model (resolved fluid, contact
// with friction, lubrication, repulsion), every particle's position (within 1e-9 of its
// coordinate, the coordinate taken at least one particle radius) and the contact count.
// Variants: "walls" (the automatic layout: z-slabs), "walls-x" (x-bricks: the shear carries
// particles across the rank borders and the periodic x-face, so particles migrate with their
// contact histories), "lees-edwards" (z-slabs across the sliding periodic face; with the
// prescribed shear flow, as the resolved fluid needs walls), "walls-z12" (z-slabs on a grid of
// 2 x 2 x 12 cells: several fluid layers per rank), "walls-z3" (2 x 2 x 3 cells: slabs of one
// layer, whose border faces are next to a wall).
//
// With the resolved fluid the grid is cut into z-slabs (docs/mpi.md, stage 2): the test requires
// that it was, that some particles' 29 points lie in cells of another rank's slab (a slab border
// cuts their stencils), and compares the whole fluid velocity (every rank's assembled copy on
// rank 0) with the one-rank run's.
#include <fmt/format.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/core/comm.hpp"
#include "slurry/coupling/void_fraction.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/neighbors/particle_halo.hpp"
#include "slurry/sim/simulation.hpp"

using namespace slurry;

namespace {

constexpr int kSteps = 200;

Case test_case(const std::string& variant, int ranks) {
  std::vector<std::string> sets = {
      "domain.size=[\"60 um\", \"60 um\", \"120 um\"]", "domain.cells=[2, 2, 6]", "domain.shear_rate=\"20000 1/s\"",
      "particles.volume_fraction=0.45", "particles.friction=1.0", "lubrication.enabled=true",
      "repulsion.enabled=true", "repulsion.rate_ratio=1.0", "fluid.model=\"resolved\""};
  // The grids here are far below fluid.partition = "auto"'s threshold: the slabs are asked for,
  // and "walls-whole" checks the whole grid on every rank (what "auto" gives small grids).
  sets.push_back(variant == "walls-whole" ? "fluid.partition=\"whole\"" : "fluid.partition=\"z-slabs\"");
  if (variant == "walls-x") sets.push_back(fmt::format("domain.decomposition=[{}, 1, 1]", ranks));
  if (variant == "walls-z3") sets.push_back("domain.cells=[2, 2, 3]");  // one-layer slabs
  if (variant == "walls-z12") {
    sets.push_back("domain.cells=[2, 2, 12]");
    sets.push_back(fmt::format("domain.decomposition=[1, 1, {}]", ranks));
  }
  if (variant == "lees-edwards") {  // the resolved fluid needs walls: the prescribed shear here
    sets.push_back("domain.boundary=\"lees-edwards\"");
    sets.push_back("fluid.model=\"prescribed\"");
  }
  return apply_overrides(default_case(), sets);
}

struct Outcome {
  std::map<long long, Vec3> position;  // by id
  double contacts = 0, shear_stress = 0;
  std::vector<double> fluid_velocity;  // u, v, w on the whole grid's faces (halo included)
  bool fluid_partitioned = false;
  int fewest_layers = 0;               // the thinnest slab (z-layers)
  long long cut_stencils = 0;          // owned particles with points in another slab's cells
};

// Runs the case; the positions end up on rank 0 of `comm`.
Outcome run(const Case& c, const Packing& pk, const Comm& comm, std::size_t* migrated) {
  Simulation sim(c, pk, comm);
  StressSample s;
  for (int k = 1; k <= kSteps; ++k) {
    if (k == kSteps) s = sim.step_sampled();
    else sim.step();
  }
  const ParticleSet& p = sim.particles();
  std::vector<double> mine;
  for (std::size_t i = 0; i < p.owned(); ++i) mine.insert(mine.end(), {static_cast<double>(p.id[i]), p.x[i], p.y[i], p.z[i]});
  const std::vector<double> all = comm.gather(mine, 0);
  Outcome o;
  for (std::size_t k = 0; k + 3 < all.size(); k += 4)
    o.position[static_cast<long long>(all[k])] = {all[k + 1], all[k + 2], all[k + 3]};
  o.contacts = s.contacts_per_particle * static_cast<double>(sim.global_particles()) / 2;
  o.shear_stress = s.shear(kContact) + s.shear(kLubrication) + s.shear(kRepulsion);
  if (migrated) *migrated = sim.halo() ? static_cast<std::size_t>(comm.sum(static_cast<long long>(sim.halo()->migrated()))) : 0;
  if (const FluidSolver* f = sim.fluid()) {
    for (int d = 0; d < 3; ++d)
      o.fluid_velocity.insert(o.fluid_velocity.end(), f->fields().velocity[d].begin(), f->fields().velocity[d].end());
    const FluidGrid& slab = f->slab_grid();
    o.fluid_partitioned = comm.sum(f->partitioned() ? 1LL : 0LL) == comm.size();
    o.fewest_layers = static_cast<int>(-comm.max(-static_cast<double>(slab.nz())));
    // The 29 points of each owned particle, located on the whole grid: how many particles give
    // part of their volume to cells beyond their rank's slab (an exchange across the border).
    const FluidGrid& whole = f->grid();
    const std::size_t layer = static_cast<std::size_t>(whole.nx()) * static_cast<std::size_t>(whole.ny());
    long long cut = 0;
    std::vector<CellShare> shares;
    for (std::size_t i = 0; i < p.owned(); ++i) {
      shares.clear();
      divided_shares(whole, p.position(i), p.radius[i], shares);
      bool out = false;
      for (const CellShare& sh : shares) {
        const int k = static_cast<int>(sh.cell / layer);
        if (k < slab.k_offset() || k >= slab.k_offset() + slab.nz()) out = true;
      }
      if (out) ++cut;
    }
    o.cut_stencils = comm.sum(cut);
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  const Comm& world = Comm::world();
  const std::string variant = argc > 1 ? argv[1] : "walls";
  omp_set_num_threads(1);  // the ranks share the cores
  int failed = 0;
  try {
    const Case c = test_case(variant, world.size());
    const Packing pk = Simulation::make_packing(c);
    std::size_t migrated = 0;
    const Outcome d = run(c, pk, world, &migrated);
    if (world.root()) {
      const Outcome r = run(c, pk, Comm::self(), nullptr);
      const Vec3 L = c.domain.size;
      const double floor = c.particles.radii[0];
      double worst = 0;
      long long worst_id = -1;
      for (const auto& [id, xr] : r.position) {
        const auto it = d.position.find(id);
        if (it == d.position.end()) {
          std::fprintf(stderr, "particle %lld missing from the distributed run\n", id);
          failed = 1;
          continue;
        }
        const double a[3] = {xr.x, xr.y, xr.z}, b[3] = {it->second.x, it->second.y, it->second.z};
        const double Ls[3] = {L.x, L.y, L.z};
        for (int q = 0; q < 3; ++q) {
          double diff = b[q] - a[q];
          diff -= Ls[q] * std::nearbyint(diff / Ls[q]);  // the same point, wrapped at another step
          const double rel = std::abs(diff) / std::max(std::abs(a[q]), floor);
          if (rel > worst) {
            worst = rel;
            worst_id = id;
          }
        }
      }
      const bool same_count = d.position.size() == r.position.size();
      const bool same_contacts = std::lround(d.contacts) == std::lround(r.contacts);
      const double stress_rel = std::abs(d.shear_stress - r.shear_stress) / std::max(1e-300, std::abs(r.shear_stress));
      std::printf("variant %s, %d ranks, %zu particles, %d steps: max relative position difference %.3g (particle %lld), "
                  "contacts %ld vs %ld, pair shear stress %.6g vs %.6g Pa (relative %.3g), %zu migrations\n",
                  variant.c_str(), world.size(), r.position.size(), kSteps, worst, worst_id, std::lround(d.contacts),
                  std::lround(r.contacts), d.shear_stress, r.shear_stress, stress_rel, migrated);
      if (!same_count || !same_contacts || !(worst <= 1e-9) || !(stress_rel <= 1e-6)) failed = 1;
      if (variant == "walls-x" && migrated == 0) {
        std::printf("no particle changed rank: the variant does not test migration\n");
        failed = 1;
      }
      if (c.fluid.model == "resolved") {
        // The whole fluid velocity, relative to the top wall's speed.
        const double U = c.top_wall_velocity();
        double fluid_worst = 0;
        for (std::size_t q = 0; q < r.fluid_velocity.size() && q < d.fluid_velocity.size(); ++q)
          fluid_worst = std::max(fluid_worst, std::abs(d.fluid_velocity[q] - r.fluid_velocity[q]) / U);
        std::printf("fluid: %s, thinnest slab %d layers, %lld particles with points in another rank's slab, "
                    "largest fluid velocity difference %.3g of the wall speed\n",
                    d.fluid_partitioned ? "partitioned in z-slabs" : "NOT partitioned", d.fewest_layers, d.cut_stencils,
                    fluid_worst);
        const bool want_slabs = variant != "walls-whole";
        if (d.fluid_partitioned != want_slabs || d.fluid_velocity.size() != r.fluid_velocity.size() ||
            !(fluid_worst <= 1e-9))
          failed = 1;
        if (variant == "walls-z3" && d.fewest_layers != 1) {
          std::printf("no one-layer slab: the variant does not test them\n");
          failed = 1;
        }
        if (variant == "walls-z12" && d.fewest_layers < 4) {
          std::printf("fewer than 4 fluid layers per rank: the variant does not test thick slabs\n");
          failed = 1;
        }
        if (want_slabs && d.cut_stencils == 0) {
          std::printf("no particle's points cross a slab border: the variant does not test the exchange\n");
          failed = 1;
        }
      }
      std::printf("%s\n", failed ? "FAILED" : "passed");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rank %d: %s\n", world.rank(), e.what());
    MpiSession::abort_all(1);
  }
  std::string verdict = failed ? "1" : "0";
  world.broadcast(verdict);
  return verdict == "1" ? 1 : 0;
}
