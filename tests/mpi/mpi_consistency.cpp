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
// layer, whose border faces are next to a wall), "walls-xb" (x-bricks of particles and of the
// fluid grid, 3 x 2 x 6 cells: fluid halos across x, the periodic x-face between two ranks),
// "bricks-xz" (4 ranks, 2 x 1 x 2 bricks of particles and grid: halos across x and z, edges).
//
// With the resolved fluid the grid is cut (docs/mpi.md, stage 2; z-slabs, or bricks like the
// particles in the "b" variants): the test requires that it was, along the axes the variant
// asks for, that some particles' 29 points lie in cells of another rank's part (a border cuts
// their stencils), and compares the whole fluid velocity (every rank's assembled copy on rank 0)
// with the one-rank run's.
//
// Variant "grid-halo" checks the fluid grid's bricks alone: for every brick layout of the rank
// count on a 5 x 4 x 7 grid (uneven cuts), each halo fill of boundary_conditions.hpp on the
// bricks must give every entry of every brick (halo, edges and corners included) exactly the
// value the same fill gives on the whole grid; three solver steps with nonuniform phase fields
// must give the one-rank velocity to round-off, and the gathered checkpoint state
// (gather_whole) the one-rank arrays.
#include <fmt/format.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/core/comm.hpp"
#include "slurry/core/error.hpp"
#include "slurry/coupling/void_fraction.hpp"
#include "slurry/fluid/boundary_conditions.hpp"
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
  const bool bricks = variant == "walls-xb" || variant == "bricks-xz";
  sets.push_back(variant == "walls-whole" ? "fluid.partition=\"whole\""
                 : bricks               ? "fluid.partition=\"bricks\""
                                        : "fluid.partition=\"z-slabs\"");
  if (variant == "walls-x") sets.push_back(fmt::format("domain.decomposition=[{}, 1, 1]", ranks));
  if (variant == "walls-xb") {
    sets.push_back("domain.cells=[3, 2, 6]");
    sets.push_back(fmt::format("domain.decomposition=[{}, 1, 1]", ranks));
  }
  if (variant == "bricks-xz") {
    if (ranks != 4) throw std::runtime_error("variant bricks-xz runs on 4 ranks");
    sets.push_back("domain.decomposition=[2, 1, 2]");
  }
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
  int fewest_layers = 0;               // the thinnest part (z-layers)
  int cut_axes = 0;                    // axes along which the grid is cut (bit d: axis d)
  long long cut_stencils = 0;          // owned particles with points in another rank's cells
};

// Runs the case; the positions end up on rank 0 of `comm`.
// batched: the steps before the sampled one through Simulation::run_steps (one parallel region,
// the ghost update and the rebuild reduction by the master thread), else step() by step().
Outcome run(const Case& c, const Packing& pk, const Comm& comm, std::size_t* migrated, bool batched = false) {
  Simulation sim(c, pk, comm);
  StressSample s;
  if (batched) {
    sim.run_steps(kSteps - 1);
    s = sim.step_sampled();
  } else {
    for (int k = 1; k <= kSteps; ++k) {
      if (k == kSteps) s = sim.step_sampled();
      else sim.step();
    }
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
    const FluidGrid& part = f->local_grid();
    o.fluid_partitioned = comm.sum(f->partitioned() ? 1LL : 0LL) == comm.size();
    o.fewest_layers = static_cast<int>(-comm.max(-static_cast<double>(part.nz())));
    for (int d = 0; d < 3; ++d)
      if (comm.max(part.n(d) < part.n_whole(d) ? 1.0 : 0.0) > 0) o.cut_axes |= 1 << d;
    // The 29 points of each owned particle, located on the whole grid: how many particles give
    // part of their volume to cells beyond their rank's part (an exchange across the border).
    const FluidGrid& whole = f->grid();
    const std::size_t nx = static_cast<std::size_t>(whole.nx()), ny = static_cast<std::size_t>(whole.ny());
    long long cut = 0;
    std::vector<CellShare> shares;
    for (std::size_t i = 0; i < p.owned(); ++i) {
      shares.clear();
      divided_shares(whole, p.position(i), p.radius[i], shares);
      bool out = false;
      for (const CellShare& sh : shares) {
        const int ijk[3] = {static_cast<int>(sh.cell % nx), static_cast<int>((sh.cell / nx) % ny),
                            static_cast<int>(sh.cell / (nx * ny))};
        for (int d = 0; d < 3; ++d)
          if (ijk[d] < part.offset(d) || ijk[d] >= part.offset(d) + part.n(d)) out = true;
      }
      if (out) ++cut;
    }
    o.cut_stencils = comm.sum(cut);
  }
  return o;
}

