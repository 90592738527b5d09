// Unit tests of the volume-averaged fluid solver (src/slurry/fluid): milliseconds each.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <array>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "slurry/core/error.hpp"
#include "slurry/coupling/fluid_stress_sampling.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/fluid/fluid_vtk.hpp"
#include "slurry/fluid/reference_solutions.hpp"
#include "slurry/fluid/viscous_stress.hpp"
#include "slurry/interactions/pair_forces.hpp"

namespace slurry {
namespace {

constexpr double kEta = 1e-3, kRho = 1e3;
const double kRadius = std::sqrt(5e-6 * 7e-6);

FluidParams shear_params(std::array<int, 3> cells, Vec3 size, double U) {
  FluidParams p;
  p.cells = cells;
  p.box_size = size;
  p.top_wall_velocity = {U, 0, 0};
  p.viscosity = kEta;
  p.density = kRho;
  return p;
}

// Uniform phi; the solid phase moves with the ideal simple-shear profile.
void set_comoving_phase(FluidSolver& s, double phi, Vec3 U) {
  const FluidGrid& g = s.grid();
  const std::size_t n = g.owned_cells();
  std::vector<double> eps(n, 1.0 - phi), beta(n, phi > 0 ? di_felice_low_re_drag_per_volume(phi, kRadius, kEta) : 0.0);
  std::vector<Vec3> up(n);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) up[g.packed_index(i, j, k)] = U * (g.cell_centre(2, k) / g.length(2));
  s.set_phase_fields(eps, beta, up);
}

double couette_error(double phi, std::array<int, 3> cells, std::vector<double>* profile = nullptr) {
  const double U = 0.5, Lz = 1e-3;
  FluidSolver s(shear_params(cells, {0.23e-3, 0.23e-3, Lz}, U));
  set_comoving_phase(s, phi, {U, 0, 0});
  for (int n = 0; n < 6; ++n) s.step(10.0);  // implicit: steady after a few large steps
  const FluidZProfile p = s.z_profile();
  double e = 0;
  for (std::size_t k = 0; k < p.z.size(); ++k) e = std::max(e, std::abs(p.u_x[k] - couette_velocity(p.z[k], Lz, U)));
  if (profile) *profile = p.u_x;
  // Eq. (40) with eta_m = eta_BG: the wall shear stress of the linear profile.
  EXPECT_NEAR(s.wall_shear_stress(0, true) / (batchelor_green_viscosity(phi, kEta, 2.5, 7.6) * U / Lz), 1.0, 1e-9);
  EXPECT_NEAR(s.wall_shear_stress(0, false) / (batchelor_green_viscosity(phi, kEta, 2.5, 7.6) * U / Lz), 1.0, 1e-9);
  return e / U;
}

TEST(FluidCouette, LinearProfileWithoutParticles) { EXPECT_LT(couette_error(0.0, {3, 3, 33}), 1e-9); }

TEST(FluidCouette, LinearProfileAtPhi03WithBatchelorGreenViscosity) {
  EXPECT_LT(couette_error(0.3, {3, 3, 33}), 1e-9);
}

TEST(FluidCouette, OneByOneGridEqualsSevenBySeven) {
  std::vector<double> a, b;
  couette_error(0.3, {1, 1, 33}, &a);
  couette_error(0.3, {7, 7, 33}, &b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-12 * 0.5) << "k = " << k;
}

TEST(FluidCouette, FlowAlongYMatchesFlowAlongX) {
  // Same porous bed sheared along x and along y: the profiles must be the same.
  std::vector<double> px, py;
  for (int axis = 0; axis < 2; ++axis) {
    FluidParams p = shear_params({2, 3, 40}, {20e-6, 30e-6, 400e-6}, 0.0);
    p.top_wall_velocity = axis == 0 ? Vec3{1e-3, 0, 0} : Vec3{0, 1e-3, 0};
    FluidSolver s(p);
    s.set_uniform_phase(0.7, di_felice_low_re_drag_per_volume(0.3, kRadius, kEta), {0, 0, 0});
    for (int n = 0; n < 5; ++n) s.step(1.0);
    const FluidZProfile prof = s.z_profile();
    (axis == 0 ? px : py) = axis == 0 ? prof.u_x : prof.u_y;
  }
  for (std::size_t k = 0; k < px.size(); ++k) EXPECT_NEAR(px[k], py[k], 1e-15) << "k = " << k;
}

// Transient: a decaying shear mode u_x = A sin(pi z/Lz) in a motionless bed. The mode is an
// exact eigenvector of the discrete operator (the mirrored wall ghost is its odd extension), so
// backward Euler multiplies it by 1/(1 + dt lambda_h) per step with
// lambda_h = [mu_eff (2/hz)^2 sin^2(pi hz / 2Lz) + n beta / eps] / rho, mu_eff = eta_BG - phi eta_e:
// this checks the time derivative, the implicit viscous and the drag terms together.
TEST(FluidTransient, ShearModeDecaysAtTheDiscreteRate) {
  const double Lz = 200e-6, A = 1e-3, phi = 0.3, dt = 2e-7;
  FluidSolver s(shear_params({2, 2, 20}, {20e-6, 20e-6, Lz}, 0.0));
  const double drag = di_felice_low_re_drag_per_volume(phi, kRadius, kEta);
  s.set_uniform_phase(1.0 - phi, drag, {0, 0, 0});
  s.set_velocity_field([&](const Vec3& x) { return Vec3{A * std::sin(M_PI * x.z / Lz), 0, 0}; });
  const double hz = s.grid().h(2);
  const double mu = batchelor_green_viscosity(phi, kEta, 2.5, 7.6) - phi * kEta;
  const double sn = std::sin(M_PI * hz / (2 * Lz));
  const double lambda_h = (mu * 4.0 / (hz * hz) * sn * sn + drag / (1.0 - phi)) / kRho;
  const int steps = 20;
  for (int n = 0; n < steps; ++n) s.step(dt);
  const double factor = std::pow(1.0 + dt * lambda_h, -steps);
  const FluidZProfile p = s.z_profile();
  for (std::size_t k = 0; k < p.z.size(); ++k)
    EXPECT_NEAR(p.u_x[k], A * factor * std::sin(M_PI * p.z[k] / Lz), 1e-10 * A) << "k = " << k;
  // and close to the continuous decay exp(-lambda t) (first order in dt: dt lambda = 0.03)
  const double lambda = (mu * M_PI * M_PI / (Lz * Lz) + drag / (1.0 - phi)) / kRho;
  EXPECT_NEAR(factor / std::exp(-lambda * steps * dt), 1.0, 0.02);
}

TEST(FluidPoiseuille, SecondOrderConvergence) {
  const double Lz = 1e-3, f = 4000.0;  // rho g_x (N/m^3): u_max = f Lz^2 / (8 eta) = 0.5 m/s
  std::vector<double> err, h;
  for (int nz : {8, 16, 32}) {
    FluidParams p = shear_params({2, 2, nz}, {0.1e-3, 0.1e-3, Lz}, 0.0);
    p.gravity = {f / kRho, 0, 0};
    FluidSolver s(p);
    for (int n = 0; n < 6; ++n) s.step(10.0);
    const FluidZProfile prof = s.z_profile();
    double e = 0;
    for (std::size_t k = 0; k < prof.z.size(); ++k)
      e = std::max(e, std::abs(prof.u_x[k] - poiseuille_velocity(prof.z[k], Lz, f, kEta)));
    err.push_back(e);
    h.push_back(Lz / nz);
  }
  for (std::size_t g = 1; g < err.size(); ++g) {
    const double order = std::log(err[g - 1] / err[g]) / std::log(h[g - 1] / h[g]);
    EXPECT_GT(order, 1.8) << "grids " << g - 1 << " -> " << g;
  }
}

// A smooth, time-dependent void fraction whose total is conserved (a travelling wave of the given
// period plus a fixed 3-D pattern), its Di Felice drag, and a moving solid phase (uz_amplitude
// sin(2 pi y) across the walls), on every cell at time t.
void travelling_wave_phase(const FluidGrid& g, double t, double period, double uz_amplitude, std::vector<double>& eps,
                           std::vector<double>& beta, std::vector<Vec3>& up) {
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const double x = g.cell_centre(0, i) / g.length(0), y = g.cell_centre(1, j) / g.length(1),
                     z = g.cell_centre(2, k) / g.length(2);
        const std::size_t c = g.packed_index(i, j, k);
        eps[c] = 0.6 + 0.1 * std::sin(2 * M_PI * (x - t / period)) + 0.05 * std::sin(2 * M_PI * y) * std::cos(M_PI * z);
        beta[c] = di_felice_low_re_drag_per_volume(1.0 - eps[c], kRadius, kEta);
        up[c] = {0.3 * z, 0.05 * std::cos(2 * M_PI * x), uz_amplitude * std::sin(2 * M_PI * y)};
      }
}

