#pragma once
// The spatial domain decomposition of a distributed run (docs/mpi.md): the box cut into
// px x py x pz bricks of equal size, one per rank (rank = bx + px (by + py bz)). A particle
// belongs to the brick holding its (wrapped) centre; a rank also keeps ghost copies of the
// particles of other bricks within the interaction reach plus skin of its own brick.
//
// Pure geometry (no communication), so that it is testable on one rank. Distances follow the
// box's periodicity: x and y always periodic, z periodic with Lees-Edwards images. Across a
// Lees-Edwards face the images slide in x by the time-dependent offset, so a brick seen through
// that face is taken as at x-distance zero (conservative: it only adds ghosts).
#include <array>
#include <string>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/domain/box.hpp"

namespace slurry {

// "x-slabs", "y-slabs", "z-slabs", "bricks" or "one brick" for px x py x pz bricks (the particles'
// decomposition and the fluid grid's cut share the names).
std::string layout_kind(std::array<int, 3> bricks);

class Decomposition {
 public:
  Decomposition() = default;
  Decomposition(std::array<int, 3> bricks, const Box& box);

  // The layout for `ranks` ranks when the case leaves it open: of the factorisations
  // px py pz = ranks, the one with the least interface area between bricks (the ghost volume
  // is about that area times the reach), among those whose bricks are at least `reach` thick
  // where there are any. For the shear cell (Lz several times Lx, Ly) this gives z-slabs.
  static std::array<int, 3> choose(int ranks, const Box& box, double reach);

  std::array<int, 3> bricks() const { return n_; }
  int ranks() const { return n_[0] * n_[1] * n_[2]; }
  std::array<int, 3> brick_of_rank(int rank) const;
  int rank_of_brick(std::array<int, 3> b) const { return b[0] + n_[0] * (b[1] + n_[1] * b[2]); }
  // The rank owning a (wrapped) position; positions on or outside the box's edges go to the
  // nearest brick.
  int owner(const Vec3& x) const;
  // The brick of a rank: [lo, hi) along each axis.
  Vec3 lo(int rank) const;
  Vec3 hi(int rank) const;
  // Squared distance from a wrapped position to a rank's brick, over the periodic images.
  double distance2(const Vec3& x, int rank) const;
  // The ranks (other than `rank`) whose bricks come within `reach` of its brick: the partners
  // that exchange ghosts and migrating particles with it. The relation is symmetric.
  std::vector<int> partners(int rank, double reach) const;
  std::string describe() const;  // "1 x 1 x 2 (z-slabs)"

 private:
  std::array<int, 3> n_{1, 1, 1};
  Box box_;
};

}  // namespace slurry
