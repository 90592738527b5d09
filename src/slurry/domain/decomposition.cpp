#include "slurry/domain/decomposition.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace slurry {
namespace {

// Distance from v to the interval [lo, hi] (0 inside).
double gap(double v, double lo, double hi) { return v < lo ? lo - v : (v > hi ? v - hi : 0.0); }
// Distance between the intervals [a0, a1] and [b0, b1].
double interval_gap(double a0, double a1, double b0, double b1) { return std::max({0.0, b0 - a1, a0 - b1}); }

}  // namespace

Decomposition::Decomposition(std::array<int, 3> bricks, const Box& box) : n_(bricks), box_(box) {}

std::array<int, 3> Decomposition::choose(int ranks, const Box& box, double reach) {
  const double L[3] = {box.L.x, box.L.y, box.L.z};
  const bool periodic[3] = {true, true, box.lees_edwards};
  std::array<int, 3> best{1, 1, ranks};
  double best_cost = std::numeric_limits<double>::infinity();
  bool best_thick = false;
  // z first among equals (the shear cell's natural layout), then y, then x.
  for (int pz = ranks; pz >= 1; --pz) {
    if (ranks % pz) continue;
    for (int py = ranks / pz; py >= 1; --py) {
      if ((ranks / pz) % py) continue;
      const int px = ranks / pz / py;
      const int p[3] = {px, py, pz};
      double cost = 0;
      bool thick = true;
      for (int d = 0; d < 3; ++d) {
        if (p[d] == 1) continue;
        const double area = L[(d + 1) % 3] * L[(d + 2) % 3];
        cost += (periodic[d] ? p[d] : p[d] - 1) * area;
        thick = thick && L[d] / p[d] >= reach;
      }
      if ((thick && !best_thick) || (thick == best_thick && cost < best_cost * (1 - 1e-12))) {
        best = {px, py, pz};
        best_cost = cost;
        best_thick = thick;
      }
    }
  }
  return best;
}

std::array<int, 3> Decomposition::brick_of_rank(int rank) const {
  return {rank % n_[0], (rank / n_[0]) % n_[1], rank / (n_[0] * n_[1])};
}

int Decomposition::owner(const Vec3& x) const {
  const double v[3] = {x.x, x.y, x.z}, L[3] = {box_.L.x, box_.L.y, box_.L.z};
  std::array<int, 3> b{};
  for (int d = 0; d < 3; ++d) b[d] = std::clamp(static_cast<int>(std::floor(v[d] / L[d] * n_[d])), 0, n_[d] - 1);
  return rank_of_brick(b);
}

Vec3 Decomposition::lo(int rank) const {
  const auto b = brick_of_rank(rank);
  return {box_.L.x * b[0] / n_[0], box_.L.y * b[1] / n_[1], box_.L.z * b[2] / n_[2]};
}

Vec3 Decomposition::hi(int rank) const {
  const auto b = brick_of_rank(rank);
  return {box_.L.x * (b[0] + 1) / n_[0], box_.L.y * (b[1] + 1) / n_[1], box_.L.z * (b[2] + 1) / n_[2]};
}

double Decomposition::distance2(const Vec3& x, int rank) const {
  const Vec3 a = lo(rank), b = hi(rank);
  auto periodic_gap = [](double v, double l, double h, double L) {
    return std::min({gap(v, l, h), gap(v - L, l, h), gap(v + L, l, h)});
  };
  const double gx = periodic_gap(x.x, a.x, b.x, box_.L.x), gy = periodic_gap(x.y, a.y, b.y, box_.L.y);
  const double gz = gap(x.z, a.z, b.z);
  double d2 = gx * gx + gy * gy + gz * gz;
  if (box_.lees_edwards) {
    const double gz_image = std::min(gap(x.z - box_.L.z, a.z, b.z), gap(x.z + box_.L.z, a.z, b.z));
    d2 = std::min(d2, gy * gy + gz_image * gz_image);  // through the sliding face: x-gap 0
  }
  return d2;
}

std::vector<int> Decomposition::partners(int rank, double reach) const {
  std::vector<int> out;
  const Vec3 a0 = lo(rank), a1 = hi(rank);
  auto periodic_gap = [](double a0_, double a1_, double b0, double b1, double L) {
    return std::min({interval_gap(a0_, a1_, b0, b1), interval_gap(a0_, a1_, b0 - L, b1 - L),
                     interval_gap(a0_, a1_, b0 + L, b1 + L)});
  };
  for (int r = 0; r < ranks(); ++r) {
    if (r == rank) continue;
    const Vec3 b0 = lo(r), b1 = hi(r);
    const double gx = periodic_gap(a0.x, a1.x, b0.x, b1.x, box_.L.x);
    const double gy = periodic_gap(a0.y, a1.y, b0.y, b1.y, box_.L.y);
    const double gz = interval_gap(a0.z, a1.z, b0.z, b1.z);
    double d2 = gx * gx + gy * gy + gz * gz;
    if (box_.lees_edwards) {
      const double gzi = std::min(interval_gap(a0.z, a1.z, b0.z - box_.L.z, b1.z - box_.L.z),
                                  interval_gap(a0.z, a1.z, b0.z + box_.L.z, b1.z + box_.L.z));
      d2 = std::min(d2, gy * gy + gzi * gzi);
    }
    if (d2 < reach * reach) out.push_back(r);
  }
  return out;
}

std::string layout_kind(std::array<int, 3> n) {
  const int split = (n[0] > 1) + (n[1] > 1) + (n[2] > 1);
  return split == 0 ? "one brick" : split > 1 ? "bricks" : n[2] > 1 ? "z-slabs" : n[1] > 1 ? "y-slabs" : "x-slabs";
}

std::string Decomposition::describe() const {
  return fmt::format("{} x {} x {} ({})", n_[0], n_[1], n_[2], layout_kind(n_));
}

}  // namespace slurry
