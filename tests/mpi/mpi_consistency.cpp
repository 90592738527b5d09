// A distributed run against the one-rank run of the same case (docs/mpi.md): started by
// `mpirun -np N mpi_consistency VARIANT` (ctest: tests/CMakeLists.txt, label "mpi"). Every
// rank runs its brick; rank 0 also runs the whole case alone (a one-rank communicator in the
// same process) and compares, after 200 DEM steps of the full model (resolved fluid, contact
// with friction, lubrication, repulsion), every particle's position (within 1e-9 of its
// coordinate, the coordinate taken at least one particle radius) and the contact count.
// Variants: "walls" (the automatic layout: z-slabs), "walls-x" (x-bricks: the shear carries
// particles across the rank borders and the periodic x-face, so particles migrate with their
// contact histories), "lees-edwards" (z-slabs across the sliding periodic face; with the
// prescribed shear flow, as the resolved fluid needs walls).
#include <fmt/format.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/core/comm.hpp"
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
  if (variant == "walls-x") sets.push_back(fmt::format("domain.decomposition=[{}, 1, 1]", ranks));
  if (variant == "lees-edwards") {  // the resolved fluid needs walls: the prescribed shear here
    sets.push_back("domain.boundary=\"lees-edwards\"");
    sets.push_back("fluid.model=\"prescribed\"");
  }
  return apply_overrides(default_case(), sets);
}

struct Outcome {
  std::map<long long, Vec3> position;  // by id
  double contacts = 0, shear_stress = 0;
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