// A smooth, time-dependent void fraction whose total is conserved (a travelling wave plus a
// fixed 3-D pattern), a moving solid phase and drag: Eq. (1) must hold cell by cell each step.
TEST(FluidContinuity, MassConservedEveryStepWithTimeVaryingVoidFraction) {
  const double dt = 1e-7, period = 40 * dt;
  FluidParams p = shear_params({8, 4, 8}, {80e-6, 40e-6, 80e-6}, 0.5);
  FluidSolver s(p);
  const FluidGrid& g = s.grid();
  const std::size_t n = g.owned_cells();
  std::vector<double> eps(n), beta(n);
  std::vector<Vec3> up(n);
  auto fill = [&](double t) { travelling_wave_phase(g, t, period, 0.0, eps, beta, up); };
  fill(0.0);
  s.set_phase_fields(eps, beta, up);
  const double deps_dt = 0.1 * 2 * M_PI / period;  // the scale of d eps/dt
  for (int step = 1; step <= 60; ++step) {
    fill(step * dt);
    s.set_phase_fields(eps, beta, up);
    s.step(dt);
    EXPECT_LT(s.mass_residual(), 1e-9 * deps_dt) << "step " << step;
    EXPECT_LT(std::abs(s.last_step().volume_change_rate), 1e-9 * deps_dt) << "step " << step;
  }
  // The flow is really driven: the pressure and the vertical velocity are not trivial.
  double wmax = 0;
  for (int k = 1; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) wmax = std::max(wmax, std::abs(s.fields().velocity[2][g.index(i, j, k)]));
  EXPECT_GT(wmax, 1e-4);
}

