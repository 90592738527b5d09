#pragma once
// The particles as a structure of arrays (DESIGN.md §4): the hot loops stream through
// contiguous x, y, z, ... arrays. Global ids travel with a particle when the set is re-sorted
// (and, later, between MPI ranks) so that contact histories are keyed by id, not by index.
#include <array>
#include <cstdint>
#include <vector>

#include "slurry/core/staggered_allocator.hpp"
#include "slurry/core/vec3.hpp"

namespace slurry {

// One per-particle array of the set (and of the per-particle rows that other modules keep in the
// set's order): a vector whose blocks start on their own cache line of the page, so that the
// loops streaming many of them side by side do not map them all to one L1 set
// (core/staggered_allocator.hpp).
using ParticleArray = StaggeredVector<double>;

struct ParticleSet {
  ParticleArray x, y, z;     // position
  ParticleArray vx, vy, vz;  // velocity
  ParticleArray wx, wy, wz;  // angular velocity
  ParticleArray fx, fy, fz;  // force (this step)
  ParticleArray tx, ty, tz;  // torque (this step)
  ParticleArray radius, inv_mass, inv_inertia;
  // Tangential spring (contact history) of each particle against the bottom and top walls.
  ParticleArray wb_x, wb_y, wb_z, wt_x, wt_y, wt_z;
  StaggeredVector<int> species;
  StaggeredVector<std::int64_t> id;

  // Every per-particle double array (for re-sorting and, later, migration between ranks).
  std::array<ParticleArray*, 24> double_arrays() {
    return {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &inv_mass,
            &inv_inertia, &wb_x, &wb_y, &wb_z, &wt_x, &wt_y, &wt_z};
  }

  // A distributed run (docs/mpi.md) stores its own particles first, [0, owned()), then the ghost
  // copies of other ranks' particles within reach, [owned(), size()): the pair loop sees both,
  // everything else (integration, walls, coupling, tallies, outputs) only the owned ones. On one
  // rank there are no ghosts and owned() == size().
  std::size_t ghosts = 0;

  std::size_t size() const { return x.size(); }
  std::size_t owned() const { return x.size() - ghosts; }
  void drop_ghosts() {
    resize(owned());
    ghosts = 0;
  }

  void resize(std::size_t n) {
    for (auto* v : double_arrays()) v->resize(n, 0.0);
    species.resize(n, 0);
    id.resize(n, 0);
  }

  Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Vec3 angular_velocity(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
  Vec3 force(std::size_t i) const { return {fx[i], fy[i], fz[i]}; }
  Vec3 torque(std::size_t i) const { return {tx[i], ty[i], tz[i]}; }
  void set_position(std::size_t i, const Vec3& p) { x[i] = p.x; y[i] = p.y; z[i] = p.z; }
  void set_velocity(std::size_t i, const Vec3& v) { vx[i] = v.x; vy[i] = v.y; vz[i] = v.z; }
  void set_angular_velocity(std::size_t i, const Vec3& w) { wx[i] = w.x; wy[i] = w.y; wz[i] = w.z; }
};

}  // namespace slurry
