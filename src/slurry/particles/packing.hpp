#pragma once
// Initial packing generator: a random, overlap-free arrangement of one or two sphere species
// filling the box at a requested volume fraction phi (the paper's initial condition).
//
// Method ("grow and relax", see packing.cpp): random centres with the radii scaled down, then
// the radius scale is raised towards 1 in small steps; after each step the overlaps are
// relaxed by minimising the harmonic overlap energy (pairwise and particle-wall) with FIRE on
// a Verlet list. At full size the relaxation runs until the largest overlap is below the bound;
// if the packing jams first, it is "tapped" (shrunk, stirred by hard-sphere Monte Carlo, grown
// again) a few times, which carries it some 0.01 past the plain protocol's jamming point.
// All randomness comes from one std::mt19937_64 seeded with `seed`; every parallel loop writes
// per particle and every sum is taken over fixed blocks, so the output is bit-identical for a
// given seed whatever the number of OpenMP threads.
#include <cstdint>
#include <vector>

#include "slurry/core/vec3.hpp"

namespace slurry {

struct PackingRequest {
  Vec3 box;                          // Lx, Ly, Lz
  bool walls_z = true;               // true: flat walls at z=0 and z=Lz (particles inside: a <= z <= Lz - a); false: periodic in z too
  std::vector<double> radii;         // per species (1 or 2)
  std::vector<double> volume_shares; // per species, sum 1
  double volume_fraction;            // phi = total particle volume / (Lx Ly Lz)
  std::uint64_t seed = 1;
  double max_overlap = 1e-4;         // allowed overlap, relative to the smallest radius
};

struct Packing {
  std::vector<Vec3> position;   // in [0,Lx) x [0,Ly) x [0,Lz) (z within walls as above)
  std::vector<double> radius;
  std::vector<int> species;     // index into radii
  double achieved_volume_fraction;
  double max_overlap;           // largest overlap found, relative to the smallest radius
};

// Species counts: N_i = round(phi V share_i / (4/3 pi a_i^3)).
std::vector<std::size_t> species_counts(const PackingRequest&);

// Throws InputError("particles.volume_fraction", ...) if it cannot reach phi within the bound
// (random packings of a 1:1.4 mixture jam near 0.65; walls lower that), InputError on the
// other keys ("particles.radii", "particles.volume_shares", "domain.size",
// "packing.max_overlap") for requests that make no sense.
Packing generate_packing(const PackingRequest&);

}  // namespace slurry
