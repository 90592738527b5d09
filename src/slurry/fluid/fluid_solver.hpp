#pragma once
// The volume-averaged fluid solver: Eqs. (1) and (2) with the closures of Eqs. (13), (24),
// (37)-(42) on a staggered grid, periodic in x, y, walls at z = 0 (fixed) and z = Lz (moving).
//
// Momentum (Eq. (2) with Eq. (13) substituted; the lubrication presence stress cancels):
//   d(eps rho u)/dt + div(eps rho u u) = -eps grad p + eps div tau + eps rho g + f_b - n beta (u - u_p)
// Continuity (Eq. (1)):  d eps/dt + div(eps u) = 0.
// See docs/physics_fluid.md for the derivation, the discretisation and the equation map.
//
// One step (fluid_solver.cpp): implicit viscous/drag predictor per component with the old
// pressure, then a projection with the face coefficient eps / (rho/dt + n beta/eps) that makes
// the new velocity satisfy the discrete Eq. (1) to the pressure solver's tolerance.
//
// Distributed runs (docs/mpi.md, stage 2): given a communicator of several ranks, the solver
// cuts the grid into bricks, one per rank, like the particles' domain decomposition
// (FluidParams::bricks; rank r = bx + px (by + py bz) holds the cells [b n/p, (b+1) n/p) along
// each axis) or into z-slabs (fluid.partition), and step() works on its own brick only: every
// stencil after a halo exchange with the neighbouring bricks (boundary_conditions.hpp), the two
// linear solves' dot products and norms reduced over the ranks. The readers (grid(), fields(),
// velocity_at, cell_velocity, z_profile) see the whole grid: after each step the bricks'
// velocity and pressure are assembled on every rank (the phase fields come whole from the
// coupling already), so that the coupling, the outputs and the particles' points read any cell.
// With more ranks than cells along an axis that would be cut the grid falls back to z-slabs,
// then to the whole grid on every rank (stage 1).
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "slurry/core/comm.hpp"
#include "slurry/core/vec3.hpp"
#include "slurry/fluid/conjugate_gradient.hpp"
#include "slurry/fluid/fluid_fields.hpp"
#include "slurry/fluid/fluid_grid.hpp"
#include "slurry/fluid/fluid_params.hpp"
#include "slurry/fluid/pressure_solver.hpp"

namespace slurry {

struct FluidStepStats {
  std::array<KrylovStats, 3> momentum;  // predictor solve per component
  KrylovStats pressure;
  double mass_residual = 0;        // max over cells |d eps/dt + div(eps u)| (1/s) after the step
  double volume_change_rate = 0;   // mean d eps/dt over the domain (1/s): must be ~0 (Eq. 1, walls)
};

// Averages over x and y at the cell-centre heights.
struct FluidZProfile {
  std::vector<double> z, u_x, u_y, void_fraction;
};

class FluidSolver {
 public:
  // Validates the parameters (InputError). The pressure solver defaults to SpectralPcgPressureSolver
  // (spectral_pressure_solver.hpp).
  // On a communicator of several ranks (collective over them) the grid is cut into bricks.
  explicit FluidSolver(const FluidParams& params, std::unique_ptr<PressureSolver> pressure_solver = nullptr,
                       const Comm& comm = Comm::self());

  // The whole grid and fields (on a brick: the copy assembled after the last step).
  const FluidGrid& grid() const { return whole_grid_; }
  const FluidParams& params() const { return params_; }
  const FluidFields& fields() const { return grid_.partitioned() ? whole_ : f_; }
  // This rank's part: a brick of grid() when partitioned, else grid() itself.
  bool partitioned() const { return grid_.partitioned(); }
  const FluidGrid& local_grid() const { return grid_; }
  // "7 x 7 x 33 cells, whole on every rank" or "... in 2 x 1 x 1 x-slabs" (the run's log).
  std::string describe_partition() const;

  // A distributed checkpoint in the one-rank layout. gather_whole (collective) returns on rank 0
  // an unpartitioned solver holding the whole state, every array as one rank would hold it
  // (null on the other ranks); adopt_whole takes this rank's brick of such a state (no
  // communication). Throws InputError if the arrays do not fit the grid.
  std::unique_ptr<FluidSolver> gather_whole() const;
  void adopt_whole(const FluidSolver& whole);

  // Phase fields at the new time level, one value per owned cell in packed order
  // (FluidGrid::packed_index: i fastest, then j, then k): fluid volume fraction eps in (0, 1],
  // drag coefficient per unit volume n beta >= 0 (kg m^-3 s^-1), solid velocity <u>_p.
  // The first call also defines the old level (no d eps/dt from the initial state).
  // Throws InputError for sizes or values out of range.
  void set_phase_fields(std::span<const double> void_fraction, std::span<const double> drag_coefficient,
                        std::span<const Vec3> solid_velocity);
  void set_uniform_phase(double void_fraction, double drag_coefficient, Vec3 solid_velocity);
  // Additional force density per owned cell (N/m^3), e.g. an imposed pressure gradient.
  void set_body_force(std::span<const Vec3> force_density);
  void set_top_wall_velocity(Vec3 velocity);
  // Fluid velocity u = U_wall z / Lz (ideal simple shear) as the initial state.
  void initialise_simple_shear();
  // Initial state from a function of position: component d is sampled on its d-face centres
  // (w on the wall faces stays 0).
  void set_velocity_field(const std::function<Vec3(const Vec3&)>& velocity);

  // Advances by dt (s). Throws InputError for dt <= 0, RuntimeFailure if a linear solve does
  // not converge or the state stops being finite.
  void step(double dt);

