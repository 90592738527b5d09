#pragma once
// The pressure projection's CG (Eq. (1) enforced through the pressure, docs/physics_fluid.md §3)
// preconditioned by the exact inverse of the plane-averaged operator, solved by an x-y
// eigen-transform and z-tridiagonal solves. The default PressureSolver.
//
// Why: the z-line preconditioner (line_pressure_solver.hpp) takes the couplings along z and the
// plane means exactly but treats the x, y couplings by the diagonal, which leaves ~41 iterations
// per solve in the Table I bench (the x-y modes of the 7 x 7 periodic planes, eigenvalues of M^-1 A
// from ~0.19 to ~2). Here the preconditioner is
//     M^-1 = A_s^+,
// A_s the operator -div(c_s grad) of the same MAC stencil whose face coefficients c_s are the
// plane averages of c: per layer k, cx_k = mean over the plane of c_x, cy_k = mean of c_y, and per
// z-face K, cz_K = mean of c_z. A_s is separable: with Q_x, Q_y the orthonormal eigenvectors of
// the periodic second difference on nx and ny points (constant, cos/sin pairs, and (-1)^i for an
// even n; eigenvalues l_m = 2 - 2 cos(2 pi m / n)), Q^T A_s Q is, for each x-y mode (m, n), a
// tridiagonal matrix in z:
//     T_kk = cx_k l_m / hx^2 + cy_k l_n / hy^2 + (cz_k + cz_{k+1}) / hz^2,   T_k,k-1 = -cz_k / hz^2,
// solved by Thomas (factorised once per set_coefficients, pivots as sums of non-negative terms as
// in the line solver). The mode (0, 0) is the singular 1-D Neumann problem (the constants); it
// equals the Galerkin plane problem R A R^T (R = sum over each plane: the x, y parts cancel and
// the plane-summed z-couplings are N cz_K), so it is solved exactly as the line solver's plane
// correction (flux integrated from the bottom wall, constant null space projected out):
// M^-1 = Q (T^-1 on the modes != (0, 0)) Q^T + R^T A_c^+ R. M^-1 is symmetric positive
// semi-definite with the constants as its only null space, as the operator: CG on the zero-mean
// subspace.
//
// Where c is uniform on every plane, A_s = A and CG converges in one iteration. Otherwise, since
// x^T A x / x^T A_s x lies between the smallest and largest face ratio c / c_s, the condition
// number is at most max(c / c_s) / min(c / c_s), whatever the grid's size or aspect ratio.
//
// Cost per iteration: the transforms are dense products (no FFT: the planes of this code are
// small), each axis folded into its even and odd parts (about (nx + ny) / 2 multiply-adds per cell
// each way), on the residual stored as columns over the layers; in all about 1.65 line-solver
// iterations, for 3 times fewer iterations in the Table I bench (13.7 against 41). Where the
// planes are large (nx + ny > kMaxSpectralWidth), on a brick cut in x or y (the transform needs
// whole planes), or where the plane-averaged problem is singular or not finite (a closed plane,
// no x or no y coupling in any layer, NaN), the solver is the line solver (LinePcgPressureSolver
// with the plane correction) instead, decided at each set_coefficients (over all ranks together).
//
// A z-slab of a distributed run (whole x-y planes) keeps the transform: its z-tridiagonals stop at
// the slab (the coupling to the neighbouring slab's layer stays on the diagonal: block-Jacobi, no
// communication; their mode (0, 0) is then regular and kept), and the plane correction is the
// global one (one sum of nz numbers per iteration).
#include <array>
#include <string>
#include <vector>

#include "slurry/fluid/line_pressure_solver.hpp"
#include "slurry/fluid/pressure_solver.hpp"

namespace slurry {

class SpectralPcgPressureSolver final : public PressureSolver {
 public:
  // Planes wider than this (nx + ny) take the line solver: the dense transforms cost nx + ny
  // per cell.
  static constexpr int kMaxSpectralWidth = 64;

  void set_coefficients(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c) override;
  KrylovStats solve(const std::vector<double>& f, std::vector<double>& x, double threshold,
                    int max_iterations) override;
  std::string name() const override { return active_ ? "xy-spectral-pcg" : fallback_.name(); }

  // Whether the last set_coefficients chose the spectral preconditioner (else the line solver).
  bool spectral_active() const { return active_; }
  // z = M^-1 r on the owned cells (only where spectral_active()); returns the global sum of r z.
  // No halo entry is read or written.
  double apply_preconditioner(const std::vector<double>& r, std::vector<double>& z);

  // One periodic axis of the transform: its eigenvectors, folded into an even and an odd block
  // (spectral_pressure_solver.cpp, periodic_axis).
  struct Axis {
    int n = 0, h = 0, ne = 0;                  // points, cos/sin pairs, size of the even block
    std::vector<double> lambda;                // eigenvalue per mode, even block first
    std::vector<double> we, wet, wo, wot;      // even block (ne x ne), odd block (h x h), transposes
  };

 private:
  bool factorise(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c);  // collective
  bool factorise_modes(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c);  // local
  void plane_correction(const std::vector<double>& r);

  const FluidGrid* grid_ = nullptr;
  const std::array<std::vector<double>, 3>* c_ = nullptr;
  bool active_ = false;
  LinePcgPressureSolver fallback_;
  int nx_ = 0, ny_ = 0, nm_ = 0;      // plane size, nm = nx ny modes (index n nx + m)
  Axis ax_, ay_;                      // the x and y transforms
  std::vector<double> mm_, ip_;       // per mode and local layer ([q nz + k]): Thomas multiplier m_k, 1 / pivot
  std::vector<double> col_, hat_;     // the residual as columns over the layers, and scratch (nm nz each)
  std::vector<double> plane_b_, plane_s_, plane_c_;  // the plane correction, as in the line solver
  std::vector<double> rhs_;
  KrylovWork work_;
};

}  // namespace slurry
