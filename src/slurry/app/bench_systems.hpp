#pragma once
// The standard benchmark systems of `slurry bench` (issue 7, docs/performance.md): each is a
// Case plus a step schedule. They mirror the cross-code twins in bench/compare/ (LIGGGHTS and
// LAMMPS input scripts), so the particle set, contact model, time step and neighbour settings
// are the same in every code.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/particles/packing.hpp"

namespace slurry::bench {

// The 4,000-particle reference cell: 2932 + 1068 bidisperse 5/7 um spheres (equal volumes) at
// phi = 0.55 in a cube of side 177.4 um. Other counts scale the cube at fixed phi.
inline constexpr std::size_t kReferenceParticles = 4000;

struct Schedule {
  std::int64_t pre_steps = 0;  // pre-shear, not timed
  std::int64_t steps = 0;      // timed
};

struct BenchSystem {
  std::string name;
  std::string description;
  bool available = true;
  std::string unavailable_reason;  // printed as "not available yet: ..."
  Case c;
  Schedule full, quick;
  // Start every particle on the affine shear profile u_x = gamma-dot z (dry granular: there is
  // no fluid to set it, and a packing at rest between walls it does not touch would never move).
  bool affine_start = false;
  // Run only when named (`slurry bench NAME`), not in the default set: its packing alone takes
  // longer than the rest of --quick.
  bool only_when_named = false;
};

// Side of the cube that holds n bidisperse Table I particles (equal volumes) at phi = 0.55.
double cube_side_for(std::size_t n_particles);

// (a) dry granular shear between walls: Hooke contact with history, mu = 1, no tangential
// damping, dt = 1e-8 s, top wall moving at 500 1/s x L, no fluid.
Case granular_case(std::size_t n_particles = kReferenceParticles);
// (b) the same particles in a Lees-Edwards box with contact, friction and lubrication cut at
// an inner gap of 0.01 and an outer gap of 0.25 of the pair's radii sum (LAMMPS lubricate/poly
// twin), prescribed simple-shear drag.
Case suspension_le_case(std::size_t n_particles = kReferenceParticles);
// (b') the same Lees-Edwards box with lubrication off and Stokes drag 6 pi eta a relative to the
// prescribed shear (fluid.drag = "stokes"): the twin of LAMMPS' gran/hooke/history with
// fix langevin at zero temperature and a temp/deform bias.
Case suspension_le_stokes_case(std::size_t n_particles = kReferenceParticles);
// (c) the paper's full pair model between walls (contact, friction, lubrication, repulsion at
// a Debye length of debye_over_a times sqrt(a1 a2), gamma-dot/gamma-dot* = 1), prescribed flow.
Case suspension_case(double debye_over_a, std::size_t n_particles = kReferenceParticles);

// Every standard system in the order `slurry bench` runs them (a, b, b', c x 2, d).
std::vector<BenchSystem> standard_systems(std::size_t n_particles = kReferenceParticles);

// Writes a packing as a LAMMPS/LIGGGHTS data file (atom_style sphere/granular: id type diameter
// density x y z, SI units) for the cross-code twins, and beside it an `include` file of LAMMPS
// variables (box, shear rate, per-pair stiffness and damping, lubrication cut-offs) that the
// templates in bench/compare/ read. Radii are the true radii plus the asperity half-width (so
// that contact starts at the asperity gap, as in slurry), densities keep slurry's masses.
// Lees-Edwards packings are shifted to a box centred on 0, and their velocities are slurry's
// initial ones plus gamma-dot Lz/2 in x: LAMMPS' streaming velocity is gamma-dot (z - zlo), zero
// at the lower face, slurry's gamma-dot (z - Lz/2) (a uniform shift, an exact symmetry of the
// sheared periodic box). The dry system starts on the affine profile.
void write_lammps_data(const Case& c, const Packing& packing, const std::filesystem::path& data_file);

}  // namespace slurry::bench
