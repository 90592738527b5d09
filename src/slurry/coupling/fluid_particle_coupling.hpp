#pragma once
// Two-way coupling of the resolved fluid (fluid/) and the particles (Eqs. 10-14, 18-25):
// void fraction by the divided approach, cell-averaged solid velocity (Eq. 21), the drag
// coefficient per cell (Di Felice, Eqs. 20-23) and its sum n beta (Eq. 24), the drag on each
// particle (Eq. 18), its exact reaction on the fluid (Eq. 19), the buoyancy -V_p div <S>*_e
// (Eq. 14) and, optionally, the Stokes torque (Eq. 25). docs/physics_coupling.md has the
// derivations, the choices and the measured errors.
//
// Use in the DEM step loop (coupling_interval DEM steps per fluid step, DESIGN.md §2):
//   every coupling (before the fluid step):  coupling.to_fluid(particles, fluid); fluid.step(dt_cfd);
//   every DEM step (in the force stage):     coupling.add_to_particles(particles, fluid, stokes_torque);
// add_to_particles must be called exactly once per DEM step: it accumulates the particle drags
// whose interval mean the next to_fluid hands to the fluid, so that the momentum the particles
// receive over an interval is exactly the momentum the fluid gives up (one interval later).
//
// Frozen between couplings (computed by to_fluid from the state at the coupling): the 29-point
// cell shares of each particle, eps, <u>_p and n beta per cell, beta_r per particle, the body
// force handed to the fluid. Frozen between fluid steps (sampled on the first add_to_particles
// after a fluid step, at the positions of the coupling): the fluid velocity at the particle
// centre u_e(x_r), the buoyancy -V_p div S* and the fluid rotation at each particle (the fluid
// itself is frozen over the interval, and a particle moves far less than a cell in it: holding
// u_e(x_r) drops a v.grad(u) dt_cfd term of the same order as the fluid's own time lag;
// docs/physics_coupling.md). Evaluated every DEM step: the particle's own velocity and angular
// velocity in f_d,r = beta_r (u_e(x_r) - u_r) and l_r = 8 pi eta a^3 (omega_e - omega_r) (the
// drag relaxes the particle velocity on the time m/beta, which may be shorter than a coupling
// interval; freezing it would be unstable there).
//
// Particle re-sorting between couplings is allowed: per-particle data follow ParticleSet::id
// (ids must then be unique). Inserting or removing particles requires a to_fluid before the
// next add_to_particles.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "slurry/core/comm.hpp"
#include "slurry/core/vec3.hpp"
#include "slurry/coupling/particle_chunks.hpp"
#include "slurry/coupling/void_fraction.hpp"
#include "slurry/fluid/fluid_grid.hpp"
#include "slurry/fluid/fluid_params.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/particles/particle_rider.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

struct CouplingParams {
  // Cells whose divided-approach solid fraction exceeds 1 - min_void_fraction are handed to the
  // fluid (and the drag closure) with eps = min_void_fraction (CFDEM's alphaMin). The solid
  // volume per cell itself is never clamped; clamped_cells() reports how many cells were.
  double min_void_fraction = 0.1;
  // Relaxation of the void fraction handed to the fluid and the drag closure: each coupling moves
  // it 1/void_fraction_relaxation of the way to the divided approach's value (1 = no filter).
  // A slurry addition, not in the paper: it spreads the V_p/29 jumps of the divided approach over
  // several fluid steps (docs/physics.md, Deviations 14).
  int void_fraction_relaxation = 1;
};

// The momentum handed over at the last to_fluid (N).
struct CouplingExchange {
  Vec3 particle_drag;  // sum over particles of the drag they received (mean over the interval)
  Vec3 fluid_drag;     // what the fluid receives: sum over cells of V_c (f_b - n beta (u_e - u_p))
                       // at the fluid state of the hand-over, the implicit part evaluated on the
                       // faces exactly as the solver does
  // Of particle_drag.z, the part the solver passes straight to the walls: half of the z-drag of
  // the particles' shares in the wall cells (the half-cells below/above the first interior z-face
  // hold no z-momentum unknown). x and y are received in full.
  double to_walls_z = 0;
  std::size_t steps = 0;  // DEM steps in the interval (0: instantaneous drag at the coupling)
};

