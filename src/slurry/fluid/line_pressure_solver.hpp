#pragma once
// The pressure projection's CG (Eq. (1) enforced through the pressure, docs/physics_fluid.md §3)
// preconditioned by z-lines: M holds the operator's couplings along z within each (i, j) column
// and, on the diagonal, the whole diagonal of -div(c grad) (the x, y parts as JacobiPcgPressureSolver
// builds them), plus a coarse correction on the x-y-plane means (below). Why: the grids of the
// paper are long between the walls (7 x 7 x 33 cells) and short across the periodic x, y, so the
// slow modes of Jacobi-PCG are smooth in z (97 iterations per solve in the Table I bench); M
// takes the z-couplings exactly, the plane correction the modes M cannot (41 iterations).
//
// M per column, rows k = 0 .. nz-1 of the local grid, b_k = c_z(k) / h_z^2 the coupling through
// the z-face below cell k (k >= 1):
//     M_kk = e_k + b_k + b_{k+1},   M_k,k-1 = M_k-1,k = -b_k,
// e_k = the x, y part of the diagonal, plus, at k = 0 and k = nz-1, the coupling through the
// face to the halo layer (0 at a wall; on a brick of a distributed run the face to the
// neighbouring brick: M drops that coupling but keeps it on the diagonal, i.e. block
// line-Jacobi, needing no communication). M is symmetric and weakly diagonally dominant, so
// positive definite on every run of cells linked by b > 0 that has some e_k > 0; a run whose e
// are all 0 (no x, y coupling at all: a column cut off from the rest) would make M singular, and
// M is its diagonal there (the Jacobi one, inverse 0 where the diagonal is 0).
//
// Plane correction. M alone leaves one family of slow modes: those constant over each x-y
// plane and smooth in z. For them the x, y couplings of the operator cancel while M keeps the
// x, y part of the diagonal, ~4/h^2, against a z-eigenvalue ~(pi/n_z)^2/h^2: the condition number
// stays that of Jacobi (the lines alone: 96.5 -> 78.6 iterations per solve in the Table I
// bench, 104 -> 85 on the unit test's random problem on that grid). The preconditioner
// therefore adds the exact solve on the plane means, the additive two-level form
//     M^-1 + R^T A_c^+ R,   R = sum over each x-y plane, A_c = R A R^T,
// A_c the 1-D Neumann operator of the plane-summed z-couplings B_K (the x, y parts cancel
// exactly), solved by integrating the flux from the bottom wall, its constant null space
// projected out (A_c^+). Both terms are symmetric, the first positive definite: the sum is SPD.
// On a distributed run the plane sums are one global sum of n_z(whole) numbers per iteration,
// and every rank solves the same 1-D problem. It is off (the lines only) where some interior
// B_K is 0 (the problem splits) or not finite.
//
// Factorisation M = L D L^T (Thomas, once per set_coefficients), L unit lower bidiagonal with
// L_k,k-1 = -m_k, m_k = b_k / d_{k-1}; the pivots are computed as d_k = t_k + b_{k+1} with
// t_k = e_k + m_k t_{k-1} (t_0 = e_0): a sum of non-negative terms, so no cancellation even
// where e_k << b_k (in exact arithmetic t_k = d_k - b_{k+1}).
#include <array>
#include <string>
#include <vector>

#include "slurry/fluid/pressure_solver.hpp"

namespace slurry {

// The coarse correction on the x-y-plane sums, c = R^T A_c^+ R r (below), one value per local
// layer into plane_c; plane_b holds B_K of the whole grid's faces, s is scratch of nz_whole
// values. Shared by LinePcgPressureSolver and SpectralPcgPressureSolver.
void plane_coarse_correction(const FluidGrid& g, const std::vector<double>& r, const std::vector<double>& plane_b,
                             std::vector<double>& s, std::vector<double>& plane_c);

class LinePcgPressureSolver final : public PressureSolver {
 public:
  // plane_correction: add the coarse correction on the x-y-plane means (below), on by default.
  explicit LinePcgPressureSolver(bool plane_correction = true) : plane_correction_(plane_correction) {}
  void set_coefficients(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c) override;
  KrylovStats solve(const std::vector<double>& f, std::vector<double>& x, double threshold,
                    int max_iterations) override;
  std::string name() const override { return plane_correction_ ? "zline-plane-pcg" : "zline-pcg"; }

  // z = M^-1 r on the owned cells (forward and backward substitution per column), plus the
  // plane correction where it is on; returns the global sum of r z. Also writes z in the x-halo
  // entries between a layer's rows (values of no meaning: M's factors are 0 there); no other
  // halo entry is read or written.
  double apply_preconditioner(const std::vector<double>& r, std::vector<double>& z);
  // Whether the plane correction is in use (on, and every interior z-plane has a coupling > 0).
  bool plane_correction_active() const { return plane_active_; }
  // y = M x on the owned cells (the tests check M^-1 M = 1 with it).
  void apply_line_operator(const std::vector<double>& x, std::vector<double>& y) const;

 private:
  void factor_column(int i, int j);
  double excess(std::size_t P, int k) const;  // e_k of cell P
  double coupling(std::size_t P) const;       // b of the z-face below P
  double diagonal(std::size_t P) const;       // the full diagonal of -div(c grad) at P

  const FluidGrid* grid_ = nullptr;
  const std::array<std::vector<double>, 3>* c_ = nullptr;
  double ih2_[3] = {0, 0, 0};
  std::vector<double> m_;        // m_k at the cell's index (0 at k = 0 and where M is diagonal)
  std::vector<double> inv_piv_;  // 1 / d_k (0 where d_k = 0)
  std::vector<unsigned char> diagonal_only_;  // 1 in the runs where M is its diagonal
  void plane_correction(const std::vector<double>& r);

  bool plane_correction_ = true, plane_active_ = false;
  std::vector<double> plane_b_;    // B_K = sum over plane K of c_z / h_z^2 (whole-grid face K)
  std::vector<double> plane_s_;    // per whole-grid layer: sums of r, then the coarse solution
  std::vector<double> plane_c_;    // per local layer: the correction R^T A_c^+ R r (0 when off)
  std::vector<double> rhs_;
  KrylovWork work_;
};

}  // namespace slurry
