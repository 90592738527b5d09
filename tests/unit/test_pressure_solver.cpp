// Unit tests of the pressure projection's solvers (src/slurry/fluid/pressure_solver.hpp,
// line_pressure_solver.hpp, spectral_pressure_solver.hpp): the z-line- and the x-y-spectral-
// preconditioned CG against the Jacobi one. Milliseconds.
#include <gtest/gtest.h>
#include <omp.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "slurry/fluid/line_pressure_solver.hpp"
#include "slurry/fluid/pressure_solver.hpp"
#include "slurry/fluid/spectral_pressure_solver.hpp"

namespace slurry {
namespace {

using Coefficients = std::array<std::vector<double>, 3>;

// Draws into f's owned cells in storage order, one thread: g.for_each runs on the OpenMP threads
// on a parallel() grid, where one shared generator would be a data race and the draws would
// differ from run to run (they did, until session 13: the threaded-grid test's problems changed).
template <class Draw>
void fill_owned_in_order(const FluidGrid& g, std::vector<double>& f, Draw&& draw) {
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) f[g.index(i, j, k)] = draw(k);
}

// Face coefficients uniform in [lo, hi) on every owned face, 0 on the wall faces (k = 0 and
// k = nz of w), halo filled as FluidSolver fills it (periodic x, y).
Coefficients random_coefficients(const FluidGrid& g, std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Coefficients c;
  for (int d = 0; d < 3; ++d) {
    c[d] = g.make_field(0.0);
    fill_owned_in_order(g, c[d], [&](int k) { return d == 2 && k == 0 ? 0.0 : u(rng); });
    g.fill_xy_halo(c[d]);
  }
  return c;
}

// random_coefficients in [0.2, 1) on a 4 x 4 x 8 grid with the x and y faces of column (1, 2)
// closed, and every face of cell (3, 3, 4) (its high x and y faces are the periodic faces 0).
Coefficients closed_column_coefficients(const FluidGrid& g, std::mt19937& rng) {
  Coefficients c = random_coefficients(g, rng, 0.2, 1.0);
  for (int k = 0; k < g.nz(); ++k) {
    c[0][g.index(1, 2, k)] = c[0][g.index(2, 2, k)] = 0.0;
    c[1][g.index(1, 2, k)] = c[1][g.index(1, 3, k)] = 0.0;
  }
  c[0][g.index(3, 3, 4)] = c[0][g.index(0, 3, 4)] = c[1][g.index(3, 3, 4)] = c[1][g.index(3, 0, 4)] = 0.0;
  c[2][g.index(3, 3, 4)] = c[2][g.index(3, 3, 5)] = 0.0;
  for (int d = 0; d < 3; ++d) g.fill_xy_halo(c[d]);
  return c;
}

std::vector<double> random_rhs(const FluidGrid& g, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> f = g.make_field(0.0);
  fill_owned_in_order(g, f, [&](int) { return u(rng); });
  remove_mean(g, f);
  return f;
}

// A right-hand side each closed part of closed_column_coefficients' problem can carry (the problem is
// solvable only for zero mean on every connected part): zero mean on the column (1, 2), zero on the
// cell (3, 3, 4), zero mean on the rest.
std::vector<double> closed_column_rhs(const FluidGrid& g, std::mt19937& rng) {
  std::vector<double> f = random_rhs(g, rng);
  const auto part = [&](int i, int j, int k) { return i == 1 && j == 2 ? 1 : (i == 3 && j == 3 && k == 4 ? 2 : 0); };
  double sum[3] = {0, 0, 0}, count[3] = {0, 0, 0};
  g.for_each(0, g.nz(), [&](int i, int j, int k, std::size_t P) {
    sum[part(i, j, k)] += f[P];
    count[part(i, j, k)] += 1;
  });
  g.for_each(0, g.nz(), [&](int i, int j, int k, std::size_t P) { f[P] -= sum[part(i, j, k)] / count[part(i, j, k)]; });
  return f;
}

// Random coefficients (from rng) with the z-faces of plane k = 3 closed (c = 0), and a right-hand side
// with zero mean on each side of it (the problem splits in two there).
std::pair<Coefficients, std::vector<double>> closed_plane_problem(const FluidGrid& g, std::mt19937& rng) {
  Coefficients c = random_coefficients(g, rng, 0.2, 1.0);
  for (int j = -1; j <= g.ny(); ++j)
    for (int i = -1; i <= g.nx(); ++i) c[2][g.index(i, j, 3)] = 0.0;
  std::vector<double> f = random_rhs(g, rng);
  double lower = 0.0, upper = 0.0;
  g.for_each(0, g.nz(), [&](int, int, int k, std::size_t P) { (k < 3 ? lower : upper) += f[P]; });
  const double half = static_cast<double>(g.owned_cells()) / 2;
  g.for_each(0, g.nz(), [&](int, int, int k, std::size_t P) { f[P] -= (k < 3 ? lower : upper) / half; });
  return {c, f};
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
  int jacobi = 0, lines = 0, lines_planes = 0, spectral = 0;
};

// The difference of two solutions (each to its residual threshold) relative to max |x_a|, and
// checks of b against the threshold and the zero mean.
double check_against(const FluidGrid& g, const Coefficients& c, const std::vector<double>& f, double threshold,
                     const Solved& a, const Solved& b, const std::string& name) {
  EXPECT_TRUE(b.stats.converged) << name;
  EXPECT_LE(residual(g, c, b.x, f), threshold) << name;
  const double scale = max_abs(g, a.x);
  // The two solutions differ by the two solves' errors, at most ||A^-1|| times the threshold:
  // below 1e-9 of max |x| on these grids (measured: below 1e-12).
  const double diff = g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(a.x[P] - b.x[P]); });
  EXPECT_LE(diff, 1e-9 * scale) << name;
  EXPECT_NEAR(g.sum(0, g.nz(), [&](int, int, int, std::size_t P) { return b.x[P]; }), 0.0,
              1e-12 * scale * static_cast<double>(g.owned_cells()));
  return diff / scale;
}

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
  SpectralPcgPressureSolver spectral;
  const Solved a = solve_with(jacobi, g, c, f, threshold);
  Iterations it;
  it.jacobi = a.stats.iterations;
  EXPECT_TRUE(a.stats.converged);
  EXPECT_LE(residual(g, c, a.x, f), threshold);
  for (PressureSolver* s : std::initializer_list<PressureSolver*>{&lines, &lines_planes, &spectral}) {
    const Solved b = solve_with(*s, g, c, f, threshold);
    const double diff = check_against(g, c, f, threshold, a, b, s->name());
    (s == &lines ? it.lines : (s == &lines_planes ? it.lines_planes : it.spectral)) = b.stats.iterations;
    std::printf("[ info ] %d x %d x %d, c in [%g, 1): jacobi-pcg %d iterations, %s %d, max |x_J - x| / max |x| = %.2e\n",
                cells[0], cells[1], cells[2], c_lo, a.stats.iterations, s->name().c_str(), b.stats.iterations, diff);
  }
  EXPECT_TRUE(spectral.spectral_active());
  return it;
}

