#pragma once
// The pressure projection's linear problem and the interface its solvers implement.
//
// Problem (Eq. (1) enforced through the pressure, see docs/physics_fluid.md):
//     div( c grad x ) = f      on the cells,
// with c >= 0 given on the faces (c = 0 on the wall faces: homogeneous Neumann at z = 0, Lz)
// and periodic x, y. The solution is defined up to a constant (the periodic/Neumann null
// space): the caller passes f with zero global mean and the solver returns the x of zero mean.
// The discrete operator is the MAC one: (div c grad x)_P = sum_d [c_{P+e_d} (x_{P+e_d} - x_P)
// - c_P (x_P - x_{P-e_d})] / h_d^2, c_P being the coefficient on the low face of cell P.
//
// Implementations: JacobiPcgPressureSolver (below) and the default, LinePcgPressureSolver
// (line_pressure_solver.hpp: z-lines plus a plane-mean correction); a multigrid solver would
// implement the same two calls.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "slurry/fluid/boundary_conditions.hpp"
#include "slurry/fluid/conjugate_gradient.hpp"
#include "slurry/fluid/fluid_grid.hpp"

namespace slurry {

class PressureSolver {
 public:
  virtual ~PressureSolver() = default;
  // Called whenever the face coefficients change (each step: they hold eps and the drag).
  virtual void set_coefficients(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c) = 0;
  // Solves div(c grad x) = f. x holds the initial guess on entry (halo ignored) and the
  // zero-mean solution with a filled halo on exit. Stops at max|f - div(c grad x)| <= threshold.
  virtual KrylovStats solve(const std::vector<double>& f, std::vector<double>& x, double threshold,
                            int max_iterations) = 0;
  virtual std::string name() const = 0;
};

// Conjugate gradient on -div(c grad), preconditioned by its inverse diagonal.
class JacobiPcgPressureSolver final : public PressureSolver {
 public:
  void set_coefficients(const FluidGrid& grid, const std::array<std::vector<double>, 3>& c) override;
  KrylovStats solve(const std::vector<double>& f, std::vector<double>& x, double threshold,
                    int max_iterations) override;
  std::string name() const override { return "jacobi-pcg"; }

 private:
  const FluidGrid* grid_ = nullptr;
  const std::array<std::vector<double>, 3>* c_ = nullptr;
  std::vector<double> inv_diag_, rhs_;
  KrylovWork work_;
};

// q = -div(c grad p) on the owned cells (fills p's halo first); q must not alias p or c. The
// x-halo entries of q between the rows of a layer are overwritten with values of no meaning.
void apply_negative_poisson(const FluidGrid& g, const std::array<std::vector<double>, 3>& c,
                            std::vector<double>& p, std::vector<double>& q);

// Subtracts the global mean over the owned cells; returns the mean removed.
double remove_mean(const FluidGrid& g, std::vector<double>& f);

// One pressure solve by CG on the SPD (on the zero-mean subspace) operator -div(c grad), rhs = -f,
// with the preconditioner `precondition(r, z)` (z = M^-1 r, returns r.z: preconditioned_cg_with);
// the mean removed and the halo filled after. rhs and w are the caller's work arrays. The line
// and spectral solvers' solve.
template <class Precondition>
KrylovStats solve_negative_poisson(const FluidGrid& g, const std::array<std::vector<double>, 3>& c,
                                   Precondition&& precondition, const std::vector<double>& f, std::vector<double>& x,
                                   double threshold, int max_iterations, std::vector<double>& rhs, KrylovWork& w) {
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) { rhs[P] = -f[P]; });
  auto apply = [&](std::vector<double>& p, std::vector<double>& q) { apply_negative_poisson(g, c, p, q); };
  KrylovStats st = preconditioned_cg_with(g, 0, g.nz(), apply, precondition, rhs, x, threshold, max_iterations, w);
  remove_mean(g, x);
  fill_cell_halo(g, x);
  return st;
}

}  // namespace slurry
