#pragma once
// Parameters of the volume-averaged fluid solver (SI units). The names follow the case file
// keys (docs/physics_fluid.md lists them); validate() refuses anything that cannot work.
#include <array>
#include <string>

#include "slurry/core/vec3.hpp"

namespace slurry {

struct FluidParams {
  Vec3 box_size{0.23e-3, 0.23e-3, 1e-3};   // domain.size: Lx, Ly, Lz (Table I)
  std::array<int, 3> cells{7, 7, 33};      // domain.cells: nx, ny, nz (Table I)
  double viscosity = 1e-3;                 // fluid.viscosity: eta_e (Pa s)
  double density = 1e3;                    // fluid.density: rho_e (kg/m^3)
  Vec3 gravity{0, 0, 0};                   // fluid.gravity: g (m/s^2), enters as eps rho g
  Vec3 top_wall_velocity{0.5, 0, 0};       // domain.wall_velocity: wall at z = Lz (z-part 0)
  double bg_D = 2.5;                       // fluid.bg_D: Eq. (42)
  double bg_F = 7.6;                       // fluid.bg_F: Eq. (42)
  bool convection = true;                  // fluid.convection: keep div(eps rho u u)
  // Linear solvers stop when max|residual| <= tolerance * (scale of the right-hand side).
  double momentum_tolerance = 1e-12;       // fluid.momentum_tolerance
  double pressure_tolerance = 1e-12;       // fluid.pressure_tolerance
  int max_iterations = 20000;              // fluid.max_iterations (per linear solve)
  std::string partition = "auto";          // fluid.partition: "auto", "whole", "bricks" or "z-slabs" (several ranks)
  // The particles' domain decomposition px x py x pz (domain.decomposition, as chosen for the
  // run): "bricks" and "auto" cut the grid like it. {0, 0, 0}: not given (z-slabs).
  std::array<int, 3> bricks{0, 0, 0};
};

// fluid.partition = "auto" cuts the grid like the particles from this many cells per rank on. Below it
// each rank solves the whole (small) grid: the slabs' solves synchronise the ranks a few hundred
// times per fluid step (every CG iteration's reductions and halo swaps), which costs more than
// the redundant work on a small grid (docs/mpi.md, stage 2: a 2 x 2 x 12 grid on 2 ranks of a
// loaded 2-core machine ran 11x slower cut than whole; Table I's 7 x 7 x 33 = 1617 cells stay whole).
inline constexpr long kAutoPartitionCellsPerRank = 4096;

// Throws InputError (key, value, allowed) for the first bad parameter.
void validate(const FluidParams& p);

}  // namespace slurry