// Hydrostatics through a random bed: eps grad p = eps rho g has the solution grad p = rho g,
// u = 0. A scheme with pressure-velocity decoupling would show an odd-even pressure mode or
// spurious currents; the MAC projection must show neither.
TEST(FluidPressure, NoCheckerboardNoSpuriousCurrents) {
  FluidParams p = shear_params({6, 6, 12}, {60e-6, 60e-6, 120e-6}, 0.0);
  p.gravity = {0, 0, -9.81};
  FluidSolver s(p);
  const FluidGrid& g = s.grid();
  const std::size_t n = g.owned_cells();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> phi(0.05, 0.6);
  std::vector<double> eps(n), beta(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double f = phi(rng);
    eps[c] = 1.0 - f;
    beta[c] = di_felice_low_re_drag_per_volume(f, kRadius, kEta);
  }
  s.set_phase_fields(eps, beta, std::vector<Vec3>(n));
  // The incremental projection relaxes geometrically to the hydrostatic state (~ x50 per 20 steps).
  for (int step = 0; step < 150; ++step) s.step(1e-4);
  double umax = 0, mode = 0, dev = 0;
  const double mean_z = 0.5 * g.length(2);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const Vec3 u = s.cell_velocity(i, j, k);
        umax = std::max(umax, norm(u));
        const double pr = s.fields().pressure[g.index(i, j, k)];
        mode += ((i + j + k) % 2 ? -1.0 : 1.0) * pr;
        dev = std::max(dev, std::abs(pr - kRho * p.gravity.z * (g.cell_centre(2, k) - mean_z)));
      }
  const double p_range = kRho * 9.81 * g.length(2);
  EXPECT_LT(umax, 1e-12);                                   // m/s (g dt = 1e-3 m/s)
  EXPECT_LT(std::abs(mode) / static_cast<double>(n), 1e-10 * p_range);  // odd-even mode
  EXPECT_LT(dev, 1e-9 * p_range);                           // exactly hydrostatic
}