// Convergence is judged on the true residual b - A x, not on the CG's recurrence (which drifts
// from it by rounding): cg_confirm accepts x only where max |b - A x| meets the threshold, and
// otherwise hands the true residual back to the iteration.
TEST(PressureCg, ConvergenceIsConfirmedOnTheTrueResidual) {
  const FluidGrid g({1.0, 1.0, 1.0}, {4, 4, 8});
  std::mt19937 rng(5);
  const Coefficients c = random_coefficients(g, rng, 0.2, 1.0);
  std::vector<double> x = random_rhs(g, rng), ax = g.make_field(0.0), b = g.make_field(0.0);
  auto apply = [&](std::vector<double>& p, std::vector<double>& q) { apply_negative_poisson(g, c, p, q); };
  std::vector<double> xc = x;
  apply(xc, ax);
  const std::size_t off = g.index(2, 1, 5);
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) { b[P] = ax[P] + (P == off ? 2e-12 : 0.0); });
  KrylovWork w;
  w.resize(g.storage_size());
  KrylovStats st;
  const std::vector<double> x_before = x;
  const double off_by = b[off] - ax[off];  // 2e-12 as b holds it (|A x| ~ 10: ulps of 2e-15)
  ASSERT_NEAR(off_by, 2e-12, 2e-14);
  EXPECT_FALSE(cg_confirm(g, 0, g.nz(), apply, b, x, 1e-12, w, st));  // one cell 2e-12 off
  EXPECT_EQ(st.residual, off_by);  // the same A x (the same operator, the same bits)
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) {  // the true residual, to go on from
    EXPECT_EQ(w.r[P], b[P] - ax[P]) << P;
  });
  EXPECT_TRUE(cg_confirm(g, 0, g.nz(), apply, b, x, 3e-12, w, st));
  EXPECT_EQ(x, x_before);  // x itself is never changed
}

