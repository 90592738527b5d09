#pragma once
// Simulation: owns the state (particles, neighbour list, flow) and advances it one DEM step at
// a time (DESIGN.md §2): half kick, drift, rebuild if needed, pair forces, wall forces, fluid
// forces, half kick. Stress tallies are taken only on sampling steps.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/core/comm.hpp"
#include "slurry/coupling/prescribed_flow.hpp"
#include "slurry/domain/box.hpp"
#include "slurry/interactions/force_buffers.hpp"
#include "slurry/interactions/interaction_model.hpp"
#include "slurry/interactions/pair_forces.hpp"
#include "slurry/neighbors/neighbor_list.hpp"
#include "slurry/particles/packing.hpp"
#include "slurry/particles/particle_set.hpp"
#include "slurry/rheology/stress_tally.hpp"
#include "slurry/rheology/viscosity_field.hpp"

namespace slurry {

class FluidSolver;
class FluidParticleCoupling;
class ParticleHalo;
class Decomposition;

// One sample of the stress by contribution (Pa) and bookkeeping: the pair and wall tallies are
// averaged over the sampling window (the steps since the window opened, sampling step included).
struct StressSample {
  double time = 0, strain = 0;
  std::array<Tensor3, kPairContributions> sigma{};  // pair virial / V, tension positive
  double fluid_shear_stress = 0;                    // eta_BG gamma-dot (Eqs. 40, 42)
  double wall_top_shear = 0, wall_bottom_shear = 0; // x-force of each wall on the particles / area
  double fluid_wall_top_shear = 0;                  // resolved fluid: its shear stress on the top wall
  double contacts_per_particle = 0;
  double wall_contacts = 0;                         // particles touching a wall (window mean)
  // Period-2 (step-to-step) alternation of the lubrication shear stress in the window (Pa):
  // |sum_k (-1)^k sigma_zx,lub(k)| / steps. Zero for a smooth trajectory; large when the time
  // step is above the stability limit of the lubricated particle network (docs/physics.md).
  double lubrication_alternation = 0;
  int window_steps = 1;                             // DEM steps averaged into this sample
  double kinetic_energy = 0;                        // of the velocity fluctuations, J
  double max_overlap = 0;                           // relative to the smaller radius
  // Pair shear stress sigma_zx per z-bin and contribution (Pa): bin_shear[b * 3 + c].
  std::vector<double> bin_shear;
  // Eq. (61) sums over the repulsive pairs, and the histogram of their gaps over
  // [0, separation_range) (PairTally::kSeparationBins bins): counts and |f^i| weights.
  double hbar_num = 0, hbar_den = 0, separation_range = 0;
  std::vector<double> separation_count, separation_force;

  // Resolved fluid: the viscosity field of Eqs. (46)-(48) on the fluid grid (has_field).
  bool has_field = false;
  ViscosityField field;
  double fluid_wall_bottom_shear = 0;  // resolved fluid: its shear stress on the bottom wall
  std::vector<double> fluid_shear_layers;  // resolved fluid: eta_BG du_x/dz per grid z-layer (Pa)

  double shear(Contribution c) const { return sigma[c](2, 0); }  // x-force across z-planes
};

// Wall time per phase of the step (seconds, summed since the start), for `slurry bench`.
struct StepTimers {
  double pairs = 0, walls = 0, neighbors = 0, integration = 0, fluid = 0, coupling = 0, sampling = 0;
};

class Simulation {
 public:
  // On several ranks (comm), each rank holds the particles of its brick of the domain
  // decomposition plus their ghost halo (docs/mpi.md); every rank is given the whole packing.
  // Tallies (step_sampled) and counts are global on every rank.
  Simulation(const Case& c, const Packing& packing, const Comm& comm = Comm::world());
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // The packing a case asks for: generated from the seed, or read from run.packing.
  static Packing make_packing(const Case& c);

  void step();                  // one DEM step
  // k DEM steps, as k calls of step() (the same trajectory to the bit), in one parallel region
  // (with the resolved fluid, the steps between couplings; on several ranks the master thread
  // does the MPI): a parallel region per pass cost more than the work of a small system's step
  // (docs/performance.md, "Issue 7, fifth pass").
  void run_steps(long k);
  // Sampling window: the stress of a sample is the mean over `sample_window()` consecutive DEM
  // steps, not one step, so that it does not alias with motions periodic in the step: the fluid
  // coupling interval, and the step-to-step alternation of an over-stiff lubricated network
  // (docs/physics.md, Deviations 17). step_tallied() is a DEM step inside an open window;
  // step_sampled() is the window's last step and returns the window's mean.
  void step_tallied();
  StressSample step_sampled();
  int sample_window() const;    // the coupling interval rounded up to an even number (>= 2)
  bool sampling_window_open() const { return window_steps_ > 0; }  // no checkpoint while open