// Table I time step with 10 um cells and Di Felice drag up to jamming (n beta dt/(eps rho) =
// 0.35 at phi = 0.64), plus a layer with 1000 times that drag (ratio ~350, where an explicit
// drag would diverge at once): the point-implicit drag must stay stable and bounded.
TEST(FluidStability, PaperTimeStepWithJammingDrag) {
  const double U = 0.5, dt = 1e-7;
  FluidSolver s(shear_params({7, 7, 33}, {70e-6, 70e-6, 330e-6}, U));
  const FluidGrid& g = s.grid();
  const std::size_t n = g.owned_cells();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> phi(0.1, 0.64), vel(-0.5, 0.5);
  std::vector<double> eps(n), beta(n);
  std::vector<Vec3> up(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double f = phi(rng);
    eps[c] = 1.0 - f;
    beta[c] = di_felice_low_re_drag_per_volume(f, kRadius, kEta);
    up[c] = {0.5 * U + 0.2 * vel(rng), 0.2 * vel(rng), 0.2 * vel(rng)};
  }
  const double beta_jam = di_felice_low_re_drag_per_volume(0.64, kRadius, kEta);
  EXPECT_NEAR(beta_jam * dt / (0.36 * kRho), 0.346, 0.001);
  for (int k = 14; k < 18; ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const std::size_t c = g.packed_index(i, j, k);
        eps[c] = 0.36;
        beta[c] = 1000.0 * beta_jam;
      }
  s.set_phase_fields(eps, beta, up);
  s.initialise_simple_shear();
  EXPECT_GT(s.max_stable_time_step(), dt);
  for (int step = 0; step < 200; ++step) {
    s.step(dt);
    ASSERT_LT(s.mass_residual(), 1e-9 * U / g.min_spacing()) << "step " << step;
  }
  double umax = 0;
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) umax = std::max(umax, norm(s.cell_velocity(i, j, k)));
  EXPECT_TRUE(std::isfinite(umax));
  EXPECT_LT(umax, 1.5 * U);  // bounded by the wall and solid velocities
}

TEST(FluidSampling, VelocityAtIsExactForLinearShearAndPeriodic) {
  const double U = 0.5, Lz = 1e-3;
  FluidSolver s(shear_params({3, 2, 10}, {0.3e-3, 0.2e-3, Lz}, U));
  s.initialise_simple_shear();
  for (double z : {0.0, 1e-6, 0.03e-3, 0.5e-3, 0.97e-3, Lz}) {
    for (double x : {-0.37e-3, 0.0, 0.11e-3, 0.299e-3}) {
      const Vec3 u = s.velocity_at({x, 0.13e-3, z});
      EXPECT_NEAR(u.x, U * z / Lz, 1e-15) << "x = " << x << " z = " << z;
      EXPECT_NEAR(u.y, 0.0, 1e-15);
      EXPECT_NEAR(u.z, 0.0, 1e-15);
    }
  }
}

