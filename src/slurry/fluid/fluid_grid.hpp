#pragma once
// The structured staggered (MAC) grid of the fluid: a box Lx x Ly x Lz cut into nx x ny x nz
// equal cells, periodic in x and y, bounded by walls at z = 0 and z = Lz.
//
// Storage. Every field, cell-centred or on faces, is one array over the owned cells plus one
// halo layer on each side: i in [-1, nx], j in [-1, ny], k in [-1, nz]. The face arrays use the
// cell's index for the face on its low side:
//   u(i,j,k): x-face at x = i hx          (owned i in [0, nx); face nx is face 0 by periodicity,
//                                          or on a brick the next brick's face 0)
//   v(i,j,k): y-face at y = j hy
//   w(i,j,k): z-face at z = k hz, k in [0, nz]; k = 0 and k = nz are the walls (w = 0 there).
// Stencils read neighbours from the halo only, never wrap indices: the x/y halo is filled by
// fill_xy_halo(); the z halo holds wall ghost values (boundary_conditions.hpp).
//
// A distributed run (docs/mpi.md, stage 2) cuts the grid into bricks of cells, one per rank,
// like the particles' domain decomposition: a brick grid (FluidGrid::brick) owns the cells
// [lo[d], hi[d]) of the whole grid along each axis, keeps the whole box's lengths and spacings,
// and holds in its halo either the neighbouring brick's layer next to the border (copied by
// exchange()), a wall's ghost values (the bricks at z = 0 and z = Lz), or, along an axis that
// is not cut, the local periodic image. Its sums and maxima are reduced over the ranks. The
// stencils reach one layer, so one halo layer is enough. A grid made by the constructor is
// whole: the exchanges are the local periodic copies and the reductions are local.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <exception>
#include <limits>
#include <vector>

#include "slurry/core/comm.hpp"
#include "slurry/core/vec3.hpp"

namespace slurry {

class FluidGrid {
 public:
  // Throws InputError for a non-positive size or fewer than 1 x 1 x 2 cells.
  FluidGrid(Vec3 size, std::array<int, 3> cells);
  // The brick of `whole` holding its cells [lo[d], hi[d]) (at least one along each axis), owned
  // by this rank of `comm`. neighbour[d][0] / [1]: the rank holding the brick below / above it
  // along d (across the periodic face in x and y); -1 only in z, at a wall; comm.rank() itself
  // along an axis that is not cut (the halo is then the local periodic copy).
  using Neighbours = std::array<std::array<int, 2>, 3>;
  static FluidGrid brick(const FluidGrid& whole, std::array<int, 3> lo, std::array<int, 3> hi, const Comm& comm,
                         const Neighbours& neighbour);
  // The z-slab [k_begin, k_end) (whole in x and y); below/above: the neighbouring slabs' ranks, -1 at a wall.
  static FluidGrid slab(const FluidGrid& whole, int k_begin, int k_end, const Comm& comm, int below, int above);

  int n(int d) const { return n_[d]; }
  int nx() const { return n_[0]; }
  int ny() const { return n_[1]; }
  int nz() const { return n_[2]; }
  double h(int d) const { return h_[d]; }
  double length(int d) const { return L_[d]; }  // of the whole box, also on a slab
  Vec3 size() const { return {L_[0], L_[1], L_[2]}; }
  double cell_volume() const { return h_[0] * h_[1] * h_[2]; }
  double min_spacing() const;