// Variant "grid-halo": the fluid grid's bricks against the whole grid, for every layout of the
// ranks on a 5 x 4 x 7 grid. Returns the number of failed layouts (on every rank).
int check_grid_halo(const Comm& comm) {
  const std::array<int, 3> cells = {5, 4, 7};
  FluidParams fp;
  fp.box_size = {50e-6, 40e-6, 70e-6};
  fp.cells = cells;
  fp.top_wall_velocity = {0.01, 0.004, 0};
  fp.partition = "bricks";
  const FluidGrid W(fp.box_size, cells);
  const auto value = [](int i, int j, int k) { return std::sin(1.0 + i + 7.0 * j + 49.0 * k); };
  int failures = 0;
  for (int px = 1; px <= comm.size(); ++px)
    for (int py = 1; px * py <= comm.size(); ++py) {
      if (comm.size() % (px * py) != 0) continue;
      const int pz = comm.size() / (px * py);
      if (px > cells[0] || py > cells[1] || pz > cells[2]) continue;
      fp.bricks = {px, py, pz};
      FluidSolver dist(fp, nullptr, comm);
      FluidParams one = fp;
      one.partition = "whole";
      FluidSolver whole(one, nullptr, Comm::self());
      const FluidGrid& g = dist.local_grid();
      const int o[3] = {g.offset(0), g.offset(1), g.offset(2)};
      // 1. Every halo fill, entry by entry against the whole grid (exact: copies and the same
      //    arithmetic on the same values).
      long long wrong = 0, entries = 0;
      for (int fill = 0; fill < 5; ++fill) {
        std::vector<double> fw = W.make_field(-7.0), fl = g.make_field(-7.0);
        W.for_each(0, W.nz(), [&](int i, int j, int k, std::size_t P) { fw[P] = value(i, j, k); });
        g.for_each(0, g.nz(), [&](int i, int j, int k, std::size_t P) { fl[P] = value(o[0] + i, o[1] + j, o[2] + k); });
        const auto apply = [&](const FluidGrid& grid, std::vector<double>& f) {
          if (fill == 0) fill_cell_halo(grid, f);
          else if (fill == 1) fill_cell_halo_linear(grid, f);
          else fill_velocity_halo(grid, fill - 2, f, 0.002, 0.01);
        };
        apply(W, fw);
        apply(g, fl);
        for (int k = -1; k <= g.nz(); ++k)
          for (int j = -1; j <= g.ny(); ++j)
            for (int i = -1; i <= g.nx(); ++i, ++entries)
              if (fl[g.index(i, j, k)] != fw[W.index(o[0] + i, o[1] + j, o[2] + k)]) ++wrong;
      }
      wrong = comm.sum(wrong);
      entries = comm.sum(entries);
      // 2. A few steps of the solver with nonuniform phase fields: the assembled whole velocity
      //    against the one-rank solver's (round-off: the reductions' order), and the gathered
      //    checkpoint state against the one-rank arrays.
      const std::size_t n = W.owned_cells();
      std::vector<double> eps(n), drag(n);
      std::vector<Vec3> solid(n);
      W.for_each(0, W.nz(), [&](int i, int j, int k, std::size_t) {
        const std::size_t c = W.packed_index(i, j, k);
        eps[c] = 0.6 + 0.3 * value(i, j, k);
        drag[c] = 1e6 * (1.0 + value(k, i, j));
        solid[c] = {0.005 * value(j, k, i), 0.001 * value(i, k, j), 0.001 * value(k, j, i)};
      });
      for (FluidSolver* s : {&dist, &whole}) s->initialise_simple_shear();
      for (int step = 0; step < 3; ++step)
        for (FluidSolver* s : {&dist, &whole}) {
          s->set_phase_fields(eps, drag, solid);
          s->step(2e-7);
        }
      double fluid_worst = 0;
      for (int d = 0; d < 3; ++d)
        for (std::size_t P = 0; P < W.storage_size(); ++P)
          fluid_worst =
              std::max(fluid_worst, std::abs(dist.fields().velocity[d][P] - whole.fields().velocity[d][P]) / 0.01);
      fluid_worst = comm.max(fluid_worst);
      const std::unique_ptr<FluidSolver> gathered = dist.gather_whole();
      double gather_worst = 0;
      if (gathered) {
        const FluidFields& a = gathered->fields();
        const FluidFields& b = whole.fields();
        for (std::size_t P = 0; P < W.storage_size(); ++P) {
          for (int d = 0; d < 3; ++d) {
            gather_worst = std::max(gather_worst, std::abs(a.velocity[d][P] - b.velocity[d][P]) / 0.01);
            gather_worst = std::max(gather_worst, std::abs(a.solid_velocity[d][P] - b.solid_velocity[d][P]) / 0.005);
          }
          gather_worst = std::max(gather_worst, std::abs(a.void_fraction[P] - b.void_fraction[P]));
        }
      }
      gather_worst = comm.max(gather_worst);
      const bool ok = wrong == 0 && fluid_worst <= 1e-10 && gather_worst <= 1e-10;
      if (comm.root())
        std::printf("grid-halo %d x %d x %d bricks of 5 x 4 x 7 cells: %lld of %lld halo-fill entries differ from the "
                    "whole grid; after 3 steps the velocity differs by %.3g of the wall speed, the gathered state by "
                    "%.3g: %s\n",
                    px, py, pz, wrong, entries, fluid_worst, gather_worst, ok ? "ok" : "WRONG");
      if (!ok) ++failures;
    }
  // Bricks that do not fit the grid (more bricks than cells along x) are refused, naming the key.
  fp.cells = {1, 4, 7};
  fp.bricks = {comm.size(), 1, 1};
  bool refused = false;
  try {
    FluidSolver bad(fp, nullptr, comm);
  } catch (const InputError& e) {
    refused = std::string(e.what()).find("fluid.partition") != std::string::npos;
  }
  if (comm.root()) std::printf("bricks %d x 1 x 1 on 1 x 4 x 7 cells: %s\n", comm.size(), refused ? "refused" : "NOT refused");
  if (!refused) ++failures;
  return failures;
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  const Comm& world = Comm::world();
  const std::string variant = argc > 1 ? argv[1] : "walls";
  omp_set_num_threads(1);  // the ranks share the cores
  int failed = 0;
  try {
    if (variant == "grid-halo") {
      failed = check_grid_halo(world) > 0 ? 1 : 0;
      if (world.root()) std::printf("%s\n", failed ? "FAILED" : "passed");
      return failed;
    }
    const Case c = test_case(variant, world.size());
    const Packing pk = Simulation::make_packing(c);
    std::size_t migrated = 0;
    const Outcome d = run(c, pk, world, &migrated);
    // run_steps on the same ranks: the same trajectory to the bit.
    const Outcome db = run(c, pk, world, nullptr, true);
    if (world.root()) {
      bool batched_same = db.position.size() == d.position.size() && db.shear_stress == d.shear_stress &&
                          db.fluid_velocity == d.fluid_velocity;
      for (const auto& [id, x] : d.position) {
        const auto it = db.position.find(id);
        batched_same = batched_same && it != db.position.end() && it->second.x == x.x && it->second.y == x.y &&
                       it->second.z == x.z;
      }
      std::printf("run_steps on %d ranks: %s step()'s trajectory\n", world.size(),
                  batched_same ? "bit-identical to" : "DIFFERS from");
      if (!batched_same) failed = 1;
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
        std::printf("fluid: %s (cut along%s%s%s), thinnest part %d layers, %lld particles with points in another "
                    "rank's part, largest fluid velocity difference %.3g of the wall speed\n",
                    d.fluid_partitioned ? "partitioned" : "NOT partitioned", d.cut_axes & 1 ? " x" : "",
                    d.cut_axes & 2 ? " y" : "", d.cut_axes & 4 ? " z" : "", d.fewest_layers, d.cut_stencils, fluid_worst);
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
        const int want_axes = variant == "walls-xb" ? 1 : variant == "bricks-xz" ? 5 : want_slabs ? 4 : 0;
        if (d.cut_axes != want_axes) {
          std::printf("the grid is not cut along the axes the variant asks for\n");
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