// A z-slab of a distributed run (docs/mpi.md, stage 2): the whole grid's spacings and positions
// bit for bit, its own layers, walls only where it ends at one; a whole grid owns both walls.
TEST(FluidGridSlab, KeepsTheWholeGridsGeometryAndKnowsItsWalls) {
  const FluidGrid whole({60e-6, 60e-6, 120e-6}, {2, 3, 12});
  EXPECT_FALSE(whole.partitioned());
  EXPECT_TRUE(whole.bottom_wall() && whole.top_wall());
  EXPECT_EQ(whole.nz_whole(), 12);
  const FluidGrid mid = FluidGrid::slab(whole, 4, 8, Comm::self(), 0, 2);
  EXPECT_TRUE(mid.partitioned());
  EXPECT_EQ(mid.nz(), 4);
  EXPECT_EQ(mid.k_offset(), 4);
  EXPECT_EQ(mid.nz_whole(), 12);
  EXPECT_FALSE(mid.bottom_wall() || mid.top_wall());
  EXPECT_EQ(mid.storage_size(), whole.stride(2) * 6);
  EXPECT_EQ(mid.owned_cells(), 2u * 3u * 4u);
  for (int d = 0; d < 3; ++d) EXPECT_EQ(mid.h(d), whole.h(d));
  for (int k = -1; k <= 4; ++k) {
    EXPECT_EQ(mid.cell_centre(2, k), whole.cell_centre(2, k + 4));
    EXPECT_EQ(mid.face_position(2, k), whole.face_position(2, k + 4));
  }
  EXPECT_EQ(mid.cell_centre(0, 1), whole.cell_centre(0, 1));
  const FluidGrid bottom = FluidGrid::slab(whole, 0, 4, Comm::self(), -1, 1);
  EXPECT_TRUE(bottom.bottom_wall());
  EXPECT_FALSE(bottom.top_wall());
  EXPECT_THROW(FluidGrid::slab(whole, 5, 5, Comm::self(), -1, -1), InputError);
  EXPECT_THROW(FluidGrid::slab(whole, 10, 13, Comm::self(), -1, -1), InputError);
}

// A brick cut in x and z: the whole grid's positions bit for bit along every axis, its own
// cells, walls only in z; a wall along a periodic axis or an empty range is refused.
TEST(FluidGridSlab, BrickKeepsTheWholeGridsGeometry) {
  const FluidGrid whole({50e-6, 40e-6, 70e-6}, {5, 4, 7});
  const FluidGrid b = FluidGrid::brick(whole, {2, 0, 3}, {5, 4, 7}, Comm::self(), {{{1, 1}, {0, 0}, {2, -1}}});
  EXPECT_TRUE(b.partitioned());
  EXPECT_EQ(b.nx(), 3);
  EXPECT_EQ(b.ny(), 4);
  EXPECT_EQ(b.nz(), 4);
  EXPECT_EQ(b.offset(0), 2);
  EXPECT_EQ(b.offset(2), 3);
  EXPECT_EQ(b.n_whole(0), 5);
  EXPECT_FALSE(b.bottom_wall());
  EXPECT_TRUE(b.top_wall());
  EXPECT_EQ(b.stride(1), 5u);
  EXPECT_EQ(b.storage_size(), 5u * 6u * 6u);
  EXPECT_EQ(b.owned_cells(), 3u * 4u * 4u);
  for (int i = -1; i <= 3; ++i) {
    EXPECT_EQ(b.cell_centre(0, i), whole.cell_centre(0, i + 2));
    EXPECT_EQ(b.face_position(0, i), whole.face_position(0, i + 2));
  }
  EXPECT_EQ(b.cell_centre(2, 0), whole.cell_centre(2, 3));
  EXPECT_THROW(FluidGrid::brick(whole, {0, 0, 0}, {5, 4, 7}, Comm::self(), {{{-1, 1}, {0, 0}, {-1, -1}}}), InputError);
  EXPECT_THROW(FluidGrid::brick(whole, {3, 0, 0}, {3, 4, 7}, Comm::self(), {{{1, 1}, {0, 0}, {-1, -1}}}), InputError);
}

// fluid.partition = "bricks" on one rank is the whole grid; with a decomposition that does not
// fit the grid it is refused on several ranks only (mpi test), so here: the key's values.
TEST(FluidInput, PartitionValues) {
  FluidParams p;
  for (const char* v : {"auto", "whole", "bricks", "z-slabs"}) {
    p.partition = v;
    EXPECT_NO_THROW(validate(p)) << v;
  }
  p.partition = "slabs";
  try {
    validate(p);
    ADD_FAILURE() << "fluid.partition = slabs accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fluid.partition"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("\"bricks\""), std::string::npos);
  }
}

// On a one-rank communicator the solver keeps the whole grid (the serial path, unchanged).
TEST(FluidGridSlab, OneRankSolverIsWhole) {
  const FluidSolver s(shear_params({2, 2, 6}, {60e-6, 60e-6, 120e-6}, 1e-3), nullptr, Comm::self());
  EXPECT_FALSE(s.partitioned());
  EXPECT_EQ(s.local_grid().nz(), 6);
  EXPECT_EQ(s.grid().storage_size(), s.local_grid().storage_size());
}

