// Unit tests of the pressure projection's solvers (src/slurry/fluid/pressure_solver.hpp,
// line_pressure_solver.hpp): the z-line-preconditioned CG against the Jacobi one. Milliseconds.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "slurry/fluid/line_pressure_solver.hpp"
#include "slurry/fluid/pressure_solver.hpp"

namespace slurry {
namespace {

using Coefficients = std::array<std::vector<double>, 3>;

// Face coefficients uniform in [lo, hi) on every owned face, 0 on the wall faces (k = 0 and
// k = nz of w), halo filled as FluidSolver fills it (periodic x, y).
Coefficients random_coefficients(const FluidGrid& g, std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Coefficients c;
  for (int d = 0; d < 3; ++d) {
    c[d] = g.make_field(0.0);
    g.for_each(0, g.nz(), [&](int, int, int k, std::size_t P) { c[d][P] = d == 2 && k == 0 ? 0.0 : u(rng); });
    g.fill_xy_halo(c[d]);
  }
  return c;
}

std::vector<double> random_rhs(const FluidGrid& g, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> f = g.make_field(0.0);
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) { f[P] = u(rng); });
  remove_mean(g, f);
  return f;
}

double max_abs(const FluidGrid& g, const std::vector<double>& v) {
  return g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(v[P]); });
}

// max |f - div(c grad x)| = max |-f - (-div(c grad x))|.
double residual(const FluidGrid& g, const Coefficients& c, std::vector<double> x, const std::vector<double>& f) {
  std::vector<double> q = g.make_field(0.0);
  apply_negative_poisson(g, c, x, q);
  return g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(q[P] + f[P]); });
}

struct Solved {
  std::vector<double> x;
  KrylovStats stats;
};

Solved solve_with(PressureSolver& s, const FluidGrid& g, const Coefficients& c, const std::vector<double>& f,
                  double threshold) {
  Solved out{g.make_field(0.0), {}};
  s.set_coefficients(g, c);
  out.stats = s.solve(f, out.x, threshold, 5000);
  return out;
}

struct Iterations {
  int jacobi = 0, lines = 0, lines_planes = 0;
};

// The solvers on random positive coefficients with walls: the same zero-mean solution, each to
// its residual threshold.
Iterations compare_solvers(std::array<int, 3> cells, Vec3 size, unsigned seed, double c_lo = 0.2) {
  const FluidGrid g(size, cells);
  std::mt19937 rng(seed);
  const Coefficients c = random_coefficients(g, rng, c_lo, 1.0);
  const std::vector<double> f = random_rhs(g, rng);
  const double threshold = 1e-12 * max_abs(g, f);  // fluid.pressure_tolerance's default, as in FluidSolver
  JacobiPcgPressureSolver jacobi;
  LinePcgPressureSolver lines(false), lines_planes;
  const Solved a = solve_with(jacobi, g, c, f, threshold);
  Iterations it;
  it.jacobi = a.stats.iterations;
  EXPECT_TRUE(a.stats.converged);
  EXPECT_LE(residual(g, c, a.x, f), threshold);
  const double scale = max_abs(g, a.x);
  for (LinePcgPressureSolver* s : {&lines, &lines_planes}) {
    const Solved b = solve_with(*s, g, c, f, threshold);
    EXPECT_TRUE(b.stats.converged) << s->name();
    EXPECT_LE(residual(g, c, b.x, f), threshold) << s->name();
    // The two solutions differ by the two solves' errors, at most ||A^-1|| times the threshold:
    // below 1e-9 of max |x| on these grids (measured: below 1e-12).
    const double diff = g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(a.x[P] - b.x[P]); });
    EXPECT_LE(diff, 1e-9 * scale) << s->name();
    EXPECT_NEAR(g.sum(0, g.nz(), [&](int, int, int, std::size_t P) { return b.x[P]; }), 0.0,
                1e-12 * scale * static_cast<double>(g.owned_cells()));
    (s == &lines ? it.lines : it.lines_planes) = b.stats.iterations;
    std::printf("[ info ] %d x %d x %d, c in [%g, 1): jacobi-pcg %d iterations, %s %d, max |x_J - x| / max |x| = %.2e\n",
                cells[0], cells[1], cells[2], c_lo, a.stats.iterations, s->name().c_str(), b.stats.iterations,
                diff / scale);
  }
  return it;
}

