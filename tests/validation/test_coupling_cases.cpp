// Validation of the fluid-particle coupling (src/slurry/coupling) with the fluid solver:
// a neutrally buoyant sphere in Couette flow, the terminal velocity of a heavy sphere, hindered
// settling, and shear flow through a motionless random bed (Sec. VI.A.2, Fig. 3).
// Seconds each. Numbers are printed and collected in docs/physics_coupling.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <vector>

#include "slurry/coupling/fluid_particle_coupling.hpp"
#include "slurry/coupling/frozen_bed.hpp"
#include "slurry/coupling/fluid_stress_sampling.hpp"
#include "slurry/domain/box.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/fluid/mixture_viscosity.hpp"
#include "slurry/fluid/reference_solutions.hpp"
#include "slurry/particles/integrator.hpp"
#include "slurry/particles/packing.hpp"

namespace slurry {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kEta = 1e-3, kRho = 1e3;
double sphere_volume(double a) { return 4.0 / 3.0 * kPi * a * a * a; }

FluidParams fluid_params(std::array<int, 3> cells, Vec3 size, Vec3 U, Vec3 gravity = {}) {
  FluidParams f;
  f.cells = cells;
  f.box_size = size;
  f.top_wall_velocity = U;
  f.viscosity = kEta;
  f.density = kRho;
  f.gravity = gravity;
  return f;
}

ParticleSet make_particles(const std::vector<Vec3>& x, const std::vector<double>& a, double density) {
  ParticleSet p;
  p.resize(x.size());
  for (std::size_t r = 0; r < x.size(); ++r) {
    p.set_position(r, x[r]);
    p.radius[r] = a[r];
    const double m = density * sphere_volume(a[r]);
    p.inv_mass[r] = 1.0 / m;
    p.inv_inertia[r] = 1.0 / (0.4 * m * a[r] * a[r]);
    p.id[r] = static_cast<std::int64_t>(r);
  }
  return p;
}

// Di Felice, Eqs. (20)-(23), written out again here (independently of coupling/drag.hpp): the
// drag force on a sphere of radius a at slip s in fluid of volume fraction eps.
double di_felice_force(double a, double s, double eps) {
  const double re = eps * kRho * s * 2 * a / kEta;
  const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2);
  const double chi = 3.7 - 0.65 * std::exp(-std::pow(1.5 - std::log10(re), 2) / 2);
  return kPi * a * a * 0.5 * kRho * s * s * cd * std::pow(eps, 2 - chi);
}
// The slip at which that force equals F (bisection; the force grows with s).
double di_felice_slip(double a, double eps, double F) {
  double lo = 0, hi = 1.0;
  while (di_felice_force(a, hi, eps) < F) hi *= 2;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (di_felice_force(a, mid, eps) < F ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// A small CFD-DEM loop: velocity Verlet on the particles with weight, drag and buoyancy (no
// contacts: the particles of these cases never touch), one fluid step every `interval` steps.
struct MiniLoop {
  FluidSolver& fluid;
  FluidParticleCoupling& coupling;
  ParticleSet& p;
  Box box;
  Vec3 gravity;
  double dt;
  int interval;
  bool torque = false;
  long step = 0;

  void forces() {
    std::fill(p.fx.begin(), p.fx.end(), 0.0);
    std::fill(p.fy.begin(), p.fy.end(), 0.0);
    std::fill(p.fz.begin(), p.fz.end(), 0.0);
    std::fill(p.tx.begin(), p.tx.end(), 0.0);
    std::fill(p.ty.begin(), p.ty.end(), 0.0);
    std::fill(p.tz.begin(), p.tz.end(), 0.0);
    for (std::size_t r = 0; r < p.size(); ++r) {
      const double m = 1.0 / p.inv_mass[r];
      p.fx[r] += m * gravity.x;
      p.fy[r] += m * gravity.y;
      p.fz[r] += m * gravity.z;
    }
    coupling.add_to_particles(p, fluid, torque);
  }
  void start() {
    coupling.to_fluid(p, fluid);
    fluid.step(dt * interval);
    forces();
  }
  void advance(long n) {
    for (long s = 0; s < n; ++s) {
      kick_drift(p, dt, p.x, p.y, p.z);  // half kick and drift
      wrap_into_box(p, box);
      if (++step % interval == 0) {
        coupling.to_fluid(p, fluid);
        fluid.step(dt * interval);
      }
      forces();
      half_kick(p, dt);
    }
  }
};

// --- 1. A neutrally buoyant sphere in Couette flow moves with the local fluid velocity -------
TEST(CouplingCouette, NeutrallyBuoyantSphereMovesWithTheFluidAndSpinsAtHalfTheShearRate) {
  const Vec3 L{160e-6, 160e-6, 640e-6};
  const double U = 0.05, rate = U / L.z, a = 5e-6;
  FluidSolver fluid(fluid_params({4, 4, 16}, L, {U, 0, 0}));
  fluid.initialise_simple_shear();
  // Starts at rest in the middle of cell (0, 2, 5) = [0, 40] x [80, 120] x [200, 240] um; it moves
  // 7 um in x during the run, so its 29 points stay in that cell (a point crossing a cell face
  // moves V_p/29 of solid between two cells within one fluid step: the fluid answers with a
  // short displacement burst, Eq. (1); see docs/physics_coupling.md).
  ParticleSet p = make_particles({{10e-6, 100e-6, 220e-6}}, {a}, kRho);
  FluidParticleCoupling coupling(fluid.grid(), fluid.params());
  // tau_p = m/beta = 5.8 us, rotational tau = I/(8 pi eta a^3) = 1.7 us: dt = 0.2 us.
  MiniLoop loop{fluid, coupling, p, Box{L}, {}, 2e-7, 10, true};
  loop.start();
  loop.advance(2490);  // 0.5 ms = 86 tau_p
  const double ue_before = fluid.velocity_at(p.position(0)).x;
  loop.advance(10);
  const Vec3 u = p.velocity(0), x = p.position(0);
  const Vec3 ue = fluid.velocity_at(x);
  const double ideal = U * x.z / L.z;
  const Vec3 we = fluid_rotation_at(fluid, x);
  std::printf("[couette] u_r = (%.9e, %.3e, %.3e), u_e(x_r) = (%.9e, %.3e, %.3e), U z/Lz = %.9e; "
              "omega_r,y = %.6e, omega_e,y = %.6e, rate/2 = %.6e\n",
              u.x, u.y, u.z, ue.x, ue.y, ue.z, ideal, p.wy[0], we.y, 0.5 * rate);
  // With the fluid at its centre, up to small effects of order St = tau_p/tau_flow and of its
  // own disturbance of the flow (its Einstein viscosity in its cell, phi = 0.8 %): the fluid is
  // still recovering, on the viscous time of the box (rho Lz^2/(pi^2 eta) = 40 ms), from the
  // momentum the particle took at the start, so u_e at the particle rises at du_e/dt and the
  // particle lags by tau_p du_e/dt (tau_p = m/beta); the buoyancy of the disturbed stress adds
  // F_b/beta. Both are ~3e-7 m/s and nearly cancel (measured slip 3.3e-8 m/s = 1.9e-6 u).
  const double due_dt = (ue.x - ue_before) / (10 * loop.dt);
  const double tau_p = 1.0 / (p.inv_mass[0] * coupling.particle_drag_coefficient()[0]);
  std::printf("[couette] slip u_r - u_e = (%.3e, %.3e, %.3e) m/s; tau_p du_e/dt = %.3e, F_b,x/beta = %.3e m/s; "
              "|omega_r - omega_e| = %.3e 1/s\n",
              (u - ue).x, (u - ue).y, (u - ue).z, tau_p * due_dt,
              coupling.particle_buoyancy(0).x / coupling.particle_drag_coefficient()[0],
              norm(p.angular_velocity(0) - we));
  EXPECT_LT(norm(u - ue), 1e-5 * ideal);
  EXPECT_LT(std::abs(u.x - ideal), 1e-3 * ideal);  // the particle barely disturbs the flow
  EXPECT_LT(std::abs(x.z - 220e-6), 1e-4 * a);     // no lift in this model; it follows w_e (~1e-7 m/s)
  EXPECT_LT(norm(p.angular_velocity(0) - we), 1e-6 * rate);  // Eq. (25): omega_r -> omega_e
  // The particle's Einstein viscosity in its cell (phi = 0.8 %) lowers the local shear rate a
  // little: omega_e differs from rate/2 by O(phi).
  EXPECT_NEAR(we.y, 0.5 * rate, 0.01 * rate);
}

// --- 2. A heavy sphere in a large quiescent box reaches the terminal slip of Di Felice's drag --
TEST(CouplingSettling, HeavySphereReachesTheTerminalVelocityOfTheImplementedDrag) {
  // a = 50 um, rho_p = 3000: Re ~ 1, where C_D = (0.63 + 4.8/sqrt(Re))^2 is 20 % above Stokes.
  const double a = 50e-6, rho_p = 3000, g = 9.81, h = 500e-6;
  const Vec3 L{8 * h, 8 * h, 12 * h};
  FluidSolver fluid(fluid_params({8, 8, 12}, L, {}, {0, 0, -g}));
  const double z0 = 9 * h - 60e-6;  // near the top of cell k = 8: it stays inside that cell
  ParticleSet p = make_particles({{4.5 * h, 3.5 * h, z0}}, {a}, rho_p);
  FluidParticleCoupling coupling(fluid.grid(), fluid.params());
  MiniLoop loop{fluid, coupling, p, Box{L}, {0, 0, -g}, 1e-4, 5};
  // Hydrostatic pressure first (the particle held at rest).
  for (int s = 0; s < 40; ++s) {
    coupling.to_fluid(p, fluid);
    fluid.step(5e-4);
  }
  loop.start();
  loop.advance(250);  // 25 ms, ~ 15 particle relaxation times
  const Vec3 x = p.position(0), u = p.velocity(0), ue = fluid.velocity_at(x);
  const double slip = ue.z - u.z;
  const double eps = 1 - sphere_volume(a) / (h * h * h);  // all 29 points in one cell
  const double weight = (rho_p - kRho) * sphere_volume(a) * g;
  const double expected = di_felice_slip(a, eps, weight);
  const double stokes = weight / (6 * kPi * kEta * a);
  std::printf("[terminal] z %.6e -> %.6e; slip %.6e m/s, Di Felice %.6e (Re %.3f), Stokes %.6e; lab velocity %.6e "
              "(fluid at the particle %.3e)\n",
              z0, x.z, slip, expected, kRho * expected * 2 * a / kEta, stokes, -u.z, ue.z);
  EXPECT_NEAR(slip / expected, 1.0, 0.02);
  EXPECT_EQ(coupling.solid_volume()[fluid.grid().packed_index(4, 3, 8)], sphere_volume(a));
}

// --- 3. Hindered settling: the drag-buoyancy balance of a homogeneous suspension ------------
//
// With Jackson's buoyancy (Eq. 14, -V_p div S*) the weight of the suspension is carried by the
// fluid pressure: in a column with no net volume flux, -dp/dz = rho_m g (rho_m the mixture
// density), so the buoyancy on a particle is V_p rho_m g and the drag balances V_p (rho_p - rho_m) g
// = eps V_p (rho_p - rho_e) g. With Di Felice at low Re, beta = 5.76 pi eta a eps^(1 - chi), the
// slip is therefore u_s = u_0 eps^chi (u_0 the single-sphere terminal velocity of this drag) and
// the settling velocity relative to the walls (eps u_e + phi u_p = 0) is u_p = eps u_s =
// u_0 eps^(chi + 1) = u_0 eps^4.7: Richardson-Zaki with n = 4.7 (measured n = 4.65 at low Re).
// (With the buoyancy of the fluid density instead, -V_p rho_e g, the slip would go as
// eps^(chi - 1).)
//
// The test: particles frozen in space, all moving at a prescribed velocity -V e_z; eps is then
// constant in time and the fluid (one cell in x and y, layers in z) stays at rest, so the slip is
// V. The fluid's pressure gradient responds to the drag handed to it; the settling velocity is
// the V at which drag + buoyancy (what add_to_particles gives) balance the weight. That is the
// same force balance a freely settling particle reaches after its relaxation time m/beta
// (microseconds here, while it moves nanometres), without needing contacts to keep the particles
// apart. Each layer holds the same number of particles with their centres at least a from the
// layer faces, so that every fluid cell has the same solid fraction (the sampling noise of phi
// per cell biases any closure nonlinear in eps, ~ chi(chi+1) var(phi)/2 eps^2, which this test
// keeps out; overlaps between particles do not matter to a closure that sees only eps).
double settling_balance(double phi, int* particles, double* eps_cell) {
  const double a = 4e-6, rho_p = 2000, g = 9.81, hz = 20e-6;
  const Vec3 L{50e-6, 50e-6, 6 * hz};
  const int per_layer = static_cast<int>(std::lround(phi * L.x * L.y * hz / sphere_volume(a)));
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> ux(0, L.x), uy(0, L.y), uz(a, hz - a);
  std::vector<Vec3> x;
  for (int k = 0; k < 6; ++k)
    for (int n = 0; n < per_layer; ++n) x.push_back({ux(rng), uy(rng), k * hz + uz(rng)});
  ParticleSet p = make_particles(x, std::vector<double>(x.size(), a), rho_p);
  *particles = static_cast<int>(x.size());
  FluidSolver fluid(fluid_params({1, 1, 6}, L, {}, {0, 0, -g}));
  FluidParticleCoupling coupling(fluid.grid(), fluid.params());
  const double weight = rho_p * sphere_volume(a) * g * static_cast<double>(x.size());
  // Net upward force from the fluid minus the weight, at prescribed settling velocity V.
  auto imbalance = [&](double V) {
    for (std::size_t r = 0; r < p.size(); ++r) p.set_velocity(r, {0, 0, -V});
    for (int s = 0; s < 6; ++s) {
      coupling.to_fluid(p, fluid);
      fluid.step(1e-6);
    }
    const Vec3 drag = coupling.add_to_particles(p, fluid, false);
    return drag.z + coupling.last_buoyancy().z - weight;
  };
  // Secant iteration (the balance is nearly linear in V at these Re).
  double v0 = 0, v1 = 1e-5, f0 = imbalance(v0), f1 = imbalance(v1);
  for (int it = 0; it < 12 && std::abs(f1) > 1e-12 * weight; ++it) {
    const double v2 = v1 - f1 * (v1 - v0) / (f1 - f0);
    v0 = v1;
    f0 = f1;
    v1 = v2;
    f1 = imbalance(v1);
  }
  *eps_cell = coupling.void_fraction()[2];
  return v1;
}

TEST(CouplingSettling, HinderedSettlingFollowsTheClosureVoidageLaw) {
  const double a = 4e-6, rho_p = 2000, g = 9.81;
  std::vector<double> log_eps, log_u;
  for (const double phi : {0.1, 0.2, 0.3}) {
    int n = 0;
    double eps = 0;
    const double slip = settling_balance(phi, &n, &eps);
    // Independently: drag = eps V_p (rho_p - rho_e) g at the slip, Di Felice at eps.
    const double expected = di_felice_slip(a, eps, eps * sphere_volume(a) * (rho_p - kRho) * g);
    const double u0 = di_felice_slip(a, 1.0, sphere_volume(a) * (rho_p - kRho) * g);
    std::printf("[hindered] phi %.3f (%d particles, eps %.5f): slip %.6e m/s, expected %.6e (rel %.2e); "
                "settling eps*slip/u0 = %.5f, eps^4.7 = %.5f\n",
                1 - eps, n, eps, slip, expected, slip / expected - 1, eps * slip / u0, std::pow(eps, 4.7));
    EXPECT_NEAR(slip / expected, 1.0, 1e-6) << phi;
    log_eps.push_back(std::log(eps));
    log_u.push_back(std::log(eps * slip / u0));
  }
  // Richardson-Zaki exponent of the settling velocity: chi + 1 = 4.7 at Re -> 0 (Re ~ 1e-4 here,
  // where chi = 3.7 - 1e-5 and the 0.63 term of C_D adds < 1 %).
  const double n_rz = (log_u[2] - log_u[0]) / (log_eps[2] - log_eps[0]);
  std::printf("[hindered] Richardson-Zaki exponent of the settling velocity: %.4f\n", n_rz);
  EXPECT_NEAR(n_rz, 4.7, 0.05);
}

// --- 4. Shear flow through a motionless random bed, Eqs. (59)-(60), Fig. 3 --------------------
//
// Frozen particles (zero velocity), divided-approach eps on 10 um cells as in the paper, Di Felice
// drag per cell, the top wall moving at U (coupling/frozen_bed.hpp, shared with `slurry validate
// porous_medium`). Reference: Eq. (59) with the Brinkman length of the drag actually applied
// (docs/physics_fluid.md: Eq. (60) with 9/2 -> 4.32). Also a 1-D solve with the layer-averaged eps
// and n beta of the same bed, which separates the cell-to-cell noise of the divided approach
// (3-D vs 1-D) from the bed's own phi profile (wall depletion, layering; 1-D vs Eq. 59).
void print_bed(const FrozenBedResult& r) {
  std::printf("[bed] dt %.3e s, %d steps to the steady state; interior cells: phi sd %.4f\n", r.time_step, r.steps,
              r.phi_cell_sd);
  std::printf("[bed] phi %.4f, xi %.3f um: z/um, u/U (3-D), u/U (1-D layer means), Eq. (59), layer phi\n", r.phi_bed,
              r.xi * 1e6);
  for (std::size_t k = r.z.size() > 5 ? r.z.size() - 5 : 0; k < r.z.size(); ++k)
    std::printf("[bed]   %6.1f  %.5f  %.5f  %.5f  %.4f\n", r.z[k] * 1e6, r.u_x[k] / r.wall_velocity,
                r.u_x_layers[k] / r.wall_velocity, r.u_x_eq59[k] / r.wall_velocity, r.phi_layer[k]);
  std::printf("[bed] max node error vs Eq. (59) %.4f U, vs 1-D layer means %.4f U; flux width (midpoint) 3-D %.3f um, "
              "1-D %.3f um, Eq. (59) %.3f um (exact %.3f um); clamped cells %zu of %zu\n",
              r.node_error_59, r.node_error_1d, r.width_3d * 1e6, r.width_1d * 1e6, r.width_59 * 1e6,
              r.width_exact * 1e6, r.clamped_cells, r.cells);
}

TEST(CouplingPorousMedium, DenseBedPhi055) {
  const FrozenBedResult r = shear_through_frozen_bed(dense_bed({60e-6, 60e-6, 100e-6}, 0.55, 3), 10e-6);
  print_bed(r);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.phi_bed, 0.55, 0.01);
  // Fig. 3's claim is the width of the boundary layer; see docs/physics_coupling.md for why the
  // node values cannot be expected to match on this grid (xi = 1.7 um < h = 10 um, phi per cell
  // from 0.02 to 0.9). Width by the same quadrature as Eq. (59): within 20 %.
  EXPECT_NEAR(r.width_3d / r.width_59, 1.0, 0.2);
}

TEST(CouplingPorousMedium, DiluteBedPhi010) {
  // Random sequential addition of a 1:1 (by volume) 5/7 um mixture, non-overlapping, inside the walls.
  const FrozenBedResult r = shear_through_frozen_bed(dilute_bed({100e-6, 100e-6, 150e-6}, 0.10, 23), 10e-6);
  print_bed(r);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.phi_bed, 0.10, 0.005);
  EXPECT_NEAR(r.width_3d / r.width_59, 1.0, 0.2);
}

}  // namespace
}  // namespace slurry
