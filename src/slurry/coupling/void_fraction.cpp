#include "slurry/coupling/void_fraction.hpp"

#include <fmt/format.h>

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
  const double t = x / g.h(d);
  int i = static_cast<int>(t >= 0.0 ? t : std::floor(t));  // truncation is floor for t >= 0
  return std::clamp(i, 0, g.n(d) - 1);  // x = L (round-off after wrapping, or z = Lz) -> last cell
}

// Below this fraction of L, x / L < 1 - 2^-54 surely: floor(x / L) = 0 and wrap(x) = x.
constexpr double kSurelyInside = 1.0 - 1e-10;

double wrap(double x, double L) {
  if (x >= 0.0 && x < kSurelyInside * L) return x;  // the common case, same result as below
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

namespace {

// The divided points' coordinates take 9 values per axis: 0, -+r and -+c for each of the two
// radii (c = r/sqrt(3), the diagonals). Same values and point order as divided_points(), so a
// point's cell is found from per-axis cell indices (27 per particle instead of 87).
struct DividedAxisTable {
  // axis value index of each point along x, y, z
  std::array<std::array<std::uint8_t, 3>, kDividedPoints> index{};
  DividedAxisTable() {
    int n = 1;  // index[0] = centre: value 0 on each axis
    for (std::uint8_t k = 0; k < 2; ++k) {
      const std::uint8_t base = static_cast<std::uint8_t>(1 + 4 * k);  // -r, +r, -c, +c
      for (int d = 0; d < 3; ++d)
        for (std::uint8_t s = 0; s < 2; ++s) {
          index[n] = {0, 0, 0};
          index[n][d] = static_cast<std::uint8_t>(base + s);
          ++n;
        }
      for (std::uint8_t sx = 0; sx < 2; ++sx)
        for (std::uint8_t sy = 0; sy < 2; ++sy)
          for (std::uint8_t sz = 0; sz < 2; ++sz)
            index[n++] = {static_cast<std::uint8_t>(base + 2 + sx), static_cast<std::uint8_t>(base + 2 + sy),
                          static_cast<std::uint8_t>(base + 2 + sz)};
    }
  }
};
const DividedAxisTable kAxisTable;

}  // namespace

namespace {

// Any particle: the cell of each of the 29 points, duplicates merged in order of first appearance.
void divided_shares_generic(const FluidGrid& g, const Vec3& x, double radius, std::vector<CellShare>& out) {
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
    out.push_back({cells[m], static_cast<std::uint32_t>(counts[m])});
}

}  // namespace

namespace {

// The 9 offsets each coordinate of the 29 points takes: 0, -+r and -+r/sqrt(3) for the inner
// and the outer radius, in this order (v[5], v[6]: the extremes -+r_outer).
void axis_offsets(double radius, double v[9]) {
  v[0] = 0.0;
  for (int k = 0; k < 2; ++k) {
    const double r = (k == 0 ? kDividedInnerRadius : kDividedOuterRadius) * radius, c = r / std::sqrt(3.0);
    v[1 + 4 * k] = -1.0 * r;
    v[2 + 4 * k] = 1.0 * r;
    v[3 + 4 * k] = -1.0 * c;
    v[4 + 4 * k] = 1.0 * c;
  }
}

// Distance of a point coordinate q (wrapped for x, y) to the nearest multiple of h: every face,
// the periodic ones and the walls included, lies on one.
double face_distance(double q, double h) {
  const double t = q / h, f = t - std::floor(t);
  return h * std::min(f, 1.0 - f);
}

// The distances from q down to the face at or below it and up to the face above it.
double face_below(double q, double h) {
  const double t = q / h;
  return h * (t - std::floor(t));
}
double face_above(double q, double h) {
  const double t = q / h;
  return h * (1.0 - (t - std::floor(t)));
}

// The smallest distances of the 9 coordinates of axis e to the faces below and above them.
void axis_reach(const FluidGrid& g, int e, double centre, const double v[9], double& below, double& above) {
  below = above = 1e300;
  for (int m = 0; m < 9; ++m) {
    const double q = e < 2 ? wrap(centre + v[m], g.length(e)) : centre + v[m];
    below = std::min(below, face_below(q, g.h(e)));
    above = std::min(above, face_above(q, g.h(e)));
  }
}

// The smallest face distance of the 9 coordinates of axis e (the slack along e before the margin).
double axis_slack(const FluidGrid& g, int e, double centre, const double v[9]) {
  double s = 1e300;
  for (int m = 0; m < 9; ++m) {
    const double q = e < 2 ? wrap(centre + v[m], g.length(e)) : centre + v[m];
    s = std::min(s, face_distance(q, g.h(e)));
  }
  return s;
}

// The margin against round-off in the moved points, and the slack of a centre beyond a wall.
Vec3 finish_slack(const FluidGrid& g, const Vec3& x, const double s[3]) {
  const double Lz = g.length(2);
  if (!(x.z >= 0.0 && x.z <= Lz)) return {0.0, 0.0, 0.0};  // the clamped centre does not move with the particle
  const double margin = 1e-9 * g.min_spacing();
  return {std::max(0.0, s[0] - margin), std::max(0.0, s[1] - margin), std::max(0.0, s[2] - margin)};
}

ShareReach finish_reach(const FluidGrid& g, const Vec3& x, const double below[3], const double above[3]) {
  const Vec3 b = finish_slack(g, x, below), a = finish_slack(g, x, above);
  return {b, a};
}

}  // namespace

// The same shares as divided_shares_generic (same cells, same order, same fractions), found
// per axis: the points' coordinates take 9 values per axis (0, -+r, -+c for each radius, as
// divided_points computes them), and a particle smaller than a cell spans at most two cells
// along each axis, so a point's cell is a 3-bit code. Particles larger than a cell take the
// generic path.
//
// With reach (the coupling's path), the reach along each axis as divided_shares_reach gives it:
// where the 9 coordinates of an axis lie in one cell, the nearest face below any of them is that
// of the lowest, the nearest above that of the highest (the distances fall monotonically towards
// either face), so two distances instead of eighteen; elsewhere the nine, as divided_shares_reach.
namespace {
void divided_shares_core(const FluidGrid& g, const Vec3& x, double radius, std::vector<CellShare>& out,
                         ShareReach* reach) {
  const double Lz = g.length(2);
  const double centre[3] = {x.x, x.y, std::clamp(x.z, 0.0, Lz)};
  double v[9];
  axis_offsets(radius, v);
  double axis_below[3] = {1e300, 1e300, 1e300}, axis_above[3] = {1e300, 1e300, 1e300};
  // Per axis: bit[e][m] = 0 for the cell of value 0 (the centre's), 1 for the other one.
  std::uint8_t bit[3][9] = {};
  int cell_of[3][2];
  bool beyond_wall[9] = {};
  bool one_cell = true;
  for (int e = 0; e < 3; ++e) {
    const double L = g.length(e);
    const double lo = centre[e] + v[5], hi = centre[e] + v[6];  // the extreme offsets -+r_outer
    // No point wraps (x, y) or lies beyond a wall (z): the cell is monotone in the offset, so
    // equal cells at both extremes mean one cell for all 9 values.
    const bool plain = lo >= 0.0 && (e < 2 ? hi < kSurelyInside * L : hi <= Lz);
    if (plain) {
      const int a = cell_along(g, e, lo);
      if (a == cell_along(g, e, hi)) {
        cell_of[e][0] = cell_of[e][1] = a;
        if (reach) {  // one cell: the lowest value is nearest the face below, the highest the one above
          axis_below[e] = face_below(lo, g.h(e));
          axis_above[e] = face_above(hi, g.h(e));
        }
        continue;
      }
    }
    if (reach) axis_reach(g, e, centre[e], v, axis_below[e], axis_above[e]);
    one_cell = false;
    int second = -1;
    for (int m = 0; m < 9; ++m) {
      const double q = centre[e] + v[m];
      int c;
      if (e < 2)
        c = cell_along(g, e, wrap(q, L));
      else {
        beyond_wall[m] = q < 0.0 || q > Lz;
        c = cell_along(g, e, q);
      }
      if (m == 0) {
        cell_of[e][0] = c;
        continue;
      }
      if (c == cell_of[e][0]) continue;
      if (second < 0) second = c;
      else if (c != second) {
        divided_shares_generic(g, x, radius, out);  // three or more cells along this axis
        if (reach) *reach = divided_shares_reach(g, x, radius);
        return;
      }
      bit[e][m] = 1;
    }
    cell_of[e][1] = second < 0 ? cell_of[e][0] : second;
  }
  if (reach) *reach = finish_reach(g, x, axis_below, axis_above);
  if (one_cell) {
    out.push_back({static_cast<std::uint32_t>(g.packed_index(cell_of[0][0], cell_of[1][0], cell_of[2][0])), static_cast<std::uint32_t>(kDividedPoints)});
    return;
  }
  // Count points per cell in order of first appearance (the fractions are multiples of 1/29).
  // A point beyond a wall gives its share to the centre's cell, code 0.
  int slot[8] = {-1, -1, -1, -1, -1, -1, -1, -1};
  std::array<std::uint32_t, 8> cells{};
  std::array<int, 8> counts{};
  int distinct = 0;
  for (const auto& ix : kAxisTable.index) {
    const int code = beyond_wall[ix[2]] ? 0 : bit[0][ix[0]] | (bit[1][ix[1]] << 1) | (bit[2][ix[2]] << 2);
    if (slot[code] < 0) {
      slot[code] = distinct;
      cells[distinct] = static_cast<std::uint32_t>(
          g.packed_index(cell_of[0][code & 1], cell_of[1][(code >> 1) & 1], cell_of[2][(code >> 2) & 1]));
      counts[distinct] = 0;
      ++distinct;
    }
    ++counts[slot[code]];
  }
  for (int m = 0; m < distinct; ++m)
    out.push_back({cells[m], static_cast<std::uint32_t>(counts[m])});
}
}  // namespace

void divided_shares(const FluidGrid& g, const Vec3& x, double radius, std::vector<CellShare>& out) {
  divided_shares_core(g, x, radius, out, nullptr);
}

void divided_shares(const FluidGrid& g, const Vec3& x, double radius, std::vector<CellShare>& out, ShareReach& reach) {
  divided_shares_core(g, x, radius, out, &reach);
}

ShareReach divided_shares_reach(const FluidGrid& g, const Vec3& x, double radius) {
  const double c[3] = {x.x, x.y, x.z};
  double v[9];
  axis_offsets(radius, v);
  double below[3], above[3];
  for (int e = 0; e < 3; ++e) axis_reach(g, e, c[e], v, below[e], above[e]);
  return finish_reach(g, x, below, above);
}

Vec3 divided_shares_slack(const FluidGrid& g, const Vec3& x, double radius) {
  const double c[3] = {x.x, x.y, x.z};
  double v[9];
  axis_offsets(radius, v);
  const double s[3] = {axis_slack(g, 0, c[0], v), axis_slack(g, 1, c[1], v), axis_slack(g, 2, c[2], v)};
  return finish_slack(g, x, s);
}

std::string share_rows_problem(const ParticleCellShares& s) {
  if (s.offset.empty()) return s.share.empty() ? "" : fmt::format("{} shares but no offsets", s.share.size());
  if (s.offset.front() != 0) return fmt::format("offset[0] = {}: 0 expected", s.offset.front());
  for (std::size_t r = 0; r + 1 < s.offset.size(); ++r)
    if (s.offset[r + 1] <= s.offset[r])
      return fmt::format("row {} holds no share (offset[{}] = {}, offset[{}] = {}): every row holds at least one", r,
                         r, s.offset[r], r + 1, s.offset[r + 1]);
  if (s.offset.back() != s.share.size())
    return fmt::format("the last offset is {} but there are {} shares", s.offset.back(), s.share.size());
  return "";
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
    for (const CellShare& s : shares.of(r)) solid_volume[s.cell] += s.fraction() * vp;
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
