#include "slurry/coupling/frozen_bed.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "slurry/core/error.hpp"
#include "slurry/coupling/fluid_particle_coupling.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/fluid/reference_solutions.hpp"
#include "slurry/particles/packing.hpp"

namespace slurry {
namespace {

constexpr double kEta = 1e-3, kRho = 1e3, kU = 0.5e-3;
constexpr double kA1 = 5e-6, kA2 = 7e-6;
double sphere_volume(double a) { return 4.0 / 3.0 * std::numbers::pi * a * a * a; }

FluidParams bed_fluid(std::array<int, 3> cells, Vec3 size) {
  FluidParams f;
  f.cells = cells;
  f.box_size = size;
  f.top_wall_velocity = {kU, 0, 0};
  f.viscosity = kEta;
  f.density = kRho;
  return f;
}

}  // namespace

FrozenBed dense_bed(Vec3 box, double phi, std::uint64_t seed) {
  PackingRequest req;
  req.box = box;
  req.walls_z = true;
  req.radii = {kA1, kA2};
  req.volume_shares = {0.5, 0.5};
  req.volume_fraction = phi;
  req.seed = seed;
  const Packing pk = generate_packing(req);
  return {pk.position, pk.radius, box};
}

FrozenBed dilute_bed(Vec3 box, double phi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  const double V = box.x * box.y * box.z;
  const auto n5 = static_cast<std::size_t>(std::lround(0.5 * phi * V / sphere_volume(kA1)));
  const auto n7 = static_cast<std::size_t>(std::lround(0.5 * phi * V / sphere_volume(kA2)));
  std::vector<double> radii(n7, kA2);
  radii.insert(radii.end(), n5, kA1);
  FrozenBed bed{{}, {}, box};
  for (const double r : radii) {
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const Vec3 c{box.x * u01(rng), box.y * u01(rng), r + (box.z - 2 * r) * u01(rng)};
      bool ok = true;
      for (std::size_t s = 0; s < bed.position.size() && ok; ++s) {
        Vec3 d = c - bed.position[s];
        d.x -= box.x * std::nearbyint(d.x / box.x);
        d.y -= box.y * std::nearbyint(d.y / box.y);
        ok = norm(d) >= r + bed.radius[s];
      }
      if (ok) {
        bed.position.push_back(c);
        bed.radius.push_back(r);
        placed = true;
      }
    }
    if (!placed) throw RuntimeFailure("dilute_bed: random sequential addition found no room; phi too high for it");
  }
  return bed;
}

