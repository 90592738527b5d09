#pragma once
// Small geometry helpers shared by the packing generator's relaxation and Monte Carlo: periodic
// wrapping, minimum image, and a cell grid whose stencil visits each distinct neighbour cell once
// (so that fewer than 3 cells along a periodic side still work).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "slurry/core/vec3.hpp"

namespace slurry::packing_detail {

// The box in internal units.
struct RelaxBox {
  double lx = 0, ly = 0, lz = 0;
  bool walls_z = true;  // walls at z = 0 and z = lz; else periodic in z
};

// Into [0, len); -tiny + len would round to len, hence the last line.
inline double wrap1(double x, double len) {
  if (x >= len) x -= len;
  else if (x < 0) x += len;
  if (x >= len || x < 0) x -= len * std::floor(x / len);
  if (x >= len) x = 0;
  return x;
}

// Valid for coordinates already in [0, len).
inline double min_image1(double d, double len) {
  if (d > 0.5 * len) d -= len;
  else if (d < -0.5 * len) d += len;
  return d;
}

inline Vec3 min_image(const RelaxBox& b, Vec3 d) {
  d.x = min_image1(d.x, b.lx);
  d.y = min_image1(d.y, b.ly);
  if (!b.walls_z) d.z = min_image1(d.z, b.lz);
  return d;
}

inline Vec3 wrap(const RelaxBox& b, Vec3 p) {
  p.x = wrap1(p.x, b.lx);
  p.y = wrap1(p.y, b.ly);
  if (!b.walls_z) p.z = wrap1(p.z, b.lz);
  return p;
}

// Cells of at least `cutoff` per side (at least one).
struct CellGrid {
  int n[3] = {1, 1, 1};
  double size[3] = {1, 1, 1};

  CellGrid() = default;
  CellGrid(const RelaxBox& box, double cutoff) {
    const double len[3] = {box.lx, box.ly, box.lz};
    for (int d = 0; d < 3; ++d) {
      n[d] = std::max(1, static_cast<int>(std::min(std::floor(len[d] / cutoff), 1024.0)));
      size[d] = len[d] / n[d];
    }
  }
  std::size_t count() const {
    return static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(n[2]);
  }
  int index(const Vec3& p) const {
    const int c[3] = {coord(p.x, 0), coord(p.y, 1), coord(p.z, 2)};
    return (c[2] * n[1] + c[1]) * n[0] + c[0];
  }
  int coord(double x, int d) const {
    return std::clamp(static_cast<int>(std::floor(x / size[d])), 0, n[d] - 1);
  }
  // Distinct neighbour cells of cell c (itself included) into out[27]; returns how many.
  int stencil(int c, bool periodic_z, int out[27]) const {
    const int cx = c % n[0], cy = (c / n[0]) % n[1], cz = c / (n[0] * n[1]);
    int ox[3], oy[3], oz[3];
    const int kx = stencil_1d(cx, n[0], true, ox);
    const int ky = stencil_1d(cy, n[1], true, oy);
    const int kz = stencil_1d(cz, n[2], periodic_z, oz);
    int k = 0;
    for (int a = 0; a < kz; ++a)
      for (int b = 0; b < ky; ++b)
        for (int e = 0; e < kx; ++e) out[k++] = (oz[a] * n[1] + oy[b]) * n[0] + ox[e];
    return k;
  }

 private:
  // Offsets -1, 0, +1 (mod n if periodic; dropped outside the grid otherwise), without repeats.
  static int stencil_1d(int c, int nn, bool periodic, int out[3]) {
    int count = 0;
    for (int o = -1; o <= 1; ++o) {
      int cc = c + o;
      if (periodic) cc = (cc % nn + nn) % nn;
      else if (cc < 0 || cc >= nn) continue;
      bool seen = false;
      for (int k = 0; k < count; ++k) seen = seen || out[k] == cc;
      if (!seen) out[count++] = cc;
    }
    return count;
  }
};

// Particles sorted by cell (counting sort, stable in particle order, so deterministic).
struct CellList {
  CellGrid grid;
  std::vector<int> cell_of;
  std::vector<std::size_t> start, fill;
  std::vector<unsigned> members;

  void build(const CellGrid& g, const std::vector<Vec3>& x) {
    grid = g;
    const std::size_t n = x.size();
    cell_of.resize(n);
    members.resize(n);
    start.assign(grid.count() + 1, 0);
    fill.assign(grid.count(), 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] = grid.index(x[i]);
      ++start[static_cast<std::size_t>(cell_of[i]) + 1];
    }
    for (std::size_t c = 0; c < grid.count(); ++c) start[c + 1] += start[c];
    for (std::size_t i = 0; i < n; ++i) {
      const auto c = static_cast<std::size_t>(cell_of[i]);
      members[start[c] + fill[c]++] = static_cast<unsigned>(i);
    }
  }
};

}  // namespace slurry::packing_detail