TEST(PressureLinePcg, SolvesTheJacobiProblemsOnTheTableIGrid) {
  // Measured: c in [0.2, 1): Jacobi 104 iterations, lines 85, lines + planes 46, spectral 22;
  // c in [0.99, 1) (nearly uniform): 98, 80, 43, 5.
  const Iterations it = compare_solvers({7, 7, 33}, {0.23e-3, 0.23e-3, 1e-3}, 7u);
  EXPECT_LT(it.lines, it.jacobi);
  EXPECT_LT(it.lines_planes, it.jacobi / 2);
  EXPECT_LT(it.spectral, it.lines_planes);
  const Iterations uniform = compare_solvers({7, 7, 33}, {0.23e-3, 0.23e-3, 1e-3}, 8u, 0.99);
  EXPECT_LT(uniform.lines_planes, uniform.jacobi / 2);
  EXPECT_LE(uniform.spectral, 8);
}

TEST(PressureLinePcg, SolvesTheJacobiProblemsOnASmallOddGrid) {
  const Iterations it = compare_solvers({3, 5, 7}, {1.0, 2.0, 1.5}, 11u);
  EXPECT_LE(it.lines_planes, it.jacobi);
  EXPECT_LE(it.spectral, it.jacobi);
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
  EXPECT_LT(it.spectral, it.lines_planes);
}

// A threaded grid's solves are the same bits every time for a given team: FluidGrid::sum adds the
// threads' partials in thread order. (With `reduction(+)` libgomp added them in the order the
// threads arrived: on 3 threads 29 of 30 solves of this problem differed.)
TEST(PressureLinePcg, ThreadedSolvesRepeatToTheBit) {
  const FluidGrid g({1.0, 1.0, 0.6}, {32, 32, 20});
  ASSERT_TRUE(g.parallel());
  std::mt19937 rng(13u);
  const Coefficients c = random_coefficients(g, rng, 0.2, 1.0);
  const std::vector<double> f = random_rhs(g, rng);
  const int threads_before = omp_get_max_threads();
  for (const int threads : {2, 3, 4}) {
    omp_set_num_threads(threads);
    JacobiPcgPressureSolver jacobi;
    const Solved first = solve_with(jacobi, g, c, f, 1e-12 * max_abs(g, f));
    ASSERT_TRUE(first.stats.converged);
    for (int again = 0; again < 5; ++again) {
      const Solved next = solve_with(jacobi, g, c, f, 1e-12 * max_abs(g, f));
      ASSERT_EQ(next.stats.iterations, first.stats.iterations) << threads << " threads, solve " << again + 2;
      ASSERT_EQ(std::memcmp(next.x.data(), first.x.data(), first.x.size() * sizeof(double)), 0)
          << threads << " threads, solve " << again + 2;
    }
  }
  omp_set_num_threads(threads_before);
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
  Coefficients c = closed_column_coefficients(g, rng);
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
  // A right-hand side each closed part can carry.
  std::vector<double> f = closed_column_rhs(g, rng);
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
  auto [c, f] = closed_plane_problem(g, rng);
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

// --- The x-y-spectral preconditioner (spectral_pressure_solver.hpp) ---

// Coefficients constant on each x-y plane (per layer for c_x and c_y, per z-face for c_z, all
// different), 0 on the wall faces: the plane-averaged operator is the operator itself.
Coefficients plane_constant_coefficients(const FluidGrid& g, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.05, 1.0);
  Coefficients c;
  for (int d = 0; d < 3; ++d) {
    c[d] = g.make_field(0.0);
    for (int k = 0; k <= g.nz(); ++k) {
      const double v = d == 2 && (k == 0 || k == g.nz()) ? 0.0 : u(rng);
      if (d < 2 && k == g.nz()) break;
      for (int j = 0; j < g.ny(); ++j)
        for (int i = 0; i < g.nx(); ++i) c[d][g.index(i, j, k)] = v;
    }
    g.fill_xy_halo(c[d]);
  }
  return c;
}