FrozenBedResult shear_through_frozen_bed(const FrozenBed& bed, double h) {
  const Vec3 L = bed.box;
  const std::array<int, 3> cells{static_cast<int>(std::lround(L.x / h)), static_cast<int>(std::lround(L.y / h)),
                                 static_cast<int>(std::lround(L.z / h))};
  FluidSolver fluid(bed_fluid(cells, L));
  ParticleSet p;
  p.resize(bed.position.size());
  for (std::size_t r = 0; r < p.size(); ++r) {
    p.set_position(r, bed.position[r]);
    p.radius[r] = bed.radius[r];
    const double m = kRho * sphere_volume(bed.radius[r]);
    p.inv_mass[r] = 1.0 / m;
    p.inv_inertia[r] = 1.0 / (0.4 * m * bed.radius[r] * bed.radius[r]);
    p.id[r] = static_cast<std::int64_t>(r);
  }
  FluidParticleCoupling coupling(fluid.grid(), fluid.params());
  // Explicit parts (the deferred viscous correction) limit dt to ~ rho h^2 / (12 eta_BG,max); the
  // solver's estimate reads the viscosities of its last step, hence one tiny step first. The bed
  // relaxes at n beta/(eps rho) >= 1.6e4 /s (phi = 0.1) and across the layer in rho xi^2/eta:
  // stepping until u changes by < 1e-7 U in 20 steps reaches the steady state.
  coupling.to_fluid(p, fluid);
  fluid.step(1e-9);
  FrozenBedResult res;
  res.time_step = 0.5 * fluid.max_stable_time_step();
  FluidZProfile before = fluid.z_profile();
  double change = 1;
  for (; res.steps < 4000 && change > 1e-7; ++res.steps) {
    coupling.to_fluid(p, fluid);  // beta follows the slip (Re <= 3e-3)
    fluid.step(res.time_step);
    if (res.steps % 20 == 19) {
      const FluidZProfile now = fluid.z_profile();
      change = 0;
      for (std::size_t k = 0; k < now.z.size(); ++k) change = std::max(change, std::abs(now.u_x[k] - before.u_x[k]) / kU);
      before = now;
    }
  }
  res.converged = change <= 1e-7;
  const FluidZProfile prof = fluid.z_profile();

  // 1-D reference: layer means of eps and n beta of the same bed.
  const FluidGrid& g = fluid.grid();
  const int nz = g.nz();
  std::vector<double> eps1(nz, 0), nb1(nz, 0);
  double sum_phi = 0, sum_phi2 = 0;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const double e = coupling.void_fraction()[g.packed_index(i, j, k)];
        eps1[k] += e;
        nb1[k] += coupling.drag_coefficient()[g.packed_index(i, j, k)];
        if (k > 0 && k < nz - 1) {
          sum_phi += 1 - e;
          sum_phi2 += (1 - e) * (1 - e);
        }
      }
    eps1[k] /= g.nx() * g.ny();
    nb1[k] /= g.nx() * g.ny();
  }
  const double inner = static_cast<double>(std::max(1, (nz - 2) * g.nx() * g.ny()));
  res.phi_cell_sd = std::sqrt(std::max(0.0, sum_phi2 / inner - std::pow(sum_phi / inner, 2)));
  FluidSolver f1(bed_fluid({1, 1, nz}, L));
  f1.set_phase_fields(eps1, nb1, std::vector<Vec3>(nz));
  for (int s = 0; s < 6; ++s) f1.step(1.0);  // 1-D: implicit steps to the steady state
  const FluidZProfile prof1 = f1.z_profile();

  // Eq. (59) with the drag actually applied (low-Re Di Felice, docs/physics_fluid.md): for the
  // bidisperse bed n beta = 4.32 eta eps^-2.7 sum_s phi_s / a_s^2 at the bed's own phi.
  double solid = 0, sum_phi_over_a2 = 0;
  for (double r : bed.radius) {
    solid += sphere_volume(r);
    sum_phi_over_a2 += sphere_volume(r) / (r * r);
  }
  const double V = L.x * L.y * L.z;
  res.phi_bed = solid / V;
  const double eps = 1 - res.phi_bed;
  const double nbeta = 4.32 * kEta * std::pow(eps, -2.7) * sum_phi_over_a2 / V;
  res.xi = brinkman_length(res.phi_bed, kEta, 2.5, 7.6, nbeta);
  res.wall_velocity = kU;
  res.width_exact = res.xi * std::tanh(L.z / (2 * res.xi));
  for (int k = 0; k < nz; ++k) {
    const double ref = brinkman_velocity(prof.z[k], L.z, kU, res.xi);
    res.z.push_back(prof.z[k]);
    res.u_x.push_back(prof.u_x[k]);
    res.u_x_layers.push_back(prof1.u_x[k]);
    res.u_x_eq59.push_back(ref);
    res.phi_layer.push_back(1 - eps1[k]);
    res.node_error_59 = std::max(res.node_error_59, std::abs(prof.u_x[k] - ref) / kU);
    res.node_error_1d = std::max(res.node_error_1d, std::abs(prof.u_x[k] - prof1.u_x[k]) / kU);
    res.width_3d += prof.u_x[k] * h / kU;
    res.width_1d += prof1.u_x[k] * h / kU;
    res.width_59 += ref * h / kU;
  }
  res.clamped_cells = coupling.clamped_cells();
  res.cells = g.owned_cells();
  return res;
}

}  // namespace slurry
