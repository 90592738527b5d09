#pragma once
// The structured staggered (MAC) grid of the fluid: a box Lx x Ly x Lz cut into nx x ny x nz
// equal cells, periodic in x and y, bounded by walls at z = 0 and z = Lz.
//
// Storage. Every field, cell-centred or on faces, is one array over the owned cells plus one
// halo layer on each side: i in [-1, nx], j in [-1, ny], k in [-1, nz]. The face arrays use the
// cell's index for the face on its low side:
//   u(i,j,k): x-face at x = i hx          (owned i in [0, nx); face nx is face 0 by periodicity)
//   v(i,j,k): y-face at y = j hy
//   w(i,j,k): z-face at z = k hz, k in [0, nz]; k = 0 and k = nz are the walls (w = 0 there).
// Stencils read neighbours from the halo only, never wrap indices: the x/y halo is filled by
// fill_periodic(); the z halo holds wall ghost values (boundary_conditions.hpp).
//
// A distributed run (docs/mpi.md, stage 2) cuts the grid into z-slabs, one per rank: a slab
// grid (FluidGrid::slab) owns the layers [k_offset, k_offset + nz) of the whole grid's nz_whole
// layers, keeps the whole box's lengths and spacings, and holds in its z halo either a wall's
// ghost values (the bottom slab at k = -1, the top slab at k = nz) or the neighbouring slab's
// layer, copied by exchange_z(). Its sums and maxima are reduced over the ranks. The stencils
// reach one layer, so one halo layer is enough; x and y stay whole, so their halo stays the
// local periodic copy. A grid made by the constructor is whole: exchange_z() does nothing and
// the reductions are the local ones.
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "slurry/core/comm.hpp"
#include "slurry/core/vec3.hpp"

namespace slurry {

class FluidGrid {
 public:
  // Throws InputError for a non-positive size or fewer than 1 x 1 x 2 cells.
  FluidGrid(Vec3 size, std::array<int, 3> cells);
  // The slab of `whole` holding its layers [k_begin, k_end) (at least one), owned by this rank of
  // `comm`; below/above: the ranks holding the slabs under and over it, -1 at a wall.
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

  // Positions in the box of the local cell/face index i along d (a slab adds its offset in z).
  double cell_centre(int d, int i) const { return (i + offset_[d] + 0.5) * h_[d]; }
  double face_position(int d, int i) const { return (i + offset_[d]) * h_[d]; }

  // The slab's place in the whole grid (a whole grid: offset 0, nz_whole = nz, both walls).
  bool partitioned() const { return comm_ != nullptr; }
  int k_offset() const { return offset_[2]; }
  int nz_whole() const { return nz_whole_; }
  bool bottom_wall() const { return below_ < 0; }  // local k = -1 is the ghost below z = 0
  bool top_wall() const { return above_ < 0; }     // local k = nz is the ghost above z = Lz
  const Comm* comm() const { return comm_; }

  std::vector<double> make_field(double value = 0.0) const { return std::vector<double>(storage_, value); }

  // Fills the x and y halo of f (all k layers, corners included) from the periodic images.
  void fill_periodic(std::vector<double>& f) const;
  // A slab: the z halo layers facing a neighbouring slab (k = -1 below, k = nz above) receive
  // that slab's owned layer next to the border (the whole plane, x/y halo included); the layers
  // facing a wall are left alone. Collective over the slabs; nothing on a whole grid.
  void exchange_z(std::vector<double>& f) const;
  // exchange_z then fill_periodic: every halo entry that is not a wall ghost.
  void fill_halo(std::vector<double>& f) const {
    exchange_z(f);
    fill_periodic(f);
  }

  // Sum / maximum over the ranks of a slab's local value (the value itself on a whole grid).
  double global_sum(double local) const { return comm_ ? comm_->sum(local) : local; }
  double global_max(double local) const { return comm_ ? comm_->max(local) : local; }

  // Calls fn(i, j, k, idx) for owned i, j and k in [k_begin, k_end).
  template <class Fn>
  void for_each(int k_begin, int k_end, Fn&& fn) const {
    const int nxl = n_[0], nyl = n_[1];
#pragma omp parallel for collapse(2) schedule(static) if (parallel_)
    for (int k = k_begin; k < k_end; ++k)
      for (int j = 0; j < nyl; ++j) {
        std::size_t idx = index(0, j, k);
        for (int i = 0; i < nxl; ++i, ++idx) fn(i, j, k, idx);
      }
  }

  // Global sum / maximum of fn(i, j, k, idx) over owned i, j and k in [k_begin, k_end): a slab
  // reduces over the ranks (collective: every slab calls it, with its own range).
  template <class Fn>
  double sum(int k_begin, int k_end, Fn&& fn) const {
    const int nxl = n_[0], nyl = n_[1];
    double s = 0.0;
#pragma omp parallel for collapse(2) schedule(static) reduction(+ : s) if (parallel_)
    for (int k = k_begin; k < k_end; ++k)
      for (int j = 0; j < nyl; ++j) {
        std::size_t idx = index(0, j, k);
        for (int i = 0; i < nxl; ++i, ++idx) s += fn(i, j, k, idx);
      }
    return global_sum(s);
  }
  template <class Fn>
  double max(int k_begin, int k_end, Fn&& fn) const {
    const int nxl = n_[0], nyl = n_[1];
    double m = -std::numeric_limits<double>::infinity();
#pragma omp parallel for collapse(2) schedule(static) reduction(max : m) if (parallel_)
    for (int k = k_begin; k < k_end; ++k)
      for (int j = 0; j < nyl; ++j) {
        std::size_t idx = index(0, j, k);
        for (int i = 0; i < nxl; ++i, ++idx) {
          const double v = fn(i, j, k, idx);
          if (v > m) m = v;
        }
      }
    return global_max(m);
  }

 private:
  std::array<int, 3> n_;
  std::array<double, 3> L_, h_;
  std::array<std::size_t, 3> stride_;
  std::size_t storage_;
  bool parallel_;  // OpenMP only where a sweep is long enough to pay for the threads
  std::array<int, 3> offset_{0, 0, 0};
  int nz_whole_ = 0;
  int below_ = -1, above_ = -1;
  const Comm* comm_ = nullptr;
  std::vector<int> partners_;                              // below and/or above
  mutable std::vector<std::vector<double>> send_, recv_;   // exchange_z's plane buffers
};

}  // namespace slurry
