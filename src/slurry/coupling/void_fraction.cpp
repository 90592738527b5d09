#include "slurry/coupling/void_fraction.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace slurry {

std::array<Vec3, kDividedPoints> divided_points(double radius) {
  std::array<Vec3, kDividedPoints> p{};
  int n = 1;  // p[0] = centre
  for (const double rel : {kDividedInnerRadius, kDividedOuterRadius}) {
    const double r = rel * radius, c = r / std::sqrt(3.0);
    for (int d = 0; d < 3; ++d)
      for (const double s : {-1.0, 1.0}) {
        double v[3] = {0, 0, 0};
        v[d] = s * r;
        p[n++] = {v[0], v[1], v[2]};
      }
    for (const double sx : {-1.0, 1.0})
      for (const double sy : {-1.0, 1.0})
        for (const double sz : {-1.0, 1.0}) p[n++] = {sx * c, sy * c, sz * c};
  }
  return p;
}

namespace {

int cell_along(const FluidGrid& g, int d, double x) {
  int i = static_cast<int>(std::floor(x / g.h(d)));
  return std::clamp(i, 0, g.n(d) - 1);  // x = L (round-off after wrapping, or z = Lz) -> last cell
}

double wrap(double x, double L) {
  x -= L * std::floor(x / L);
  return x >= L ? x - L : x;
}

}  // namespace

std::size_t containing_cell(const FluidGrid& g, const Vec3& x) {
  const int i = cell_along(g, 0, wrap(x.x, g.length(0)));
  const int j = cell_along(g, 1, wrap(x.y, g.length(1)));
  const int k = cell_along(g, 2, x.z);
  return g.packed_index(i, j, k);
}

void divided_shares(const FluidGrid& g, const Vec3& x, double radius, std::vector<CellShare>& out) {
  const double Lz = g.length(2);
  const Vec3 centre{x.x, x.y, std::clamp(x.z, 0.0, Lz)};
  const auto centre_cell = static_cast<std::uint32_t>(containing_cell(g, centre));
  // Count points per cell (integer counts: the fractions are exact multiples of 1/29).
  std::array<std::uint32_t, kDividedPoints> cells{};
  std::array<int, kDividedPoints> counts{};
  int distinct = 0;
  for (const Vec3& o : divided_points(radius)) {
    const Vec3 q = centre + o;
    // Beyond a wall: the share goes back to the centre's cell.
    const std::uint32_t c =
        (q.z < 0.0 || q.z > Lz) ? centre_cell : static_cast<std::uint32_t>(containing_cell(g, q));
    int m = 0;
    while (m < distinct && cells[m] != c) ++m;
    if (m == distinct) {
      cells[m] = c;
      counts[m] = 0;
      ++distinct;
    }
    ++counts[m];
  }
  for (int m = 0; m < distinct; ++m)
    out.push_back({cells[m], static_cast<double>(counts[m]) / kDividedPoints});
}

void compute_shares(const FluidGrid& g, std::span<const double> x, std::span<const double> y,
                    std::span<const double> z, std::span<const double> radius, ParticleCellShares& out) {
  const std::size_t n = x.size();
  out.offset.resize(n + 1);
  out.share.clear();
  out.offset[0] = 0;
  for (std::size_t r = 0; r < n; ++r) {
    divided_shares(g, {x[r], y[r], z[r]}, radius[r], out.share);
    out.offset[r + 1] = out.share.size();
  }
}

void solid_volume_per_cell(const ParticleCellShares& shares, std::span<const double> radius,
                           std::vector<double>& solid_volume) {
  for (std::size_t r = 0; r < shares.particles(); ++r) {
    const double a = radius[r];
    const double vp = 4.0 / 3.0 * std::numbers::pi * a * a * a;
    for (const CellShare& s : shares.of(r)) solid_volume[s.cell] += s.fraction * vp;
  }
}

std::vector<double> solid_fraction_divided(const FluidGrid& g, std::span<const double> x, std::span<const double> y,
                                           std::span<const double> z, std::span<const double> radius) {
  ParticleCellShares shares;
  compute_shares(g, x, y, z, radius, shares);
  std::vector<double> phi(g.owned_cells(), 0.0);
  solid_volume_per_cell(shares, radius, phi);
  const double vc = g.cell_volume();
  for (double& v : phi) v /= vc;
  return phi;
}

}  // namespace slurry