TEST(PressureLinePcg, SolvesTheJacobiProblemsOnTheTableIGrid) {
  // Measured: c in [0.2, 1): Jacobi 104 iterations, lines 85, lines + planes 46; c in [0.99, 1)
  // (nearly uniform, as in the bench): 98, 80, 43.
  const Iterations it = compare_solvers({7, 7, 33}, {0.23e-3, 0.23e-3, 1e-3}, 7u);
  EXPECT_LT(it.lines, it.jacobi);
  EXPECT_LT(it.lines_planes, it.jacobi / 2);
  const Iterations uniform = compare_solvers({7, 7, 33}, {0.23e-3, 0.23e-3, 1e-3}, 8u, 0.99);
  EXPECT_LT(uniform.lines_planes, uniform.jacobi / 2);
}

TEST(PressureLinePcg, SolvesTheJacobiProblemsOnASmallOddGrid) {
  const Iterations it = compare_solvers({3, 5, 7}, {1.0, 2.0, 1.5}, 11u);
  EXPECT_LE(it.lines_planes, it.jacobi);
}

TEST(PressureLinePcg, DegenerateGridsOneCellAcrossAndTwoLayers) {
  compare_solvers({1, 1, 33}, {0.23e-3, 0.23e-3, 1e-3}, 3u);
  compare_solvers({1, 4, 9}, {1.0, 1.0, 1.0}, 4u);
  compare_solvers({4, 3, 2}, {1.0, 1.0, 1.0}, 5u);
}

// A grid of at least 16384 cells: the sweeps, the factorisation and the stencil run on the
// OpenMP threads (FluidGrid::parallel).
TEST(PressureLinePcg, SolvesTheJacobiProblemsOnAThreadedGrid) {
  ASSERT_TRUE(FluidGrid({1.0, 1.0, 1.0}, {32, 32, 20}).parallel());
  const Iterations it = compare_solvers({32, 32, 20}, {1.0, 1.0, 0.6}, 13u);
  EXPECT_LE(it.lines_planes, it.jacobi);
}

// M^-1 (M r) = r to round-off: the Thomas factorisation is exact.
TEST(PressureLinePcg, PreconditionerInvertsTheLineOperator) {
  for (const std::array<int, 3> cells : {std::array<int, 3>{7, 7, 33}, std::array<int, 3>{3, 5, 7},
                                         std::array<int, 3>{1, 1, 2}}) {
    const FluidGrid g({0.23e-3, 0.23e-3, 1e-3}, cells);
    std::mt19937 rng(17);
    const Coefficients c = random_coefficients(g, rng, 0.01, 1.0);
    LinePcgPressureSolver line(false);  // M alone
    line.set_coefficients(g, c);
    const std::vector<double> r = random_rhs(g, rng);
    std::vector<double> Mr = g.make_field(0.0), back = g.make_field(0.0);
    line.apply_line_operator(r, Mr);
    const double rz = line.apply_preconditioner(Mr, back);
    const double err = g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(back[P] - r[P]); });
    EXPECT_LE(err, 1e-13 * max_abs(g, r)) << cells[0] << " x " << cells[1] << " x " << cells[2];
    // r . M r > 0: M is positive definite.
    EXPECT_GT(rz, 0.0);
  }
}