  // Storage: (nx+2)(ny+2)(nz+2) entries; stride along direction d.
  std::size_t storage_size() const { return storage_; }
  std::size_t stride(int d) const { return stride_[d]; }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i + 1) + stride_[1] * static_cast<std::size_t>(j + 1) +
           stride_[2] * static_cast<std::size_t>(k + 1);
  }
  std::size_t owned_cells() const {
    return static_cast<std::size_t>(n_[0]) * static_cast<std::size_t>(n_[1]) * static_cast<std::size_t>(n_[2]);
  }
  // Position of owned cell (i, j, k) in the packed ordering of the public setters
  // (i fastest, then j, then k): i + nx (j + ny k).
  std::size_t packed_index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(n_[0]) *
           (static_cast<std::size_t>(j) + static_cast<std::size_t>(n_[1]) * static_cast<std::size_t>(k));
  }

  // Positions in the box of the local cell/face index i along d (a brick adds its offset).
  double cell_centre(int d, int i) const { return (i + offset_[d] + 0.5) * h_[d]; }
  double face_position(int d, int i) const { return (i + offset_[d]) * h_[d]; }

  // The brick's place in the whole grid (a whole grid: offsets 0, n_whole = n, both walls).
  bool partitioned() const { return comm_ != nullptr; }
  int offset(int d) const { return offset_[d]; }
  int n_whole(int d) const { return n_whole_[d]; }
  int k_offset() const { return offset_[2]; }
  int nz_whole() const { return n_whole_[2]; }
  bool bottom_wall() const { return neighbour_[2][0] < 0; }  // local k = -1 is the ghost below z = 0
  bool top_wall() const { return neighbour_[2][1] < 0; }     // local k = nz is the ghost above z = Lz
  const Comm* comm() const { return comm_; }
  // Whether for_each, sum and max run on OpenMP threads (a grid of at least 16384 cells):
  // loops of their own (the pressure's line sweeps) follow the same rule.
  bool parallel() const { return parallel_; }
  // Whether work that is independent per velocity component (the momentum predictor's three
  // solves, the three stress divergences) may run the components side by side on OpenMP threads:
  // a grid too small for threads inside its sweeps (not parallel()), whole on this rank (no
  // collective call from a thread), outside any parallel region, with threads to spare. The
  // per-component arithmetic is that of one thread: the same bits.
  bool components_side_by_side() const;
  // fn(d) for the velocity components d = 0, 1, 2: side by side on the team where
  // components_side_by_side(), else one after the other. An exception cannot leave an OpenMP
  // region: each is caught, and the lowest component's rethrown after it (the one that one
  // after the other would have thrown).
  template <class Fn>
  void for_components(Fn&& fn) const {
    if (!components_side_by_side()) {
      for (int d = 0; d < 3; ++d) fn(d);
      return;
    }
    std::exception_ptr failed[3];
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::min(3, omp_get_max_threads()))
    for (int d = 0; d < 3; ++d) {
      try {
        fn(d);
      } catch (...) {
        failed[d] = std::current_exception();
      }
    }
    for (const std::exception_ptr& e : failed)
      if (e) std::rethrow_exception(e);
  }

  std::vector<double> make_field(double value = 0.0) const { return std::vector<double>(storage_, value); }

  // Fills the x and then the y halo of f (all k layers, the z halo included, so the edges and
  // corners too): from the neighbouring bricks where the axis is cut, else the periodic image.
  // Collective over the bricks.
  void fill_xy_halo(std::vector<double>& f) const {
    exchange(0, f);
    exchange(1, f);
  }
  // The z halo layers facing a neighbouring brick (k = -1 below, k = nz above) receive that
  // brick's owned layer next to the border; the layers facing a wall are left alone.
  // Collective over the bricks; nothing on a whole grid.
  void exchange_z(std::vector<double>& f) const { exchange(2, f); }
  // exchange_z then fill_xy_halo: every halo entry that is not a wall ghost.
  void fill_halo(std::vector<double>& f) const {
    exchange_z(f);
    fill_xy_halo(f);
  }

  // Sum / maximum over the ranks of a brick's local value (the value itself on a whole grid).
  double global_sum(double local) const { return comm_ ? comm_->sum(local) : local; }
  double global_max(double local) const { return comm_ ? comm_->max(local) : local; }

  // Calls fn(i, j, k, idx) for owned i, j and k in [k_begin, k_end).
  // A grid that is not parallel() runs them as plain loops: an OpenMP region costs its entry
  // (libgomp builds a team, with an allocation) even with if (false), hundreds of times per step.
  // One thread gives the same operations in the same order either way (the same bits).
  template <class Fn>
  void for_each(int k_begin, int k_end, Fn&& fn) const {
    const int nyl = n_[1];
    auto row = [&](int j, int k) { for_row(j, k, [&](int i, std::size_t idx) { fn(i, j, k, idx); }); };
    if (!parallel_) {
      for (int k = k_begin; k < k_end; ++k)
        for (int j = 0; j < nyl; ++j) row(j, k);
      return;
    }
#pragma omp parallel for collapse(2) schedule(static)
    for (int k = k_begin; k < k_end; ++k)
      for (int j = 0; j < nyl; ++j) row(j, k);
  }

  // fn(k) for the layers k in [k_begin, k_end): on the OpenMP threads where parallel(), else a
  // plain loop (the stencil sweeps that run along whole layers).
  template <class Fn>
  void for_layers(int k_begin, int k_end, Fn&& fn) const {
    if (!parallel_) {
      for (int k = k_begin; k < k_end; ++k) fn(k);
      return;
    }
#pragma omp parallel for schedule(static)
    for (int k = k_begin; k < k_end; ++k) fn(k);
  }

  // Global sum / maximum of fn(i, j, k, idx) over owned i, j and k in [k_begin, k_end): a brick
  // reduces over the ranks (collective: every brick calls it, with its own range). Each thread
  // adds its rows' terms in row order into its own partial; the partials are then added in
  // thread order, not with `reduction(+)`, whose libgomp combines them in the order the threads
  // arrive: with three or more threads the CG's sums, hence its iterates, changed from run to
  // run (session 13: 29 different pressure solutions in 30 solves of one problem on 3 threads).
  // The static schedule gives each thread the same rows for a given team size: the same bits.
  template <class Fn>
  double sum(int k_begin, int k_end, Fn&& fn) const {
    const int nyl = n_[1];
    double s = 0.0;
    auto row = [&](int j, int k, double& acc) {
      for_row(j, k, [&](int i, std::size_t idx) { acc += fn(i, j, k, idx); });
    };
    if (!parallel_) {
      for (int k = k_begin; k < k_end; ++k)
        for (int j = 0; j < nyl; ++j) row(j, k, s);
      return global_sum(s);
    }
    constexpr int kPad = 8;  // one cache line per thread's partial
    // Kept by the calling thread (no allocation per sum); the team writes it through `part`
    // (inside the region `partial` would name each thread's own buffer).
    thread_local std::vector<double> partial;
    partial.assign(static_cast<std::size_t>(omp_get_max_threads()) * kPad, 0.0);
    double* const part = partial.data();
#pragma omp parallel
    {
      double acc = 0.0;
#pragma omp for collapse(2) schedule(static) nowait
      for (int k = k_begin; k < k_end; ++k)
        for (int j = 0; j < nyl; ++j) row(j, k, acc);
      part[static_cast<std::size_t>(omp_get_thread_num()) * kPad] = acc;
    }
    for (std::size_t t = 0; t < partial.size(); t += kPad) s += partial[t];
    return global_sum(s);
  }
  template <class Fn>
  double max(int k_begin, int k_end, Fn&& fn) const {
    const int nyl = n_[1];
    double m = -std::numeric_limits<double>::infinity();
    auto row = [&](int j, int k, double& acc) {
      for_row(j, k, [&](int i, std::size_t idx) {
        const double v = fn(i, j, k, idx);
        if (v > acc) acc = v;
      });
    };
    if (!parallel_) {
      for (int k = k_begin; k < k_end; ++k)
        for (int j = 0; j < nyl; ++j) row(j, k, m);
      return global_max(m);
    }
#pragma omp parallel for collapse(2) schedule(static) reduction(max : m)
    for (int k = k_begin; k < k_end; ++k)
      for (int j = 0; j < nyl; ++j) row(j, k, m);
    return global_max(m);
  }

  // body(i, idx) along the owned row (j, k): the loops above share it.
  template <class Body>
  void for_row(int j, int k, Body&& body) const {
    std::size_t idx = index(0, j, k);
    for (int i = 0; i < n_[0]; ++i, ++idx) body(i, idx);
  }

 private:
  // The halo layers of f across the two faces normal to d (every entry of the other two axes,
  // halo included): a copy of the neighbour's layer next to the border, or the periodic image
  // when the axis is not cut, nothing at a wall.
  void exchange(int d, std::vector<double>& f) const;
  void copy_layer(int d, const std::vector<double>& f, int layer, double* out) const;
  void paste_layer(int d, std::vector<double>& f, int layer, const double* in) const;
  std::size_t layer_size(int d) const { return storage_ / static_cast<std::size_t>(n_[d] + 2); }

  std::array<int, 3> n_;
  std::array<double, 3> L_, h_;
  std::array<std::size_t, 3> stride_;
  std::size_t storage_;
  bool parallel_;  // OpenMP only where a sweep is long enough to pay for the threads
  std::array<int, 3> offset_{0, 0, 0};
  std::array<int, 3> n_whole_{0, 0, 0};
  Neighbours neighbour_{{{0, 0}, {0, 0}, {-1, -1}}};
  bool cut_[3] = {false, false, false};
  const Comm* comm_ = nullptr;
  std::array<std::vector<int>, 3> partners_;                       // distinct neighbours per axis
  mutable std::vector<std::vector<double>> send_, recv_;          // exchange's layer buffers
};

}  // namespace slurry
