#pragma once
// The one pass over the pair list: contact, repulsion and lubrication from one geometry
// computation per pair (DESIGN.md §4). The wall pass does the same for each particle against
// the two flat walls.
#include <cstdint>
#include <vector>

#include "slurry/domain/box.hpp"
#include "slurry/interactions/force_buffers.hpp"
#include "slurry/interactions/interaction_model.hpp"
#include "slurry/neighbors/neighbor_list.hpp"
#include "slurry/particles/particle_set.hpp"
#include "slurry/rheology/stress_tally.hpp"

namespace slurry {

// The undisturbed flow that lubrication relative velocities are taken against: simple shear
// u = shear_rate (z - z0) e_x, rotating at omega = (0, shear_rate/2, 0); or, with the resolved
// fluid, the fluid's own velocity and rotation at each particle centre (indexed like the
// particles; both set or both null).
struct AmbientShear {
  double shear_rate = 0;
  bool lubrication_relative_to_flow = false;  // lubrication.frame = "flow"
  const Vec3* flow_velocity = nullptr;        // u_e(x_r), resolved fluid
  const Vec3* flow_rotation = nullptr;        // (1/2) curl u_e at x_r
};

// Sets p.f / p.t to the pair forces and torques (the first force stage of a step: no separate
// zeroing pass). With `tally`, also accumulates the pair virial by contribution and the contact
// count.
void set_pair_forces(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                     const AmbientShear& flow, double dt, ForceBuffers& buffers, PairTally* tally);

struct WallTally {
  Vec3 force_bottom, force_top;  // force of each wall on the particles
  long contacts = 0;
};

// Particle-wall contact (R* = a, m* = m), optional wall repulsion and sphere-wall lubrication.
// The top wall (z = Lz) moves at wall_velocity in x.
// Only the particles in `candidates` are visited: those within reach of a wall plus the skin at
// the last neighbour rebuild (wall_candidates()), which is every particle that can touch a wall
// before the next rebuild.
void add_wall_forces(ParticleSet& p, const InteractionModel& model, const Box& box, double wall_velocity,
                     const AmbientShear& flow, double dt, const std::vector<std::uint32_t>& candidates,
                     WallTally* tally);

// The same passes for a team that runs many steps in one parallel region (Simulation::steps),
// without tallies. Before the region: the list's per-pair reach and the split of its rows for a
// team of `team` threads (thread t owns rows [buffers.row_begin[t], buffers.row_begin[t + 1]);
// one thread: all rows). Then every thread of that team calls set_pair_forces_in_team: it sets
// p.f / p.t of its rows as set_pair_forces does, to the same bits (the same blocks, the same
// sums in the same order), and returns after the pass's one barrier (buffers.barrier) and its
// foreign shares, so its rows are complete and no other thread writes them.
void prepare_team_pair_forces(const ParticleSet& p, NeighborList& list, const InteractionModel& model,
                              const Box& box, ForceBuffers& buffers, int team);
void set_pair_forces_in_team(ParticleSet& p, NeighborList& list, const InteractionModel& model, const Box& box,
                             const AmbientShear& flow, double dt, ForceBuffers& buffers);
// One thread: add_wall_forces for the candidates among the particles [row_lo, row_hi) (the
// candidates are in ascending order), no tally.
void add_wall_forces_rows(ParticleSet& p, const InteractionModel& model, const Box& box, double wall_velocity, double dt,
                          const std::vector<std::uint32_t>& candidates, std::size_t row_lo, std::size_t row_hi);

// The packed pair pass's register width (the steps without stress tallies on lubricated or
// repulsive systems): 8 pairs per register where the CPU has AVX-512 (F and DQ), else 4 where it
// has AVX2, else 2 (SSE2). Chosen once, from the environment variable SLURRY_SIMD = auto
// (default) | avx512 | avx2 | sse2; a value it does not know, or a width the CPU lacks, is an
// InputError. Every width gives the same bits (tests/unit/test_packed_pairs.cpp).
// set_packed_pair_lanes (2, 4 or 8) is for tests and benchmarks; call it outside parallel regions.
int packed_pair_lanes();
void set_packed_pair_lanes(int lanes);
bool packed_pair_lanes_available(int lanes);

// The particles within a wall's interaction reach plus `skin`.
void wall_candidates(const ParticleSet& p, const InteractionModel& model, const Box& box, double skin,
                     std::vector<std::uint32_t>& out);

}  // namespace slurry