// Distributed runs (docs/mpi.md, first stage): the fluid grid is whole on every rank; each rank
// bins its own particles, and the per-cell sums (solid volume, solid momentum, n beta, the drag
// handed to the fluid) are summed over the ranks before they are used, so that every rank hands
// the same fields to the same fluid step. Only the owned particles ([0, p.owned())) are coupled;
// their per-particle rows travel with them between ranks (ParticleRider).
class FluidParticleCoupling : public ParticleRider {
 public:
  FluidParticleCoupling(const FluidGrid& grid, const FluidParams& fluid, CouplingParams params = {},
                        const Comm& comm = Comm::world());

  // Void fraction, solid velocity, n beta per cell and the explicit exchange term
  // -> fluid.set_phase_fields(eps, n beta, <u>_p) and fluid.set_body_force(f_b).
  void to_fluid(const ParticleSet& p, FluidSolver& fluid);

  // Adds drag (Eq. 18) and buoyancy (Eq. 14) to p.fx, p.fy, p.fz and, if stokes_torque, the
  // Stokes torque (Eq. 25) to p.tx, p.ty, p.tz. Returns the total drag given to the particles
  // (the part exchanged with the fluid through Eq. 19); last_buoyancy() and last_torque() give
  // the other totals. Not weight: m g is the particles' own body force (Eq. 7).
  // totals = false (the simulation's step): the same forces, bit for bit, without the three
  // totals (returns zero; last_buoyancy() and last_torque() keep their last values).
  Vec3 add_to_particles(ParticleSet& p, const FluidSolver& fluid, bool stokes_torque, bool totals = true);

  // add_to_particles(totals = false) split for a team of threads (Simulation::run_steps): when
  // drag_rows_ready says that the call would only run its per-row loops (the same particles in
  // the same order as the last call, the fluid sampled since its last step), each thread adds
  // the rows [lo, hi) and one thread counts the step. The same bits.
  bool drag_rows_ready(const ParticleSet& p, const FluidSolver& fluid, bool stokes_torque) const;
  void add_drag_rows_range(ParticleSet& p, bool stokes_torque, std::size_t lo, std::size_t hi);
  void count_drag_step() { ++steps_accumulated_; }

  // |sum particle drag + fluid-side drag| of the last to_fluid (N); zero to round-off.
  double exchange_residual() const;
  const CouplingExchange& last_exchange() const { return exchange_; }
  Vec3 last_buoyancy() const { return buoyancy_total_; }
  Vec3 last_torque() const { return torque_total_; }

  // Per cell (packed order), as handed to the fluid at the last to_fluid.
  std::span<const double> solid_volume() const { return solid_volume_; }   // m^3, unclamped
  std::span<const double> void_fraction() const { return eps_; }            // clamped
  std::span<const double> drag_coefficient() const { return n_beta_; }      // n beta, kg m^-3 s^-1
  std::span<const Vec3> solid_velocity() const { return u_p_; }             // Eq. (21)
  std::span<const Vec3> body_force() const { return body_force_; }          // N/m^3
  std::size_t clamped_cells() const { return clamped_; }
  // Per particle (the order of the last call).
  std::span<const double> particle_drag_coefficient() const { return beta_; }  // beta_r, kg/s
  // Sampled on the first add_to_particles after a fluid step (unspecified before it).
  Vec3 particle_buoyancy(std::size_t r) const { return {buoyancy_[0][r], buoyancy_[1][r], buoyancy_[2][r]}; }  // N
  Vec3 particle_fluid_velocity(std::size_t r) const {  // u_e(x_r), m/s
    return {fluid_velocity_[0][r], fluid_velocity_[1][r], fluid_velocity_[2][r]};
  }
  const ParticleCellShares& shares() const { return shares_; }
  const CouplingParams& params() const { return params_; }

