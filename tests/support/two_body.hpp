#pragma once
// Test support: a Simulation holding a few particles placed by hand (no packing), with no
// fluid unless the case asks for one.
#include <vector>

#include "slurry/core/case.hpp"
#include "slurry/sim/simulation.hpp"

namespace slurry::test {

inline Case dry_case(double dt = 1e-10) {
  Case c;
  c.fluid.model = "none";
  c.domain.size = {60e-6, 60e-6, 60e-6};
  c.domain.wall_velocity = 0.0;
  c.domain.shear_rate = 1.0;  // only sets the strain clock; the walls then move at 60 um/s
  c.particles.radii = {5e-6, 7e-6};
  c.particles.time_step = dt;
  c.fluid.time_step = dt;
  c.particles.volume_fraction = 0.01;
  return c;
}

struct Body {
  Vec3 x, v, w{};
  int species = 0;
};

inline Simulation make_sim(const Case& c, const std::vector<Body>& bodies) {
  Packing pk;
  for (const auto& b : bodies) {
    pk.position.push_back(b.x);
    pk.radius.push_back(c.particles.radii[b.species]);
    pk.species.push_back(b.species);
  }
  Simulation sim(c, pk);
  auto& p = sim.particles();
  // The set is sorted by cell at construction: body b is the particle with id b.
  for (std::size_t b = 0; b < bodies.size(); ++b)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] == static_cast<std::int64_t>(b)) {
        p.set_velocity(i, bodies[b].v);
        p.set_angular_velocity(i, bodies[b].w);
      }
  sim.compute_forces(nullptr, nullptr);
  return sim;
}

// Index of the particle with global id `id` (the set is re-sorted at neighbour rebuilds).
inline std::size_t index_of(const Simulation& sim, std::int64_t id) {
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  return p.size();
}

}  // namespace slurry::test
