#pragma once
// Reading the fluid's effective stress and rotation for the particles (read-only access to
// FluidSolver::fields() and grid(); nothing in fluid/ is changed).
//
// Buoyancy, Eq. (14): f_b,r = -V_p div <S>*_e with <S>*_e = p I - tau (fluid_solver.hpp,
// viscous_stress.hpp), i.e. div <S>*_e = grad p - div tau. Both are evaluated on the MAC faces
// exactly as the fluid solver evaluates them in its momentum balance ((p_P - p_{P-e})/h and
// viscous_stress.hpp `stress_divergence`), then brought to the cell centres as the mean of the
// cell's two faces per component. On the wall cells the z-component uses the one interior face
// only: the wall face carries no momentum unknown (w = 0) and its pressure "gradient" is the
// zero-gradient ghost, not a physical gradient (averaging with it would halve the hydrostatic
// buoyancy of a particle in a wall cell).
//
// Why cell centres and not a trilinear interpolation of the face values: the particles receive
// div S* with the same 29-point weights as their volume is given to the cells, so that
// sum_r V_r div S*(r) = sum_cells phi_c V_c div S*_c — the buoyancy the particles receive is
// the reaction of the -eps div S* that the fluid momentum balance (Eq. 2 with Eq. 13) keeps,
// cell by cell (x, y exactly, by summation by parts over the periodic faces).
#include <array>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/fluid/fluid_solver.hpp"

namespace slurry {

// div <S>*_e = grad p - div tau per owned cell (packed order), N/m^3.
void effective_stress_divergence(const FluidSolver& fluid, std::vector<Vec3>& div_stress);

// Mean angular velocity of the fluid at x, Eq. (25): <omega>_e = (1/2) curl <u>_e, from central
// differences of FluidSolver::velocity_at over +-h/2 in each direction (one-sided where the
// stencil would cross a wall). Exact for a linear velocity field.
Vec3 fluid_rotation_at(const FluidSolver& fluid, const Vec3& x);

}  // namespace slurry