  const Case& config() const { return case_; }
  // This rank's particles ([0, owned())) and its ghosts; on one rank, all of them.
  const ParticleSet& particles() const { return p_; }
  ParticleSet& particles() { return p_; }
  const InteractionModel& model() const { return model_; }
  const Box& box() const { return box_; }
  double time() const { return time_; }
  double strain() const { return time_ * shear_rate_; }
  double time_step() const { return dt_; }
  double shear_rate() const { return shear_rate_; }
  std::int64_t steps() const { return steps_; }
  std::uint64_t neighbor_builds() const { return list_.builds; }
  // Fluid x-velocity at height z: the imposed flow, or the resolved fluid's x-y average.
  double fluid_velocity_x(double z) const;
  bool resolved() const { return resolved_; }
  const FluidSolver* fluid() const { return fluid_.get(); }
  const FluidParticleCoupling* coupling() const { return coupling_.get(); }
  // Resolved fluid: the x-y averaged shear stress of <S>*_e, eta_BG(phi) du_x/dz, per z-layer
  // of the grid (Pa), and its mean over the layers.
  std::vector<double> fluid_shear_stress_profile() const;
  double bg_relative_viscosity() const;  // eta_BG / eta_e at the box's phi, Eq. (42)
  const StepTimers& timers() const { return timers_; }
  // Resolved fluid: the largest |sum of particle drags + fluid-side drag| (N) of any coupling so
  // far (Eq. 19: zero to round-off). Not checkpointed: it restarts at 0 with the segment.
  double max_exchange_residual() const { return max_exchange_residual_; }
  int profile_bins() const { return profile_bins_; }
  // Number of contacts (h < delta_rs, walls included) of each particle, for output.
  std::vector<int> contact_counts() const;
  void reset_timers() { timers_ = {}; }
  std::size_t pair_list_size() const { return list_.pairs(); }
  // Particles on all ranks together.
  std::size_t global_particles() const { return n_global_; }
  const Comm& comm() const { return *comm_; }
  // Distributed runs: the decomposition and the halo (null on one rank).
  const ParticleHalo* halo() const { return halo_.get(); }

  // Recomputes the forces at the current state without advancing the tangential springs
  // (for the first step, and for probing a state in tests).
  void compute_forces(PairTally* pair_tally, WallTally* wall_tally) { evaluate_forces(pair_tally, wall_tally, 0.0); }

 private:
  // history_dt: the time over which the contact springs integrate the tangential slip (dt in
  // the step; 0 for a probe, so that evaluating a state twice does not change it).
  void evaluate_forces(PairTally* pair_tally, WallTally* wall_tally, double history_dt);
  void advance(PairTally* pair_tally, WallTally* wall_tally);
  // advance() in two halves: the first half kick and the drift (true: the list must be rebuilt),
  // then the rest of the step.
  bool drift();
  void after_drift(bool rebuild, PairTally* pair_tally, WallTally* wall_tally);
  std::array<double, 2> streaming_since_build(double time, double& strain_since_build) const;
  bool needs_rebuild(const double moved2[2], double strain_since_build, const Box& box) const;
  // run_steps' team: up to k whole steps in one parallel region; returns those completed. Stops
  // early (stopped = true) after the drift of a step whose list must be rebuilt (rebuild = true)
  // or that couples to the resolved fluid: after_drift finishes that step outside the region.
  bool team_steps_apply() const;
  int team_size() const;
  long team_steps(long k, bool& stopped, bool& rebuild);
  bool team_refused_ = false;  // a region got fewer threads than asked: plain steps from then on
  void rebuild_neighbors();
  void sample_lubrication_flow();  // u_e and (1/2) curl u_e at each particle (frame "flow", resolved)
  // Several ranks: the sampled sums (a window's tallies, kinetic energy, the lubrication
  // alternation) over all ranks, in one reduction.
  void reduce_tallies(PairTally& pair_tally, WallTally& wall_tally, double& kinetic_energy, double& alternating) const;

  Case case_;
  const Comm* comm_;
  std::unique_ptr<ParticleHalo> halo_;
  std::size_t n_global_ = 0;
  InteractionModel model_;
  Box box_;
  ParticleSet p_;
  NeighborBuilder builder_;
  NeighborList list_;
  ForceBuffers buffers_;
  PrescribedShearFlow flow_;
  std::vector<double> beta_;
  std::vector<double> pair_cut2_;
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> wall_candidates_;
  double dt_ = 0, shear_rate_ = 0, wall_velocity_ = 0;
  double time_ = 0;
  bool streaming_rebuilds_ = false;  // neighbour rebuilds judged relative to the imposed shear
  double streaming_z_ref_ = 0;       // the height where the imposed flow is at rest
  std::int64_t steps_ = 0;
  int coupling_interval_ = 1;
  bool has_fluid_ = true;
  bool resolved_ = false;
  std::unique_ptr<FluidSolver> fluid_;
  std::unique_ptr<FluidParticleCoupling> coupling_;
  int profile_bins_ = 1;
  StepTimers timers_;
  double max_exchange_residual_ = 0;
  // The open sampling window: summed tallies, the alternating sum of the lubrication shear
  // stress, the steps in it. Empty between windows (checkpoints are written only then).
  PairTally window_pairs_;
  PairTally step_pairs_;  // one step's tally, shaped once per window and cleared each step
  WallTally window_walls_;
  double window_alternating_ = 0;
  int window_steps_ = 0;
  PairTally fresh_pair_tally() const;
  std::vector<Vec3> flow_u_, flow_w_;  // work arrays of sample_lubrication_flow (recomputed each step)
  friend struct CheckpointAccess;  // sim/simulation_checkpoint.cpp: save/restore the whole state
};

}  // namespace slurry