TEST(FluidInput, BadParametersNameKeyValueAndAllowed) {
  FluidParams p;
  p.viscosity = -1;
  try {
    FluidSolver s(p);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "fluid.viscosity");
    EXPECT_EQ(e.value(), "-1");
    EXPECT_FALSE(e.allowed().empty());
  }
  FluidParams q;
  q.cells = {7, 7, 1};
  EXPECT_THROW(FluidSolver{q}, InputError);
  q = FluidParams{};
  q.top_wall_velocity = {0.5, 0, 0.1};
  EXPECT_THROW(FluidSolver{q}, InputError);
  FluidSolver s(FluidParams{});
  EXPECT_THROW(s.step(0.0), InputError);
  EXPECT_THROW(s.set_uniform_phase(1.2, 0.0, {}), InputError);
  EXPECT_THROW(s.set_uniform_phase(0.5, -1.0, {}), InputError);
  EXPECT_THROW(s.set_phase_fields(std::vector<double>(3, 0.5), std::vector<double>(3, 0.0), std::vector<Vec3>(3)),
               InputError);
}

TEST(FluidOutput, VtkFramesAndCollection) {
  const auto dir = std::filesystem::temp_directory_path() / "slurry_test_fluid_vtk";
  std::filesystem::remove_all(dir);
  FluidSolver s(shear_params({2, 2, 4}, {20e-6, 20e-6, 40e-6}, 0.1));
  VtkCollection vtk(dir / "fluid.pvd");
  vtk.write_frame(s);
  s.step(1e-7);
  const auto second = vtk.write_frame(s);
  EXPECT_TRUE(std::filesystem::exists(dir / "fluid_000000.vtr"));
  std::ifstream in(second);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("<RectilinearGrid WholeExtent=\"0 2 0 2 0 4\">"), std::string::npos);
  EXPECT_NE(text.str().find("Name=\"fluid_velocity\""), std::string::npos);
  const std::string pvd = vtk.pvd_text();
  EXPECT_NE(pvd.find("file=\"fluid_000001.vtr\""), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "fluid.pvd"));
  std::filesystem::remove_all(dir);
}

TEST(FluidReference, BrinkmanLengthOfDiFeliceIsEq60WithFactor096) {
  for (double phi : {0.1, 0.55}) {
    const double drag = di_felice_low_re_drag_per_volume(phi, kRadius, kEta);
    const double ratio = brinkman_length(phi, kEta, 2.5, 7.6, drag) / brinkman_length_eq60(phi, kRadius, kEta, 2.5, 7.6);
    EXPECT_NEAR(ratio, 1.0 / std::sqrt(4.8 * 4.8 / 24.0), 1e-12);
  }
}

// The momentum operator and its inverse diagonal from the face viscosities computed once per step
// (momentum_face_viscosities) give the bits of the form that averages mu_eff at every
// application, on every unknown face of each component, on odd grids and the Table I grid.
TEST(FluidOperators, FaceViscositiesGiveTheSameBits) {
  for (const std::array<int, 3> cells : {std::array<int, 3>{3, 5, 4}, std::array<int, 3>{7, 7, 33},
                                         std::array<int, 3>{1, 2, 2}}) {
    const FluidGrid g({0.23e-3, 0.3e-3, 1e-3}, cells);
    std::mt19937 rng(53);
    std::uniform_real_distribution<double> u(0.5, 2.0), v(-1.0, 1.0);
    std::vector<double> mu = g.make_field(0.0);
    g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) { mu[P] = 1e-3 * u(rng); });
    fill_cell_halo(g, mu);
    for (int d = 0; d < 3; ++d) {
      std::vector<double> a = g.make_field(0.0), p = g.make_field(0.0);
      g.for_each(0, g.nz(), [&](int, int, int, std::size_t P) {
        a[P] = 1e6 * u(rng);
        p[P] = v(rng);
      });
      fill_velocity_halo(g, d, p, 0.3, -0.7);
      FaceVector kf;
      momentum_face_viscosities(g, d, mu, kf);
      std::vector<double> l0 = g.make_field(0.0), l1 = g.make_field(0.0), q0 = g.make_field(0.0), q1 = g.make_field(0.0);
      implicit_viscous_term(g, d, mu, p, l0);
      implicit_viscous_term(g, d, mu, kf, p, l1);
      std::vector<double> p0 = p, p1 = p;
      apply_momentum_operator(g, d, mu, a, p0, q0);
      apply_momentum_operator(g, d, mu, kf, a, p1, q1);
      std::vector<double> d0 = g.make_field(0.0), d1 = g.make_field(0.0);
      momentum_inverse_diagonal(g, d, mu, a, d0);
      momentum_inverse_diagonal(g, d, mu, kf, a, d1);
      int checked = 0;
#if defined(__FMA__)
      // A build that may fuse multiply-adds (-march=native; the default preset is portable x86-64,
      // without FMA) is free to fuse the two loops differently: equal to round-off there.
      const auto scale = [&](const std::vector<double>& x) {
        return g.max(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int, std::size_t P) { return std::abs(x[P]); });
      };
      const double tl = 1e-12 * scale(l0), tq = 1e-12 * scale(q0), td = 1e-12 * scale(d0);