// M^-1 (A x) = x for zero-mean x where A is the plane-averaged operator: the eigen-transform,
// the mode-wise Thomas solves and the plane correction of the constants' mode are exact, on odd,
// even, one- and two-cell-wide planes and two layers.
TEST(PressureSpectralPcg, PreconditionerInvertsThePlaneAveragedOperator) {
  for (const std::array<int, 3> cells : {std::array<int, 3>{7, 7, 33}, std::array<int, 3>{4, 6, 5},
                                         std::array<int, 3>{1, 3, 4}, std::array<int, 3>{2, 2, 2},
                                         std::array<int, 3>{1, 1, 2}, std::array<int, 3>{8, 3, 9}}) {
    const FluidGrid g({0.23e-3, 0.3e-3, 1e-3}, cells);
    std::mt19937 rng(41);
    const Coefficients c = plane_constant_coefficients(g, rng);
    SpectralPcgPressureSolver spectral;
    spectral.set_coefficients(g, c);
    ASSERT_TRUE(spectral.spectral_active()) << cells[0] << " x " << cells[1] << " x " << cells[2];
    std::vector<double> x = random_rhs(g, rng), Ax = g.make_field(0.0), back = g.make_field(0.0);
    apply_negative_poisson(g, c, x, Ax);
    const double rz = spectral.apply_preconditioner(Ax, back);
    const double err = g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(back[P] - x[P]); });
    EXPECT_LE(err, 1e-12 * max_abs(g, x)) << cells[0] << " x " << cells[1] << " x " << cells[2];
    EXPECT_GT(rz, 0.0);  // (A x) . M^-1 (A x) = x . A x > 0
  }
}

// With plane-constant coefficients M^-1 = A^+: one iteration (two at most, to round-off), where
// the line solver needs tens. On the plane-averaged Table I grid with c varying in x and y too,
// fewer iterations than the line solver (the test above compares them on random coefficients).
TEST(PressureSpectralPcg, PlaneConstantCoefficientsConvergeInOneIteration) {
  for (const std::array<int, 3> cells : {std::array<int, 3>{7, 7, 33}, std::array<int, 3>{5, 4, 12}}) {
    const FluidGrid g({0.23e-3, 0.23e-3, 1e-3}, cells);
    std::mt19937 rng(43);
    const Coefficients c = plane_constant_coefficients(g, rng);
    const std::vector<double> f = random_rhs(g, rng);
    const double threshold = 1e-12 * max_abs(g, f);
    JacobiPcgPressureSolver jacobi;
    LinePcgPressureSolver lines;
    SpectralPcgPressureSolver spectral;
    const Solved a = solve_with(jacobi, g, c, f, threshold);
    const Solved l = solve_with(lines, g, c, f, threshold);
    const Solved s = solve_with(spectral, g, c, f, threshold);
    check_against(g, c, f, threshold, a, s, spectral.name());
    EXPECT_LE(s.stats.iterations, 2);
    EXPECT_GT(l.stats.iterations, 10);
    std::printf("[ info ] %d x %d x %d plane-constant c: lines + planes %d iterations, spectral %d\n", cells[0],
                cells[1], cells[2], l.stats.iterations, s.stats.iterations);
  }
}

