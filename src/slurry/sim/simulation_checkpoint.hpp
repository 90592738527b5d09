#pragma once
// The whole state of a Simulation in a checkpoint (docs/checkpoint.md), saved and restored
// exactly, so that a restarted run continues the same trajectory bit for bit (same thread
// count): the particles in their current (cell-sorted) order, the neighbour list with its
// contact histories and reference positions, the Lees-Edwards offset, the frozen drag
// coefficients, and for fluid.model = "resolved" every array of the fluid solver and of the
// fluid-particle coupling (work arrays included: cheap, and then nothing persistent is missed).
//
// Adding a member to Simulation, FluidSolver, FluidParticleCoupling, NeighborList or
// ParticleSet that lives from one step to the next? Add it to simulation_checkpoint.cpp too;
// tests/unit/test_checkpoint.cpp checks bit-identity of restarted runs.
#include <memory>

#include "slurry/io/checkpoint.hpp"
#include "slurry/particles/packing.hpp"
#include "slurry/rheology/profiles.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {

// A distributed run's state in the one-rank layout, on rank 0 (docs/mpi.md): every rank's
// particles sorted by id, their touching pair histories as the pair list (only those pairs: a
// restart rebuilds the list before any force), their coupling rows. Opaque outside
// simulation_checkpoint.cpp.
struct GatheredSimulation;
struct GatheredSimulationDeleter {
  void operator()(GatheredSimulation* g) const;
};
using GatheredSimulationPtr = std::unique_ptr<GatheredSimulation, GatheredSimulationDeleter>;
// Collective over the ranks of sim.comm(); null on the ranks other than 0.
GatheredSimulationPtr gather_simulation(const Simulation& sim);

// Writes the group /simulation: the simulation as it is, or (a distributed run, on rank 0)
// with the gathered particles, histories and coupling rows in place of rank 0's own.
void save_simulation(CheckpointWriter& w, const Simulation& sim, const GatheredSimulation* whole = nullptr);

// The particles of a checkpoint as a packing, to construct the Simulation that
// restore_simulation then overwrites (cheaper than generating the packing again).
Packing checkpoint_packing(const CheckpointReader& r);

// Overwrites the state of `sim` (constructed from the same case) with the checkpoint's.
// Throws InputError when the checkpoint does not fit (array sizes, fluid model). A checkpoint
// written by several ranks (root attribute `ranks`), or one restored on several ranks, is
// then distributed by position like a new run, and the pair list rebuilt with its histories.
void restore_simulation(CheckpointReader& r, Simulation& sim);

// A distributed run's profile sums are per rank and reduced at the end: after a restart every
// rank but 0 starts its sums from zero (rank 0 keeps the checkpoint's).
void keep_profile_sums_on_root(SolidProfile& profile, bool root);

// The sums of a SolidProfile, in the current group (for the run's accumulators).
void checkpoint_io(CheckpointWriter& w, SolidProfile& profile);
void checkpoint_io(CheckpointReader& r, SolidProfile& profile);

}  // namespace slurry