#else
      const double tl = 0.0, tq = 0.0, td = 0.0;
#endif
      g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int i, int j, int k, std::size_t P) {
        EXPECT_NEAR(l0[P], l1[P], tl) << "L, component " << d << " at " << i << "," << j << "," << k;
        EXPECT_NEAR(q0[P], q1[P], tq) << "a p - L, component " << d << " at " << i << "," << j << "," << k;
        EXPECT_NEAR(d0[P], d1[P], td) << "1 / diagonal, component " << d << " at " << i << "," << j << "," << k;
        ++checked;
      });
      EXPECT_GT(checked, 0);
      EXPECT_NE(l0[g.index(0, 0, 1)], 0.0);  // a non-trivial operator
    }
  }
}

TEST(FluidThreads, ComponentsSideBySideGiveTheBitsOfOneThread) {
  // A small grid on several threads runs the momentum predictor's three components (and the
  // three stress divergences of the buoyancy) side by side (FluidGrid::components_side_by_side).
  // Each component's arithmetic is that of one thread: every velocity, pressure and stress
  // divergence entry must have the bits of a run on one thread, here through 8 steps of a
  // driven flow with time-varying phase fields (convection on, so that every term is there).
  const double dt = 1e-7, period = 40 * dt;
  FluidParams prm = shear_params({6, 5, 9}, {60e-6, 50e-6, 90e-6}, 0.5);
  prm.convection = true;
  prm.gravity = {0.0, 0.0, -9.81};
  const int threads_before = omp_get_max_threads();
  auto run = [&](int threads, std::vector<Vec3>& div_stress) {
    omp_set_num_threads(threads);
    FluidSolver s(prm);
    const FluidGrid& g = s.grid();
    EXPECT_EQ(g.components_side_by_side(), threads > 1);
    const std::size_t n = g.owned_cells();
    std::vector<double> eps(n), beta(n);
    std::vector<Vec3> up(n), fb(n);
    for (int step = 0; step <= 8; ++step) {
      travelling_wave_phase(g, step * dt, period, 0.02, eps, beta, up);
      for (int k = 0; k < g.nz(); ++k)
        for (int j = 0; j < g.ny(); ++j)
          for (int i = 0; i < g.nx(); ++i)
            fb[g.packed_index(i, j, k)] = {1e3 * std::cos(2 * M_PI * g.cell_centre(1, j) / g.length(1)), 0.0,
                                           5e2 * g.cell_centre(0, i) / g.length(0)};
      s.set_phase_fields(eps, beta, up);
      s.set_body_force(fb);
      s.step(dt);
    }
    effective_stress_divergence(s, div_stress);
    return s.fields();
  };
  std::vector<Vec3> div1, div2;
  const FluidFields one = run(1, div1), two = run(2, div2);
  omp_set_num_threads(threads_before);
  std::size_t moving = 0;
  for (int d = 0; d < 3; ++d) {
    ASSERT_EQ(one.velocity[d].size(), two.velocity[d].size());
    for (std::size_t P = 0; P < one.velocity[d].size(); ++P) {
      moving += std::abs(one.velocity[d][P]) > 1e-6;
      ASSERT_EQ(std::memcmp(&one.velocity[d][P], &two.velocity[d][P], sizeof(double)), 0) << "u_" << d << " at " << P;
    }
  }
  EXPECT_GT(moving, one.velocity[0].size());  // a driven flow in more than one component
  for (std::size_t P = 0; P < one.pressure.size(); ++P)
    ASSERT_EQ(std::memcmp(&one.pressure[P], &two.pressure[P], sizeof(double)), 0) << "p at " << P;
  ASSERT_EQ(div1.size(), div2.size());
  for (std::size_t c = 0; c < div1.size(); ++c)
    ASSERT_EQ(std::memcmp(&div1[c], &div2[c], sizeof(Vec3)), 0) << "div S* at cell " << c;
}

