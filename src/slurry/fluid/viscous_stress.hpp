#pragma once
// Viscous part of the fluid effective stress <S>*_e, Eqs. (37)-(42), in the general form of
// Eq. (37), with the mixture velocity <u>_v = eps <u>_e + phi <u>_p of Eq. (38):
//
//   <S>*_e = <p>_e I - tau,
//   tau    = eta_e gammadot(<u>_v) + (eta_BG - eta_e) gammadot(<u>_e),   gammadot(w) = grad w + grad w^T
//
// The first term is eps <sigma>_e of Eq. (37) (Joseph et al.), the second the particle-presence
// part n<A>*_e of Eq. (39) extended from Einstein's 5/2 phi to Batchelor-Green, Eq. (42).
// For <u>_p = <u>_e it is eta_BG gammadot(<u>_e), i.e. Eq. (40) with eta_m = eta_BG.
//
// Time discretisation (fluid_solver.cpp): the part
//     L_d(u) = div( mu_eff grad u_d ),   mu_eff = eta_e eps + (eta_BG - eta_e) = eta_BG - phi eta_e,
// is implicit (one SPD Helmholtz problem per component); the rest, div tau - L_d(u) (the
// transposed gradients, the grad eps and solid-velocity terms), is explicit (deferred
// correction). For a uniform bed at rest the explicit rest vanishes and the 1-D balance is
// eps d/dz[(eta_BG - phi eta_e) du/dz] = n beta u, the equation behind Eq. (60).
//
// MAC locations: tau_dd at cell centres, tau_de (d != e) on the cell edges; the viscosities
// live in the cells and are averaged arithmetically to the edges (four cells).
#include <array>
#include <vector>

#include "slurry/fluid/fluid_fields.hpp"
#include "slurry/fluid/fluid_grid.hpp"

namespace slurry {

// First owned-unknown z-layer and one past the last for velocity component d. The z-face k = 0
// is the bottom wall only on the slab holding it; above another slab it is the border face,
// owned (the face k = nz is the next slab's k = 0, or the top wall).
inline int velocity_k_begin(const FluidGrid& g, int d) { return d == 2 && g.bottom_wall() ? 1 : 0; }
inline int velocity_k_end(const FluidGrid& g, int) { return g.nz(); }

// mu on the +e edge of the d-face P (average of the four cells around the edge).
inline double edge_average(const std::vector<double>& cell, std::size_t P, std::size_t sd, std::size_t se) {
  return 0.25 * (cell[P] + cell[P - sd] + cell[P + se] + cell[P - sd + se]);
}

// out = L_d(u_d) on the unknown d-faces; u_d must have its halo filled (walls included).
void implicit_viscous_term(const FluidGrid& g, int d, const std::vector<double>& mu_eff,
                           const std::vector<double>& u_d, std::vector<double>& out);

// out = (div tau)_d on the unknown d-faces. u: fluid velocity, v: mixture velocity (Eq. 38),
// both with filled halos; eta_extra = eta_BG - eta_e per cell (halo filled).
void stress_divergence(const FluidGrid& g, int d, double eta_e, const std::vector<double>& eta_extra,
                       const FaceVector& u, const FaceVector& v, std::vector<double>& out);

// q = a p - L_d(p) with homogeneous wall values (fills p's halo first): the predictor operator.
void apply_momentum_operator(const FluidGrid& g, int d, const std::vector<double>& mu_eff,
                             const std::vector<double>& a, std::vector<double>& p, std::vector<double>& q);

// The same operators from the face viscosities of L_d, computed once per step (the edge averages
// are then not recomputed at every application): kf[e][P], e != d, is mu_eff on the +e face of the
// control volume of the d-face P (edge_average(mu_eff, P, s_d, s_e)); for e == d that face is the
// cell P itself and mu_eff is read directly (kf[d] is left empty). The -e face of P is
// kf[e][P - s_e]. Filled wherever the stencil stays inside the storage; mu_eff's halo filled.
void momentum_face_viscosities(const FluidGrid& g, int d, const std::vector<double>& mu_eff, FaceVector& kf);
// L_d(u_d), and a p - L_d(p), from kf: the same operations in the same order as the forms above,
// so the same bits, along whole layers (the x-halo entries between a layer's rows ride along,
// as in apply_negative_poisson: out and q get values of no meaning there).
void implicit_viscous_term(const FluidGrid& g, int d, const std::vector<double>& mu_eff, const FaceVector& kf,
                           const std::vector<double>& u_d, std::vector<double>& out);
void apply_momentum_operator(const FluidGrid& g, int d, const std::vector<double>& mu_eff, const FaceVector& kf,
                             const std::vector<double>& a, std::vector<double>& p, std::vector<double>& q);

// Inverse diagonal of that operator, for the Jacobi preconditioner.
void momentum_inverse_diagonal(const FluidGrid& g, int d, const std::vector<double>& mu_eff,
                               const std::vector<double>& a, std::vector<double>& inv_diag);

// The same from the face viscosities (the same bits).
void momentum_inverse_diagonal(const FluidGrid& g, int d, const std::vector<double>& mu_eff, const FaceVector& kf,
                               const std::vector<double>& a, std::vector<double>& inv_diag);

// The wall contribution moved to the right-hand side: for a tangential component d (0, 1) and
// wall velocities (bottom, top), rhs += 2 mu_wall U_wall / hz^2 on the wall-adjacent faces.
void add_wall_velocity_terms(const FluidGrid& g, int d, const std::vector<double>& mu_eff, double bottom,
                             double top, std::vector<double>& rhs);

// The fluid shear stress tau_xz (or tau_yz for d = 1) on the wall, averaged over the wall (Pa).
double wall_shear_stress(const FluidGrid& g, int d, bool top, double eta_e, const std::vector<double>& eta_extra,
                         const FaceVector& u, const FaceVector& v);

}  // namespace slurry
