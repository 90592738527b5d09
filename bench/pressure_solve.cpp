// Micro-benchmark of the pressure projection's solve alone (docs/performance.md, "Issue 7,
// session 10: the fluid step"): set_coefficients + solve of each PressureSolver on the Table I
// grid (7 x 7 x 33 cells, walls at z = 0 and Lz, the paper's 0.23 x 0.23 x 1.08 mm cell), repeated
// with warm caches; prints iterations and microseconds per solve. Built with the rest (CMake
// target `pressure_solve`):
//
//   cmake --build --preset default && OMP_WAIT_POLICY=active taskset -c 0 build/default/pressure_solve
//
// The problems: face coefficients c = eps_f / (rho/dt + n beta_f / eps_f) from a void fraction per
// cell (eps uniform in [0.40, 0.50], Di Felice-like drag n beta ~ eps^-3.7 (1 - eps), the bench's
// dt = 1e-6 s), the right-hand side random and mean-free; and the unit tests' random c in
// [0.2, 1) and [0.99, 1). The threshold is fluid.pressure_tolerance's default (1e-12 max |f|).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "slurry/fluid/line_pressure_solver.hpp"
#include "slurry/fluid/pressure_solver.hpp"
#include "slurry/fluid/spectral_pressure_solver.hpp"

using namespace slurry;
using Coefficients = std::array<std::vector<double>, 3>;

namespace {

Coefficients from_void_fraction(const FluidGrid& g, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.40, 0.50);
  std::vector<double> eps = g.make_field(0.0), drag = g.make_field(0.0);
  const double rho = 1e3, dt = 1e-6, beta0 = 1e9;  // n beta of order 1e9..1e10 kg m^-3 s^-1
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) {
    eps[P] = u(rng);
    drag[P] = beta0 * (1.0 - eps[P]) * std::pow(eps[P], -3.7);
  });
  fill_cell_halo(g, eps);
  fill_cell_halo(g, drag);
  Coefficients c;
  for (int d = 0; d < 3; ++d) {
    c[d] = g.make_field(0.0);
    const std::size_t s = g.stride(d);
    g.for_each(0, g.nz(), [&](int, int, int k, std::size_t P) {
      if (d == 2 && k == 0) return;  // the bottom wall face
      const double ef = 0.5 * (eps[P] + eps[P - s]), bf = 0.5 * (drag[P] + drag[P - s]);
      c[d][P] = ef / (rho / dt + bf / ef);
    });
    g.fill_xy_halo(c[d]);
  }
  return c;
}

Coefficients uniform_random(const FluidGrid& g, std::mt19937& rng, double lo) {
  std::uniform_real_distribution<double> u(lo, 1.0);
  Coefficients c;
  for (int d = 0; d < 3; ++d) {
    c[d] = g.make_field(0.0);
    g.for_each(0, g.nz(), [&](int, int, int k, std::size_t P) { c[d][P] = d == 2 && k == 0 ? 0.0 : u(rng); });
    g.fill_xy_halo(c[d]);
  }
  return c;
}

void run(const char* problem, const FluidGrid& g, const Coefficients& c, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> f = g.make_field(0.0);
  g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) { f[P] = u(rng); });
  remove_mean(g, f);
  const double threshold = 1e-12 * g.max(0, g.nz(), [&](int, int, int, std::size_t P) { return std::abs(f[P]); });
  std::vector<std::unique_ptr<PressureSolver>> solvers;
  solvers.push_back(std::make_unique<JacobiPcgPressureSolver>());
  solvers.push_back(std::make_unique<LinePcgPressureSolver>());
  solvers.push_back(std::make_unique<SpectralPcgPressureSolver>());
  for (auto& s : solvers) {
    std::vector<double> x = g.make_field(0.0);
    constexpr int kRepeats = 200;
    int iterations = 0;
    bool converged = true;
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < kRepeats; ++r) {
      std::fill(x.begin(), x.end(), 0.0);
      s->set_coefficients(g, c);
      const KrylovStats st = s->solve(f, x, threshold, 10000);
      iterations = st.iterations;
      converged = converged && st.converged;
    }
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / kRepeats;
    std::printf("%-28s %-18s %4d iterations %9.1f us per solve%s\n", problem, s->name().c_str(), iterations, us,
                converged ? "" : "  NOT CONVERGED");
  }
}

}  // namespace

int main() {
  const FluidGrid g({0.23e-3, 0.23e-3, 1.08e-3}, {7, 7, 33});
  std::mt19937 rng(2026);
  run("eps in [0.40, 0.50], drag", g, from_void_fraction(g, rng), rng);
  run("c in [0.2, 1)", g, uniform_random(g, rng, 0.2), rng);
  run("c in [0.99, 1)", g, uniform_random(g, rng, 0.99), rng);
  return 0;
}
