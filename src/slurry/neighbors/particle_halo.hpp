#pragma once
// The particles of one rank's brick and their ghost halo in a distributed run (docs/mpi.md):
//  - migrate (at each neighbour rebuild): a particle whose centre left the brick goes to the
//    rank owning its new position, with its contact histories (every touching pair it is in)
//    and the per-particle state held outside the ParticleSet (ParticleRider), so that a pair's
//    history is never lost;
//  - make_ghosts (at each rebuild, after the re-sort): every rank sends the partners copies of
//    its particles within the reach (the largest pair distance plus the skin) of their bricks;
//  - update_ghosts (every step, before the forces): positions, velocities and angular
//    velocities of the ghosts from their owners.
// Ghosts keep their owner's coordinates as they are (no image shift): every rank knows the
// whole box, and the pair loop's minimum image finds the right periodic or Lees-Edwards image.
// Pair forces are computed by every rank holding one of the two particles (each keeps the force
// on its own): no forces travel back, and both copies of a cross-border pair's history evolve
// identically (same inputs, same listing orientation by id).
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "slurry/core/comm.hpp"
#include "slurry/domain/decomposition.hpp"
#include "slurry/neighbors/neighbor_list.hpp"
#include "slurry/particles/particle_rider.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

class ParticleHalo {
 public:
  ParticleHalo(const Comm& comm, const Decomposition& decomposition, double reach);

  // p without ghosts, positions wrapped. Emigrants leave p (and `histories`: theirs go with
  // them), immigrants are appended with their histories. Throws RuntimeFailure if a particle
  // landed beyond the partner bricks (it moved farther than the reach since the last rebuild).
  void migrate(ParticleSet& p, std::vector<PairHistory>& histories, ParticleRider* rider);
  void make_ghosts(ParticleSet& p);
  void update_ghosts(ParticleSet& p);

  const Decomposition& decomposition() const { return d_; }
  const std::vector<int>& partners() const { return partners_; }
  std::size_t ghosts_sent() const;
  std::size_t migrated() const { return migrated_; }  // particles sent to other ranks so far


 private:
  const Comm& comm_;
  Decomposition d_;
  double reach_;
  std::size_t migrated_ = 0;
  std::vector<int> partners_;
  std::unordered_map<int, std::size_t> partner_slot_;
  std::vector<std::vector<std::uint32_t>> send_index_;  // owned particles ghosted to each partner
  std::vector<std::size_t> recv_count_;                 // ghosts from each partner, in that order
  std::vector<std::vector<double>> send_, recv_;
};

}  // namespace slurry
