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
// fill_periodic(), the one place that a domain-decomposed build turns into a halo exchange with
// the neighbouring ranks (decomposition in the periodic directions x, y; z stays whole, so
// the walls are always local). The z halo holds wall ghost values (boundary_conditions.hpp).
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/fluid/reduction.hpp"

namespace slurry {

class FluidGrid {
 public:
  // Throws InputError for a non-positive size or fewer than 1 x 1 x 2 cells.
  FluidGrid(Vec3 size, std::array<int, 3> cells);

  int n(int d) const { return n_[d]; }
  int nx() const { return n_[0]; }
  int ny() const { return n_[1]; }
  int nz() const { return n_[2]; }
  double h(int d) const { return h_[d]; }
  double length(int d) const { return L_[d]; }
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

  double cell_centre(int d, int i) const { return (i + 0.5) * h_[d]; }
  double face_position(int d, int i) const { return i * h_[d]; }

  std::vector<double> make_field(double value = 0.0) const { return std::vector<double>(storage_, value); }

  // Fills the x and y halo of f (all k layers, corners included) from the periodic images.
  void fill_periodic(std::vector<double>& f) const;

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

  // Global sum / maximum of fn(i, j, k, idx) over owned i, j and k in [k_begin, k_end).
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
};

}  // namespace slurry