// A column whose x and y faces all have c = 0 would make M a singular Neumann Laplacian there;
// M falls back to its diagonal in that column, a cell with no open face gets the inverse 0 (as
// Jacobi), and the solve still converges.
TEST(PressureLinePcg, ColumnCutOffInXAndYStaysNonsingular) {
  const FluidGrid g({1.0, 1.0, 1.0}, {4, 4, 8});
  std::mt19937 rng(23);
  Coefficients c = random_coefficients(g, rng, 0.2, 1.0);
  // Close the x and y faces of column (1, 2), and every face of cell (3, 3, 4) (its high x and
  // y faces are the periodic faces 0).
  for (int k = 0; k < g.nz(); ++k) {
    c[0][g.index(1, 2, k)] = c[0][g.index(2, 2, k)] = 0.0;
    c[1][g.index(1, 2, k)] = c[1][g.index(1, 3, k)] = 0.0;
  }
  c[0][g.index(3, 3, 4)] = c[0][g.index(0, 3, 4)] = c[1][g.index(3, 3, 4)] = c[1][g.index(3, 0, 4)] = 0.0;
  c[2][g.index(3, 3, 4)] = c[2][g.index(3, 3, 5)] = 0.0;
  for (int d = 0; d < 3; ++d) g.fill_xy_halo(c[d]);
  LinePcgPressureSolver line(false);
  line.set_coefficients(g, c);
  std::vector<double> r = random_rhs(g, rng), Mr = g.make_field(0.0), back = g.make_field(0.0);
  r[g.index(3, 3, 4)] = 0.0;  // the closed cell: M's row is 0 there
  line.apply_line_operator(r, Mr);
  line.apply_preconditioner(Mr, back);
  g.for_each(0, g.nz(), [&](int i, int j, int k, std::size_t P) {
    ASSERT_TRUE(std::isfinite(back[P]));
    EXPECT_NEAR(back[P], r[P], 1e-13) << i << "," << j << "," << k;
  });
  // A right-hand side each closed part can carry (the problem is solvable only for zero mean on
  // every connected part): zero mean on the column, zero on the cell, zero mean on the rest.
  std::vector<double> f = random_rhs(g, rng);
  const auto part = [&](int i, int j, int k) { return i == 1 && j == 2 ? 1 : (i == 3 && j == 3 && k == 4 ? 2 : 0); };
  double sum[3] = {0, 0, 0}, count[3] = {0, 0, 0};
  g.for_each(0, g.nz(), [&](int i, int j, int k, std::size_t P) {
    sum[part(i, j, k)] += f[P];
    count[part(i, j, k)] += 1;
  });
  g.for_each(0, g.nz(), [&](int i, int j, int k, std::size_t P) { f[P] -= sum[part(i, j, k)] / count[part(i, j, k)]; });
  const double threshold = 1e-12 * max_abs(g, f);
  LinePcgPressureSolver lines_planes;
  for (LinePcgPressureSolver* solver : {&line, &lines_planes}) {
    const Solved s = solve_with(*solver, g, c, f, threshold);
    EXPECT_TRUE(s.stats.converged) << solver->name();
    EXPECT_LE(residual(g, c, s.x, f), threshold) << solver->name();
  }
}

// A closed z-face plane splits the problem in two (each half needs a zero-mean right-hand
// side); the plane correction, whose 1-D problem would split too, is off, and the lines converge.
TEST(PressureLinePcg, ClosedPlaneTurnsThePlaneCorrectionOff) {
  const FluidGrid g({1.0, 1.0, 1.0}, {3, 4, 6});
  std::mt19937 rng(31);
  Coefficients c = random_coefficients(g, rng, 0.2, 1.0);
  for (int j = -1; j <= g.ny(); ++j)
    for (int i = -1; i <= g.nx(); ++i) c[2][g.index(i, j, 3)] = 0.0;
  std::vector<double> f = random_rhs(g, rng);
  double lower = 0.0, upper = 0.0;
  g.for_each(0, g.nz(), [&](int, int, int k, std::size_t P) { (k < 3 ? lower : upper) += f[P]; });
  const double half = static_cast<double>(g.owned_cells()) / 2;
  g.for_each(0, g.nz(), [&](int, int, int k, std::size_t P) { f[P] -= (k < 3 ? lower : upper) / half; });
  LinePcgPressureSolver line;
  const double threshold = 1e-12 * max_abs(g, f);
  const Solved s = solve_with(line, g, c, f, threshold);
  EXPECT_FALSE(line.plane_correction_active());
  EXPECT_TRUE(s.stats.converged);
  EXPECT_LE(residual(g, c, s.x, f), threshold);
  LinePcgPressureSolver open;
  const Coefficients c_open = random_coefficients(g, rng, 0.2, 1.0);
  open.set_coefficients(g, c_open);
  EXPECT_TRUE(open.plane_correction_active());
}

// NaN in the right-hand side or the coefficients: not converged, and it returns.
TEST(PressureLinePcg, NanIsNotConverged) {
  const FluidGrid g({1.0, 1.0, 1.0}, {3, 3, 5});
  std::mt19937 rng(29);
  Coefficients c = random_coefficients(g, rng, 0.2, 1.0);
  std::vector<double> f = random_rhs(g, rng);
  f[g.index(1, 1, 2)] = std::nan("");
  LinePcgPressureSolver line;
  EXPECT_FALSE(solve_with(line, g, c, f, 1e-12).stats.converged);
  f[g.index(1, 1, 2)] = 0.0;
  c[2][g.index(2, 1, 3)] = std::nan("");
  EXPECT_FALSE(solve_with(line, g, c, f, 1e-12).stats.converged);
}

}  // namespace
}  // namespace slurry
