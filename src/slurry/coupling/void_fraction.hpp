#pragma once
// Void fraction by the "divided approach" (Blais, Lassaigne, Goniva, Fradette & Bertrand,
// J. Comput. Phys. 318 (2016); CFDEM's `divided` voidfraction model), used by the paper
// (Sec. IV) to compute the local solid volume fraction phi = 1 - eps per CFD cell.
//
// Each particle of radius R is represented by 29 points, each carrying 1/29 of its volume:
//   - its centre;
//   - 14 points on the sphere of radius 0.623926 R and 14 on the sphere of radius 0.917902 R,
//     namely the 6 axis directions (+-e_x, +-e_y, +-e_z) and the 8 cube diagonals
//     (+-1, +-1, +-1)/sqrt(3).
// (The two radii split the sphere into three shells of equal volume weight around the centre
// point; see Blais et al. 2016.) A point's share goes to the fluid cell that contains it:
//   - x, y (periodic): the point is wrapped into the box, so a particle straddling a periodic
//     face gives part of its volume to the cells on the other side;
//   - z (walls at 0 and Lz): a point outside [0, Lz] lies beyond a wall, where there is no
//     fluid cell; its share is given back to the cell of the particle's centre, so no volume is
//     lost (CFDEM does the same for points outside the mesh).
// Total solid volume is therefore conserved: sum over cells = sum over particles of V_p (to
// round-off: 29 shares of V/29 each).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/fluid/fluid_grid.hpp"

namespace slurry {

inline constexpr int kDividedPoints = 29;
inline constexpr double kDividedInnerRadius = 0.623926;  // relative to R
inline constexpr double kDividedOuterRadius = 0.917902;  // relative to R

// The 29 offsets of the divided approach for a particle of radius R (centre first).
std::array<Vec3, kDividedPoints> divided_points(double radius);

// Packed cell index (FluidGrid::packed_index) of the cell containing point x, x/y wrapped
// periodically; z must lie in [0, Lz] (z = Lz belongs to the top cell).
std::size_t containing_cell(const FluidGrid& g, const Vec3& x);

// points / 29 for points = 0..29: the fraction of a particle's volume that `points` of its 29
// points carry (the same bits as static_cast<double>(points) / kDividedPoints).
inline constexpr std::array<double, kDividedPoints + 1> kDividedFraction = [] {
  std::array<double, kDividedPoints + 1> f{};
  for (int k = 0; k <= kDividedPoints; ++k) f[static_cast<std::size_t>(k)] = static_cast<double>(k) / kDividedPoints;
  return f;
}();

// The cells of one particle and the fraction of its volume in each (fractions sum to 1; at most
// 29 distinct cells, typically 1-8). The fraction is kept as the number of the 29 points in the
// cell: 8 bytes a share instead of 16 (every coupling streams the shares several times: the rows'
// pass, the beta pass, the buoyancy; docs/performance.md, "(d) session 11").
struct CellShare {
  std::uint32_t cell;    // packed index
  std::uint32_t points;  // how many of the 29 points lie in the cell, 1..29
  double fraction() const { return kDividedFraction[points]; }  // of the particle's volume
};

// The points of a fraction read back (checkpoints, ranks' rows): it must be a multiple of 1/29
// as kDividedFraction gives it; returns -1 otherwise.
inline int divided_points_of(double fraction) {
  const double k = fraction * kDividedPoints;
  if (!(k >= 0.5 && k < kDividedPoints + 0.5)) return -1;
  const int points = static_cast<int>(k + 0.5);
  return kDividedFraction[static_cast<std::size_t>(points)] == fraction ? points : -1;
}

// Appends the shares of a particle at x (radius R) to out (duplicates merged). The centre is
// clamped into [0, Lz] for locating its cell (a centre beyond a wall is an error elsewhere).
void divided_shares(const FluidGrid& g, const Vec3& x, double radius, std::vector<CellShare>& out);

// Per axis, a displacement of the particle along that axis below which none of its 29 points
// can change cell (nor cross a wall or a periodic face): a move d with |d.x| < slack.x,
// |d.y| < slack.y and |d.z| < slack.z keeps the shares those at x. All 0 where no such bound is
// kept (centre beyond a wall). Conservative by 1e-9 of a cell against round-off. The nearer face
// of either side for both: the coupling keeps its rows by the reach per side (below), at least
// this on each side.
Vec3 divided_shares_slack(const FluidGrid& g, const Vec3& x, double radius);

// The moves that keep a particle's shares, per axis and per side: a move d with
// -below_e < d_e < above_e along every axis e moves none of its 29 points across a face (nor a
// wall or a periodic face), so the shares stay those at x. Where the slack (above) takes the
// nearer face of either side for both, each side here has its own: a particle drifting away from
// its nearest face keeps its row. All 0 where no bound is kept (centre beyond a wall);
// conservative by 1e-9 of a cell against round-off, as the slack.
struct ShareReach {
  Vec3 below, above;
};
ShareReach divided_shares_reach(const FluidGrid& g, const Vec3& x, double radius);

// divided_shares and divided_shares_reach in one call (the coupling's path: the per-axis cells
// that divided_shares finds give most of the reach for free). The same shares, the same reach.
void divided_shares(const FluidGrid& g, const Vec3& x, double radius, std::vector<CellShare>& out, ShareReach& reach);

// The positions a row keeps its shares for (the coupling's keep test): x - below < x' < x + above
// on every axis (ShareReach; the rounding of x -+ reach, half a step of x, lies far inside the
// reach's margin). none() holds nothing (a row not computed yet).
struct ShareBounds {
  Vec3 lo, hi;
  bool holds(const Vec3& x) const {  // & not &&: one branch for the six tests
    return (x.x > lo.x) & (x.x < hi.x) & (x.y > lo.y) & (x.y < hi.y) & (x.z > lo.z) & (x.z < hi.z);
  }
  static ShareBounds around(const Vec3& x, const ShareReach& r) { return {x - r.below, x + r.above}; }
  static ShareBounds none() { return {{1.0, 1.0, 1.0}, {-1.0, -1.0, -1.0}}; }
};

// Shares of every particle in compressed rows: the shares of particle r are
// share[offset[r] .. offset[r+1]).
struct ParticleCellShares {
  std::vector<std::size_t> offset;
  std::vector<CellShare> share;

