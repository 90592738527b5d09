#pragma once
// Shear flow through a motionless random bed of real particles (Sec. VI.A.2, Eqs. 59-60,
// Fig. 3): the void fraction by the divided approach, Di Felice drag per cell, the top wall
// moving. Used by `slurry validate porous_medium` (variants bed_phi0.55, bed_phi0.10) and by
// tests/validation/test_coupling_cases.cpp. docs/physics_coupling.md discusses the numbers.
#include <cstdint>
#include <vector>

#include "slurry/core/vec3.hpp"

namespace slurry {

struct FrozenBed {
  std::vector<Vec3> position;
  std::vector<double> radius;
  Vec3 box;  // periodic in x and y, walls at z = 0 and z = box.z
};

// The paper's bidisperse 5/7 um mixture (equal volumes), non-overlapping inside the walls: a
// packing from the generator (dense beds) or random sequential addition (dilute beds).
FrozenBed dense_bed(Vec3 box, double phi, std::uint64_t seed);
FrozenBed dilute_bed(Vec3 box, double phi, std::uint64_t seed);

struct FrozenBedResult {
  std::vector<double> z, u_x;        // cell-layer means of the 3-D solution (m, m/s)
  std::vector<double> u_x_layers;    // 1-D solve with the layer means of eps and n beta
  std::vector<double> u_x_eq59;      // Eq. (59) at the bed's phi with the implemented drag
  std::vector<double> phi_layer;     // layer mean of the divided-approach solid fraction
  double phi_bed = 0;                // solid volume / box volume
  double xi = 0;                     // Brinkman length of Eq. (59) (m)
  double wall_velocity = 0;
  // Boundary-layer widths int u dz / U by the midpoint rule over the cells (the same quadrature
  // for all three), and Eq. (59)'s exact width xi tanh(Lz / 2 xi).
  double width_3d = 0, width_1d = 0, width_59 = 0, width_exact = 0;
  double node_error_59 = 0, node_error_1d = 0;  // max over layers |u - u_ref| / U
  double phi_cell_sd = 0;                       // cell-to-cell spread of phi (interior layers)
  std::size_t clamped_cells = 0, cells = 0;
  int steps = 0;
  double time_step = 0;
  bool converged = false;  // u changed by < 1e-7 U over 20 steps
};

// Cubic cells of side h, eta_e = 1e-3 Pa s, rho_e = 1e3 kg/m^3, U_wall = 0.5 mm/s (particle
// Reynolds number below 3e-3), particles at rest.
FrozenBedResult shear_through_frozen_bed(const FrozenBed& bed, double h);

}  // namespace slurry
