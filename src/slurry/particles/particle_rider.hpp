#pragma once
// Per-particle state kept outside the ParticleSet that travels with a particle between ranks.
#include <cstdint>
#include <span>
#include <vector>

namespace slurry {

// Per-particle state kept outside the ParticleSet (keyed by id) that must travel with a
// particle to its new rank: the fluid coupling's interval sums, for one.
class ParticleRider {
 public:
  ParticleRider() = default;
  ParticleRider(const ParticleRider&) = default;
  ParticleRider(ParticleRider&&) = default;
  ParticleRider& operator=(const ParticleRider&) = default;
  ParticleRider& operator=(ParticleRider&&) = default;
  virtual ~ParticleRider() = default;
  // Appends the rows of the particles `ids` (self-delimiting) to `out` and forgets them.
  virtual void pack_and_drop(std::span<const std::int64_t> ids, std::vector<double>& out) = 0;
  // Takes rows written by pack_and_drop on another rank.
  virtual void unpack(std::span<const double> rows) = 0;
};

}  // namespace slurry
