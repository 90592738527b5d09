#pragma once
// Overlap relaxation for the packing generator (internal to packing.cpp and its tests).
//
// OverlapRelaxer holds spheres whose radii are a common scale s times their full radii and
// removes their overlaps by minimising the harmonic overlap energy
//   E = 1/2 sum_pairs max(0, r_i + r_j - d_ij)^2 + 1/2 sum_i max(0, r_i - z_i)^2 + (top wall)
// with FIRE (Bitzek et al., PRL 97, 170201, 2006; the 2.0 variant of Guenole et al., Comput.
// Mater. Sci. 175, 109584, 2020), unit masses. Forces are accumulated per particle over a full
// Verlet list (Jacobi style: every particle reads the old positions, writes only its own
// force), and every sum is taken over fixed blocks of particles in a fixed order, so results do
// not depend on the number of OpenMP threads. No allocation happens per iteration.
//
// Storage order: the particles are kept sorted by cell (re-sorted at every neighbour build), so
// that the neighbour loops read nearby memory; without it every listed neighbour was a cache miss
// once the arrays outgrew the caches, and the cost per particle grew with N (8x from 4e3 to 4e4
// particles). Everything whose result depends on order still follows the caller's particle order
// ("ids"): the neighbours of a particle are listed cell by cell (the same stencil order) and within
// a cell in ascending id, and the sums run over blocks of ids. So the result is bit-identical to
// that of the unsorted relaxation, for any N.
//
// Units are whatever the caller uses (packing.cpp uses the smallest radius as unit length).
#include <cstddef>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/particles/packing.hpp"
#include "slurry/particles/packing_geometry.hpp"

namespace slurry::packing_detail {

// How the radii grow (volume fractions refer to the requested mixture at scale s: phi s^3).
struct GrowthSchedule {
  double phi_start = 0.40;         // random centres are placed at this volume fraction (or phi)
  double phi_step = 0.01;          // increase per growth stage
  double stage_tolerance = 0.02;   // each stage relaxes until max overlap < this (unit: a_min)
  std::size_t stage_iterations = 200;   // ... or this many FIRE iterations
  std::size_t final_iterations = 5000;  // cap at full size before a tap (below)
  std::size_t stall_window = 1000;  // full size: give up if the energy fell by less than
  double stall_drop = 0.02;         // this fraction over the last stall_window iterations
  // Jammed at full size: "tap" (as one compacts a granular packing): shrink by tap_depth in
  // volume fraction, run tap_sweeps of hard-sphere Monte Carlo (radii a further liquid_shrink
  // smaller), grow again. Each tap is a new try from a liquid-like state; successive taps
  // compact the packing, so the density reached rises with the number of taps.
  std::size_t max_taps = 12;
  double tap_depth = 0.05;
  std::size_t tap_sweeps = 1000;
  double liquid_shrink = 0.01;
  // Give up when jammed this far (estimated, in phi) above the jamming point, where taps
  // cannot help, or when this many taps in a row did not lower the energy.
  double hopeless_excess = 0.025;
  std::size_t taps_without_progress = 3;
  bool verbose = false;             // progress of each stage on stderr (for tuning)
};

Packing generate_packing_with(const PackingRequest& request, const GrowthSchedule& schedule);

// Below this many particles the loops run serially: thread start-up and barriers would cost
// more than the work (and much more on a loaded machine).
inline constexpr std::size_t kParallelMin = 4096;

struct RelaxResult {
  double max_overlap = 0;   // largest overlap (pair or wall) at the last force evaluation
  double energy = 0;        // overlap energy there
  std::size_t iterations = 0;
  bool converged = false;   // max_overlap < tolerance
  bool stalled = false;     // energy stopped falling (jammed at this scale)
};

class OverlapRelaxer {
 public:
  // `skin`: Verlet-list skin; it must satisfy 2 (2 max radius + skin) < each periodic length.
  OverlapRelaxer(RelaxBox box, std::vector<Vec3> position, std::vector<double> full_radius,
                 double skin);

  void set_scale(double s);
  double scale() const { return scale_; }

  // FIRE until the largest overlap is below `tolerance`, `max_iterations` are spent, or (if
  // stall_window > 0) the energy fell by less than a fraction `min_drop` over the last
  // stall_window iterations.
  RelaxResult relax(double tolerance, std::size_t max_iterations, std::size_t stall_window = 0,
                    double min_drop = 0.0);

  // Moves every centre inside its walls (r <= z <= lz - r); no-op without walls.
  void clamp_to_walls();

  // Centres in the caller's particle order.
  const std::vector<Vec3>& positions() const;
  void set_positions(std::vector<Vec3> x);

 private:
  // Re-sorts the storage by cell of `grid` (ties in ascending id); leaves cells_ built on it.
  void sort_by_cell(const CellGrid& grid);
  void build_neighbors();
  void maybe_rebuild();
  // Forces, per-particle energy, FIRE sums; returns max overlap.
  double compute_forces(double& energy, double& power, double& f2, double& v2);
  Vec3 min_image(Vec3 d) const;
  Vec3 wrap(Vec3 p) const;

  RelaxBox box_;
  std::size_t n_;
  // Per particle, in storage order (slots).
  std::vector<Vec3> x_, v_, f_, x_ref_;
  std::vector<double> a_;  // full radii
  std::vector<unsigned> id_;       // slot -> the caller's index
  std::vector<unsigned> slot_of_;  // the caller's index -> slot
  std::vector<Vec3> x_scratch_;    // for the permutations of sort_by_cell
  std::vector<double> a_scratch_;
  std::vector<unsigned> id_scratch_;
  mutable std::vector<Vec3> x_by_id_;  // positions() in the caller's order
  double a_max_ = 0;
  double scale_ = 1, scale_ref_ = -1;
  double skin_;
  bool need_build_ = true;
  bool parallel_;

  // Verlet list (CSR, full: each pair appears in both rows).
  std::vector<std::size_t> nb_start_;
  std::vector<unsigned> nb_;
  CellList cells_;

  // Fixed-block partial sums (deterministic reductions) of the per-particle terms, both in the
  // caller's order.
  static constexpr std::size_t kBlock = 1024;
  struct Partial { double energy, power, f2, v2, max_overlap; };
  std::vector<Partial> term_;  // per particle, by id
  std::vector<Partial> partial_;
};

// Largest overlap (pair or wall) by a cell list, in the units of the input; no assumptions on
// how the positions were made. Used for the final, reported check.
double max_overlap_of(const RelaxBox& box, const std::vector<Vec3>& position,
                      const std::vector<double>& radius);

}  // namespace slurry::packing_detail
