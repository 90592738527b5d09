#pragma once
// Convective term of Eq. (2), div(eps rho <u>_e <u>_e), explicit and conservative on the MAC
// grid: the mass fluxes m_e = eps_f u_e (the ones that satisfied Eq. (1) at the last step)
// are averaged to the faces of the d-momentum control volume, the advected u_d is the
// central average. Re is tiny in the shear cell; the term is kept so that the solver stays
// valid for inertial flows (stability: FluidSolver::max_stable_time_step()).
#include "slurry/fluid/viscous_stress.hpp"

namespace slurry {

// out = div(rho m u_d) on the unknown d-faces; m and u with filled halos.
void convective_term(const FluidGrid& g, int d, double rho, const FaceVector& m, const FaceVector& u,
                     std::vector<double>& out);

}  // namespace slurry
