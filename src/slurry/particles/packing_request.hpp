#pragma once
// The packing a case asks for (box, walls or periodic z, species, phi, seed).
#include "slurry/core/case.hpp"
#include "slurry/particles/packing.hpp"

namespace slurry {

inline PackingRequest packing_request(const Case& c) {
  PackingRequest r;
  r.box = c.domain.size;
  r.walls_z = !c.lees_edwards();
  r.radii = c.particles.radii;
  r.volume_shares = c.particles.volume_shares;
  r.volume_fraction = c.particles.volume_fraction;
  r.seed = c.run.seed;
  return r;
}

}  // namespace slurry