TEST(FluidThreads, AFailingComponentIsRethrownAfterTheRegion) {
  // An exception may not leave an OpenMP region (std::terminate): for_components catches each
  // and rethrows the lowest component's, the one that one after the other would throw first.
  const FluidGrid g({60e-6, 50e-6, 90e-6}, {6, 5, 9});
  const int threads_before = omp_get_max_threads();
  for (const int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    EXPECT_EQ(g.components_side_by_side(), threads > 1);
    std::atomic<int> ran{0};
    try {
      g.for_components([&](int d) {
        ++ran;
        if (d >= 1) throw RuntimeFailure("component " + std::to_string(d));
      });
      ADD_FAILURE() << "no exception with " << threads << " threads";
    } catch (const RuntimeFailure& e) {
      EXPECT_STREQ(e.what(), "component 1") << threads << " threads";
    }
    EXPECT_EQ(ran.load(), threads > 1 ? 3 : 2) << threads << " threads";
  }
  omp_set_num_threads(threads_before);
}

TEST(ViscousStress, StressDivergenceHasTheSameBitsAtEveryRegisterWidth) {
  // stress_divergence runs its loop at the run's register width (SSE2, AVX2, AVX-512: the
  // operations lane by lane, no fused multiply-add): every width the CPU has must give the bits
  // of two lanes, on random fields, every layer and every entry the loop writes.
  const FluidGrid g({60e-6, 45e-6, 90e-6}, {7, 5, 9});
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> uu(-1e-2, 1e-2), ue(0.0, 5e-3);
  FaceVector u, v;
  for (int d = 0; d < 3; ++d) {
    u[d].resize(g.storage_size());
    v[d].resize(g.storage_size());
    for (std::size_t P = 0; P < g.storage_size(); ++P) {
      u[d][P] = uu(rng);
      v[d][P] = uu(rng);
    }
  }
  std::vector<double> extra(g.storage_size());
  for (double& e : extra) e = ue(rng);
  const int lanes_before = packed_pair_lanes();
  auto run = [&](int lanes) {
    set_packed_pair_lanes(lanes);
    std::array<std::vector<double>, 3> out;
    for (int d = 0; d < 3; ++d) {
      out[d].assign(g.storage_size(), 0.0);
      stress_divergence(g, d, 1e-3, extra, u, v, out[d]);
    }
    return out;
  };
  const auto two = run(2);
  std::size_t nonzero = 0;
  for (int d = 0; d < 3; ++d)
    for (const double x : two[d]) nonzero += x != 0.0;
  EXPECT_GT(nonzero, g.owned_cells());
  int widths = 0;
  for (const int lanes : {4, 8}) {
    if (!packed_pair_lanes_available(lanes)) continue;
    ++widths;
    const auto wide = run(lanes);
    for (int d = 0; d < 3; ++d)
      for (std::size_t P = 0; P < g.storage_size(); ++P)
        ASSERT_EQ(std::memcmp(&wide[d][P], &two[d][P], sizeof(double)), 0) << lanes << " lanes, d " << d << ", " << P;
  }
  set_packed_pair_lanes(lanes_before);
  std::printf("stress divergence: %d wider widths checked against two lanes\n", widths);
}

}  // namespace
}  // namespace slurry
