#pragma once
// Boundary conditions, applied by filling the halo (layout: fluid_grid.hpp). Periodic in x, y
// (FluidGrid::fill_xy_halo); in z:
//  - fluid velocity, tangential components (u, v): no slip through a mirrored ghost,
//    u(-1) = 2 U_bottom - u(0), u(nz) = 2 U_top - u(nz-1), so that a centred difference across
//    the wall is (u(0) - U_wall) / (h/2) and linear interpolation gives U_wall on the wall;
//  - fluid velocity, normal component w: w = 0 on the wall faces k = 0 and k = nz;
//  - void fraction, drag coefficient, viscosities, pressure: zero normal gradient;
//  - solid velocity: linear extrapolation (ghost = 2 c(0) - c(1)), so that the mixture velocity
//    of Eq. (38) has the wall value eps U_wall + phi u_p(wall) to second order; a solid phase
//    moving with a linear profile then gives an exactly linear mixture velocity.
// On a brick of a distributed run (fluid_grid.hpp) each function also fills the halo facing a
// neighbouring brick (FluidGrid::exchange_z, fill_xy_halo), so it is collective over the bricks;
// the wall conditions apply only on the bricks that hold the walls.
#include <array>
#include <vector>

#include "slurry/fluid/fluid_grid.hpp"

namespace slurry {

// Cell field, zero normal gradient at the walls.
void fill_cell_halo(const FluidGrid& g, std::vector<double>& f);
// Cell field, linear extrapolation to the z-ghosts.
void fill_cell_halo_linear(const FluidGrid& g, std::vector<double>& f);
// Component d of a face velocity: d = 0, 1 mirrored about the wall values (bottom, top); d = 2
void fill_velocity_halo(const FluidGrid& g, int d, std::vector<double>& f, double bottom, double top);
// Arithmetic mean of a (halo-filled) cell field onto the d-faces, halo included.
void cell_to_faces(const FluidGrid& g, int d, const std::vector<double>& cell, std::vector<double>& face);

}  // namespace slurry