  // Fluid velocity at a point, trilinear in each staggered component (periodic in x, y; wall
  // velocities on the walls; z is clamped to [0, Lz]).
  Vec3 velocity_at(const Vec3& x) const;
  // Cell-centred fluid velocity of owned cell (i, j, k) (average of its two faces).
  Vec3 cell_velocity(int i, int j, int k) const;
  // max |d eps/dt + div(eps u)| over the cells after the last step (1/s).
  double mass_residual() const { return stats_.mass_residual; }
  const FluidStepStats& last_step() const { return stats_; }
  FluidZProfile z_profile() const;
  // tau_xz (d = 0) or tau_yz (d = 1) of <S>*_e on a wall, averaged over it (Pa), for the state
  // after the last step.
  double wall_shear_stress(int d, bool top) const;
  double time() const { return time_; }
  long steps() const { return steps_; }
  // Largest dt for which the explicit parts (convection, deferred viscous correction) are
  // stable by the usual estimates (advective CFL 0.5, diffusive number 0.25 with mu_max).
  // The implicit parts (viscous Laplacian, drag) have no limit.
  double max_stable_time_step() const;

 private:
  void update_phase_coefficients(double dt);
  void update_mixture_velocity();
  void predict_component(int d, double dt);  // Eq. (2) for u*_d (step's stage 1)
  void assemble();  // a brick: the whole velocity and pressure into whole_ on every rank
  std::vector<std::vector<double>*> storage_arrays();  // every grid-sized array, in one order

  FluidParams params_;
  FluidGrid whole_grid_;
  std::array<int, 3> parts_{1, 1, 1};  // the bricks along x, y, z (1, 1, 1: whole); set by grid_'s initialiser
  FluidGrid grid_;   // this rank's brick, or the whole grid
  FluidFields f_;    // on grid_
  FluidFields whole_;  // on whole_grid_, only when partitioned
  std::unique_ptr<PressureSolver> pressure_solver_;
  bool phase_set_ = false;
  double time_ = 0;
  long steps_ = 0;
  FluidStepStats stats_;

  // Work arrays (allocated once: no allocation in step()).
  std::vector<double> eta_extra_, mu_eff_;            // cells: eta_BG - eta_e, eta_BG - phi eta_e
  FaceVector eps_face_, eps_face_old_, drag_face_, solid_face_, force_face_;
  FaceVector a_, mixture_, mass_flux_, predicted_, rhs_, explicit_, scratch_, inv_diag_, coeff_;
  std::array<FaceVector, 3> face_mu_;  // per velocity component: momentum_face_viscosities (viscous_stress.hpp)
  std::vector<double> divergence_, dp_;
  std::array<KrylovWork, 3> work_;  // the momentum CG's, one per component (storage_arrays lists the first)
  std::vector<double> assemble_buf_;  // assemble()'s whole-grid reduction buffer
  friend struct CheckpointAccess;  // sim/simulation_checkpoint.cpp: save/restore the whole state
};

inline Vec3 FluidSolver::velocity_at(const Vec3& x) const {
  const FluidGrid& g = grid();
  const FluidFields& fields = this->fields();
  double pos[3] = {x.x, x.y, x.z};
  for (int e = 0; e < 2; ++e)  // periodic (a coordinate well inside [0, L) has floor(x / L) = 0)
    if (!(pos[e] >= 0.0 && pos[e] < (1.0 - 1e-10) * g.length(e))) pos[e] -= g.length(e) * std::floor(pos[e] / g.length(e));
  pos[2] = std::clamp(pos[2], 0.0, g.length(2));
  // Component d lives at x_d = i h_d (faces) and at cell centres in the other two directions:
  // per axis, the lower node and weight on both lattices, once for the three components.
  // Stay inside the halo: along d the faces run 0..n (n is the periodic image, or the top wall
  // for w); across, the cell centres run -1..n (halo: periodic image or wall ghost).
  int node[2][3];      // [0]: face lattice, [1]: centre lattice
  double weight[2][3];
  for (int e = 0; e < 3; ++e) {
    const double q = pos[e] / g.h(e);
    for (int lattice = 0; lattice < 2; ++lattice) {
      const double t = q - (lattice ? 0.5 : 0.0);
      int i = static_cast<int>(t);  // floor(t), without the libm-style sequence
      if (t < i) --i;
      double f = t - i;
      const int hi = g.n(e) - 1, lo = lattice ? -1 : 0;
      if (i > hi) { i = hi; f = 1.0; }
      if (i < lo) { i = lo; f = 0.0; }
      node[lattice][e] = i;
      weight[lattice][e] = f;
    }
  }
  const std::size_t sy = g.stride(1), sz = g.stride(2);
  double out[3];
  for (int d = 0; d < 3; ++d) {
    const int lx = d == 0 ? 0 : 1, ly = d == 1 ? 0 : 1, lz = d == 2 ? 0 : 1;
    const std::size_t base = g.index(node[lx][0], node[ly][1], node[lz][2]);
    const double wx[2] = {1.0 - weight[lx][0], weight[lx][0]};
    const double wy[2] = {1.0 - weight[ly][1], weight[ly][1]};
    const double wz[2] = {1.0 - weight[lz][2], weight[lz][2]};
    const double* u = fields.velocity[d].data() + base;
    const std::size_t off[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
    double s = 0.0;
    for (int c = 0; c < 8; ++c) {
      // A zero weight adds +-0 (the halo values are finite): no test needed.
      const double wt = wx[c & 1] * wy[(c >> 1) & 1] * wz[(c >> 2) & 1];
      s += wt * u[off[c]];
    }
    out[d] = s;
  }
  return {out[0], out[1], out[2]};
}

}  // namespace slurry