  std::span<const CellShare> of(std::size_t r) const {
    return {share.data() + offset[r], offset[r + 1] - offset[r]};
  }
  std::size_t particles() const { return offset.empty() ? 0 : offset.size() - 1; }
};

// What is wrong with rows read from outside (a checkpoint): "" where offset starts at 0, rises by
// at least one share a row (every row holds at least its centre's cell; the padded loops below
// read a row's first share) and ends at the number of shares; otherwise which row and why.
std::string share_rows_problem(const ParticleCellShares& s);

// The loops over the rows, without a branch on each row's length. A row holds 1 to 8 shares
// (Table I: 1, 2, 3, 4 and more in 33, 44, 13, 8 and 2% of the rows, two neighbouring rows of a
// different length in 68%), so a loop over a row's shares ended in a mispredicted branch in most
// rows. Instead the first kPaddedShares terms of every row are taken whatever its length, those
// past its end as padded_share gives them: the row's last cell with no points, fraction 0, a term
// of +0 (a finite field stays the same bits: x + 0 = x; a NaN or an infinity in that cell is in
// the row's real term as well); only the rare longer rows loop on.
inline constexpr std::size_t kPaddedShares = 4;

// (Selects by arithmetic: GCC compiled `j < size ? s.points : 0` back into the branches.)
inline CellShare padded_share(const CellShare* row, std::size_t size, std::size_t j) {
  const std::size_t last = size - 1;
  const CellShare s = row[std::min(j, last)];
  const std::uint32_t keep = 0u - static_cast<std::uint32_t>(j < size);  // all bits, or none
  return {s.cell, s.points & keep};
}

// Where a scatter puts term j of a padded row: its cell, or, past the row's end, a spare slot of
// its own (spare + j, past the grid's cells), so the +0 terms do not chain adds on the row's last cell.
inline std::uint32_t padded_target(std::uint32_t cell, std::size_t size, std::size_t j, std::uint32_t spare) {
  const std::uint32_t keep = 0u - static_cast<std::uint32_t>(j < size);
  return (cell & keep) | ((spare + static_cast<std::uint32_t>(j)) & ~keep);
}

// Builds the shares of all particles (positions x, y, z; radii).
void compute_shares(const FluidGrid& g, std::span<const double> x, std::span<const double> y,
                    std::span<const double> z, std::span<const double> radius, ParticleCellShares& out);

// Solid volume per owned cell (packed order), from the shares and the particle volumes.
void solid_volume_per_cell(const ParticleCellShares& shares, std::span<const double> radius,
                           std::vector<double>& solid_volume);

// Convenience: solid volume fraction phi per cell (solid volume / cell volume), no clamping.
std::vector<double> solid_fraction_divided(const FluidGrid& g, std::span<const double> x, std::span<const double> y,
                                           std::span<const double> z, std::span<const double> radius);

}  // namespace slurry