  // ParticleRider: the per-particle rows (beta_r, the interval's drag sum, the sampled fluid
  // velocity and buoyancy, the 29-point shares and their slack) of particles changing rank.
  void pack_and_drop(std::span<const std::int64_t> ids, std::vector<double>& out) override;
  void unpack(std::span<const double> rows) override;

 private:
  const Comm* comm_;
  void follow_ids(const ParticleSet& p);
  void sample_fluid(const ParticleSet& p, const FluidSolver& fluid, bool rotation);

  std::vector<double> eps_filtered_;  // the relaxed void fraction (void_fraction_relaxation > 1)
  FluidGrid grid_;
  double rho_, eta_;
  CouplingParams params_;

  ParticleCellShares shares_, shares_previous_;
  std::vector<double> solid_volume_, eps_, n_beta_;
  std::vector<Vec3> u_p_, body_force_, drag_sum_cell_;
  std::size_t clamped_ = 0;

  std::vector<std::int64_t> ids_;
  ParticleArray beta_;
  // One array per component, so that the per-DEM-step loop (add_drag_rows) streams them, two or
  // more particles per SIMD operation: the interval's drag sum, the buoyancy and u_e(x_r) (the
  // last two sampled together, once per fluid step). ParticleArray: each on its own cache line of
  // the page, as the particles' arrays the loop streams with them (core/staggered_allocator.hpp).
  std::array<ParticleArray, 3> drag_sum_, buoyancy_, fluid_velocity_;
  std::vector<Vec3> omega_fluid_;
  long steps_accumulated_ = 0;
  bool ready_ = false, sampled_ = false, rotation_sampled_ = false;
  long sampled_fluid_step_ = -1;
  double sampled_fluid_time_ = -1;

  CouplingExchange exchange_;
  Vec3 buoyancy_total_, torque_total_;
  std::vector<Vec3> div_stress_;  // work array
  std::vector<double> beta_table_;  // work array: beta_c(a) per tabulated radius and cell
  // Shares kept from one coupling to the next while a particle cannot have moved a point across
  // a face (divided_shares_reach, per axis and side): with which radius each row was computed,
  // and the positions that keep it. Not state: a restart without them recomputes every row, to
  // the same values.
  std::vector<ShareBounds> share_bounds_;
  ParticleArray share_radius_;
  ParticleCellShares shares_scratch_;
  std::vector<ParticleChunk> chunks_;  // to_fluid's work: its fixed chunks of rows (particle_chunks.hpp)
  std::vector<char> holds_solid_;      // to_fluid's work: the cells this rank's particles touch
  // to_fluid's work: the radii beta_c(a) is tabulated for (the first kTabulatedRadii met, kept
  // from call to call: a table entry gives the bits of the direct evaluation, so which radii are
  // in it changes no result) and each row's slot in that table (kNoSlot: evaluated directly;
  // kNewSlot, during the pass only: a radius the table does not hold yet, added after the pass).
  static constexpr int kTabulatedRadii = 4;
  static constexpr std::uint8_t kNoSlot = 0xff, kNewSlot = 0xfe;
  std::array<double, kTabulatedRadii> radii_{};
  int n_radii_ = 0;
  std::vector<std::uint8_t> row_slot_;
  // follow_ids' work arrays, kept between calls (it runs after every neighbour build).
  std::vector<std::size_t> follow_from_, follow_row_;
  ParticleArray permute_scratch_;
  std::vector<Vec3> permute_scratch3_;
  std::vector<ShareBounds> bounds_scratch_;
  friend struct CheckpointAccess;  // sim/simulation_checkpoint.cpp: save/restore the whole state
};

}  // namespace slurry
