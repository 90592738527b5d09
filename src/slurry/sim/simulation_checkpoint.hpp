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
#include "slurry/io/checkpoint.hpp"
#include "slurry/particles/packing.hpp"
#include "slurry/rheology/profiles.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry {

// Writes the group /simulation.
void save_simulation(CheckpointWriter& w, const Simulation& sim);

// The particles of a checkpoint as a packing, to construct the Simulation that
// restore_simulation then overwrites (cheaper than generating the packing again).
Packing checkpoint_packing(const CheckpointReader& r);

// Overwrites the state of `sim` (constructed from the same case) with the checkpoint's.
// Throws InputError when the checkpoint does not fit (array sizes, fluid model).
void restore_simulation(CheckpointReader& r, Simulation& sim);

// The sums of a SolidProfile, in the current group (for the run's accumulators).
void checkpoint_io(CheckpointWriter& w, SolidProfile& profile);
void checkpoint_io(CheckpointReader& r, SolidProfile& profile);

}  // namespace slurry