// Where the plane-averaged problem cannot be used the line solver takes over: a closed interior
// plane (the problem splits), a grid with no x coupling at all (modes along x singular), NaN.
TEST(PressureSpectralPcg, FallsBackToTheLineSolver) {
  const FluidGrid g({1.0, 1.0, 1.0}, {3, 4, 6});
  std::mt19937 rng(47);
  auto [c, f] = closed_plane_problem(g, rng);
  SpectralPcgPressureSolver spectral;
  const double threshold = 1e-12 * max_abs(g, f);
  Solved s = solve_with(spectral, g, c, f, threshold);
  EXPECT_FALSE(spectral.spectral_active());
  EXPECT_EQ(spectral.name(), "zline-plane-pcg");
  EXPECT_TRUE(s.stats.converged);
  EXPECT_LE(residual(g, c, s.x, f), threshold);
  // No x coupling: c_x = 0 everywhere (the y-z slabs i = const are then separate problems, each
  // with a zero-mean right-hand side).
  Coefficients open = random_coefficients(g, rng, 0.2, 1.0);
  std::fill(open[0].begin(), open[0].end(), 0.0);
  f = random_rhs(g, rng);
  std::vector<double> slab(static_cast<std::size_t>(g.nx()), 0.0);
  g.for_each(0, g.nz(), [&](int i, int, int, std::size_t P) { slab[static_cast<std::size_t>(i)] += f[P]; });
  const double per_slab = static_cast<double>(g.ny() * g.nz());
  g.for_each(0, g.nz(), [&](int i, int, int, std::size_t P) { f[P] -= slab[static_cast<std::size_t>(i)] / per_slab; });
  s = solve_with(spectral, g, open, f, 1e-12 * max_abs(g, f));
  EXPECT_FALSE(spectral.spectral_active());
  EXPECT_TRUE(s.stats.converged);
  EXPECT_LE(residual(g, open, s.x, f), 1e-12 * max_abs(g, f));
  // NaN in the right-hand side (spectral) or a coefficient (the line solver): not converged.
  open = random_coefficients(g, rng, 0.2, 1.0);
  f[g.index(1, 1, 2)] = std::nan("");
  EXPECT_FALSE(solve_with(spectral, g, open, f, 1e-12).stats.converged);
  EXPECT_TRUE(spectral.spectral_active());
  f[g.index(1, 1, 2)] = 0.0;
  open[2][g.index(2, 1, 3)] = std::nan("");
  EXPECT_FALSE(solve_with(spectral, g, open, f, 1e-12).stats.converged);
  EXPECT_FALSE(spectral.spectral_active());
}

// A column closed in x and y and a closed cell (the line test above): the plane averages stay
// positive, the spectral preconditioner is used and the consistent singular problem converges.
TEST(PressureSpectralPcg, ColumnCutOffInXAndYConverges) {
  const FluidGrid g({1.0, 1.0, 1.0}, {4, 4, 8});
  std::mt19937 rng(23);
  Coefficients c = closed_column_coefficients(g, rng);
  std::vector<double> f = closed_column_rhs(g, rng);
  const double threshold = 1e-12 * max_abs(g, f);
  SpectralPcgPressureSolver spectral;
  const Solved s = solve_with(spectral, g, c, f, threshold);
  EXPECT_TRUE(spectral.spectral_active());
  EXPECT_TRUE(s.stats.converged);
  EXPECT_LE(residual(g, c, s.x, f), threshold);
}

}  // namespace
}  // namespace slurry
