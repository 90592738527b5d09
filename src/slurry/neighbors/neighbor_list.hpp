#pragma once
// Cell list and half pair list with a skin (DESIGN.md §4). A pair (r, s) is listed once, under
// the particle with the lower global id, so a pair's contact history keeps one orientation
// whatever the particles' storage order; histories are carried across rebuilds by id.
#include <cstdint>
#include <limits>
#include <vector>

#include "slurry/domain/box.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

struct NeighborList {
  // CSR layout: partners of particle i are partner[first[i] .. first[i+1]).
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> partner;
  // Tangential spring (incremental history, Eq. 28) of each listed pair, for the listed
  // orientation (the first particle relative to its partner). Zero when not in contact.
  std::vector<double> shear_x, shear_y, shear_z;
  std::vector<std::uint8_t> touching;  // 1 while the pair is in contact (its spring is live)
  // (a_r + a_s + reach_rs)^2 of each listed pair: the squared centre distance from which on the
  // pair has no force. Filled by the pair pass from the interaction model when its size does not
  // match partner (list_pairs and a checkpoint read clear it), so that the pass rejects the pairs
  // out of reach with one load and one compare (no radius, species or constants lookups).
  std::vector<double> reach2;
  // Filled with reach2: each pair's kind 2 s_r + s_s (species of the row, of the partner), and,
  // when every pair of a kind has the same reach2 to the bit (each species one radius: every
  // packing slurry generates), that value per kind, so that the packed pass reads a byte per pair
  // instead of reach2's eight.
  std::vector<std::uint8_t> pair_kind;
  double kind_reach2[4] = {0, 0, 0, 0};
  bool kind_reach2_exact = false;
  // Filled with reach2: 1 for a row (particle) with a pair whose separation needs the x-y minimum
  // image, 0 for the rest (the interior of the box: most rows), whose pairs the pass takes as they
  // are. Exact between builds while positions are not wrapped between them and a pair's
  // separation moves by at most the skin (what the rebuild tests guarantee), if the list's reach
  // plus the skin is under half the box in x and y: a pair that needed no image at the build then
  // cannot come to need one, nor the reverse. Otherwise (wraps_between_builds: the resolved
  // coupling wraps the centres at every coupling; or a box too small) every row is 1.
  std::vector<std::uint8_t> row_image;
  // Filled with reach2: how many rows ahead of the current one the packed pair pass prefetches
  // its partners' lines (0: none, a small system); interactions/pair_forces.cpp, forward_span.
  std::uint32_t row_ahead = 0;
  bool wraps_between_builds = false;
  ParticleArray x0, y0, z0;  // positions at the last build (displacement check)
  double le_offset0 = 0;            // Lees-Edwards offset at the last build
  // Simulation time of the last build (set by the caller; NaN: unknown, e.g. a checkpoint
  // written before it was kept, until the next build), for needs_rebuild_streaming.
  double time0 = std::numeric_limits<double>::quiet_NaN();
  double skin = 0;
  double cutoff = 0;               // centre-distance cut-off used for binning (max over pairs)
  std::uint64_t builds = 0;

  std::size_t pairs() const { return partner.size(); }
};

// Sets list.row_image from the current positions (the pair pass calls it with reach2, once per
// build).
void mark_image_rows(const ParticleSet& p, NeighborList& list, const Box& box);

// The tangential spring of a touching pair, by the pair's ids (lower first), kept across a
// rebuild (and sent with a particle that changes rank).
struct PairHistory {
  std::int64_t lo, hi;
  double sx, sy, sz;
  std::uint64_t key() const { return (static_cast<std::uint64_t>(lo) << 32) | static_cast<std::uint64_t>(hi); }
};

class NeighborBuilder {
 public:
  // max_center_cutoff: largest a_r + a_s + reach_rs (without skin).
  void configure(const Box& box, double max_center_cutoff, double skin);

  // True when a listed-out pair may have come within range: some particle moved more than
  // half the skin (less the Lees-Edwards images' slide) since the last build.
  bool needs_rebuild(const ParticleSet& p, const NeighborList& list, const Box& box) const;
  // The same test from the largest squared displacement since the build (kick_drift's result).
  static bool needs_rebuild(double max_displacement2, const NeighborList& list, const Box& box);
  // The test in the frame streaming with the imposed shear u = gamma-dot (z - z_ref) e_x, from the
  // largest squared displacement relative to it since the build (kick_drift with `streaming`) and
  // the strain gamma-dot (t - t_build). In that frame a pair's separation changes by the two
  // particles' own displacements (at most 2m) plus gamma-dot (t - t_build) times their z-distance,
  // and only pairs closer than the listing distance r_list in z can come into range: a listed-out
  // pair stays out while 2m (1 + strain) + strain r_list <= skin (less, with Lees-Edwards, the
  // images' slide beyond the streaming's, which is round-off). Far from the bottom wall a
  // particle streams many skins between rebuilds; relative to the flow it does not, so a tall box
  // (Table I's is 1 mm) rebuilds several times less often than with the absolute test.
  static bool needs_rebuild_streaming(double max_displacement2, double strain, const NeighborList& list,
                                      const Box& box);

  // Re-sorts the particles by cell (spatial locality; `order` returns the permutation so that
  // per-particle arrays held elsewhere can follow), then rebuilds the pair list. `pair_cut`
  // returns the listing distance of a species pair (a_r + a_s + reach_rs + skin).
  void build(ParticleSet& p, NeighborList& list, const Box& box, const std::vector<double>& pair_cut2_by_species,
             int n_species, std::vector<std::uint32_t>& order);

  // build() in its three stages, for a distributed run, which migrates particles between the
  // first and the second and makes the ghosts between the second and the third:
  //  1. keep the histories of the touching pairs of the current list (histories());
  //  2. re-sort the particles by cell (p without ghosts);
  //  3. list the pairs with at least one owned particle (ghost-ghost pairs are another rank's)
  //     and put the kept histories back.
  void keep_histories(const ParticleSet& p, const NeighborList& list);
  std::vector<PairHistory>& histories() { return kept_; }
  void sort_by_cell(ParticleSet& p, const Box& box, std::vector<std::uint32_t>& order);
  void list_pairs(const ParticleSet& p, NeighborList& list, const Box& box, const std::vector<double>& pair_cut2_by_species,
                  int n_species);

 private:
  void bin(const ParticleSet& p);
  int nc_[3] = {1, 1, 1};
  double cell_size_[3] = {1, 1, 1};
  bool periodic_z_ = false;
  double L_[3] = {1, 1, 1};
  std::vector<std::uint32_t> cell_start_, cell_of_, sorted_, members_;
  std::vector<std::vector<int>> stencil_;  // unique neighbour cells of each cell
  // Scratch for history carry-over (kept between builds: no allocation once warm).
  std::vector<PairHistory> kept_;
  std::vector<std::uint32_t> row_of_id_;  // reattach_by_row's table from id to row
  bool reattach_by_row(const ParticleSet& p, NeighborList& list);
  std::vector<ParticleArray> scratch_;                   // one per thread of sort_by_cell's team (swapped in)
  std::vector<std::vector<std::uint32_t>> block_partners_;  // list_pairs' rows, one block per thread
  std::vector<std::size_t> block_count_;                      // of them, how many entries are the rows
  StaggeredVector<std::int64_t> scratch_id_;
  StaggeredVector<int> scratch_int_;
};

}  // namespace slurry
