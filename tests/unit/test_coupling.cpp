// Unit tests of the fluid-particle coupling (src/slurry/coupling): void fraction by the divided
// approach, the momentum exchange, buoyancy, fluid rotation. Milliseconds each.
#include <gtest/gtest.h>
#include <limits>

#include <omp.h>

#include <algorithm>
#include <numeric>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <random>
#include <vector>

#include "slurry/core/error.hpp"
#include "slurry/coupling/drag.hpp"
#include "slurry/coupling/fluid_particle_coupling.hpp"
#include "slurry/coupling/coupling_lanes.hpp"
#include "slurry/coupling/fluid_stress_sampling.hpp"
#include "slurry/coupling/particle_chunks.hpp"
#include "slurry/coupling/prescribed_flow.hpp"
#include "slurry/interactions/pair_forces.hpp"
#include "slurry/coupling/void_fraction.hpp"
#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/particles/integrator.hpp"

namespace slurry {
namespace {

constexpr double kPi = std::numbers::pi;
double sphere_volume(double a) { return 4.0 / 3.0 * kPi * a * a * a; }

ParticleSet make_particles(const std::vector<Vec3>& x, const std::vector<double>& a, double density = 1e3) {
  ParticleSet p;
  p.resize(x.size());
  for (std::size_t r = 0; r < x.size(); ++r) {
    p.set_position(r, x[r]);
    p.radius[r] = a[r];
    p.inv_mass[r] = 1.0 / (density * sphere_volume(a[r]));
    p.inv_inertia[r] = 1.0 / (0.4 * density * sphere_volume(a[r]) * a[r] * a[r]);
    p.id[r] = static_cast<std::int64_t>(r);
  }
  return p;
}

std::vector<double> phi_of(const FluidGrid& g, const ParticleSet& p) {
  return solid_fraction_divided(g, p.x, p.y, p.z, p.radius);
}

// --- exact sphere-box intersection volume (reference for the divided approach) ------------
// Gauss-Legendre on sub-intervals split at every kink of the integrand, nested z -> x.
const std::array<double, 10> kGx = {-0.9739065285171717, -0.8650633666889845, -0.6794095682990244,
                                    -0.4333953941292472, -0.1488743389816312, 0.1488743389816312,
                                    0.4333953941292472,  0.6794095682990244,  0.8650633666889845,
                                    0.9739065285171717};
const std::array<double, 10> kGw = {0.0666713443086881, 0.1494513491505806, 0.2190863625159820,
                                    0.2692667193099963, 0.2955242247147529, 0.2955242247147529,
                                    0.2692667193099963, 0.2190863625159820, 0.1494513491505806,
                                    0.0666713443086881};

template <class F>
double integrate(F&& f, double lo, double hi, std::vector<double> cuts) {
  if (hi <= lo) return 0.0;
  cuts.push_back(lo);
  cuts.push_back(hi);
  std::sort(cuts.begin(), cuts.end());
  double s = 0.0;
  for (std::size_t m = 0; m + 1 < cuts.size(); ++m) {
    const double a = std::max(cuts[m], lo), b = std::min(cuts[m + 1], hi);
    if (b <= a) continue;
    // Sub-divide each smooth piece further (square-root end points converge slowly).
    const int pieces = 8;
    for (int q = 0; q < pieces; ++q) {
      const double a2 = a + (b - a) * q / pieces, b2 = a + (b - a) * (q + 1) / pieces;
      const double c = 0.5 * (a2 + b2), h = 0.5 * (b2 - a2);
      for (int n = 0; n < 10; ++n) s += kGw[n] * h * f(c + h * kGx[n]);
    }
  }
  return s;
}

// Volume of the sphere |x| <= R intersected with the box [lo, hi]: for each z the area of the
// disc (radius rho) inside the rectangle is integrated over x analytically (between its kinks the
// chord length is a constant plus 0, 1 or 2 times s(x) = sqrt(rho^2 - x^2), whose primitive is
// (x s + rho^2 asin(x/rho))/2); the area is then integrated over z by Gauss-Legendre between the
// heights where the circle meets a rectangle edge or corner.
double disc_rectangle_area(double rho, double x0, double x1, double y0, double y1) {
  const double r2 = rho * rho;
  auto S = [&](double x) {  // primitive of s(x)
    const double xc = std::clamp(x / rho, -1.0, 1.0);
    return 0.5 * (rho * xc * rho * std::sqrt(std::max(0.0, 1 - xc * xc)) + r2 * std::asin(xc));
  };
  std::vector<double> cuts = {std::max(x0, -rho), std::min(x1, rho)};
  if (cuts[1] <= cuts[0]) return 0.0;
  for (const double y : {y0, y1})
    if (r2 > y * y)
      for (const double x : {std::sqrt(r2 - y * y), -std::sqrt(r2 - y * y)})
        if (x > cuts[0] && x < cuts[1]) cuts.push_back(x);
  std::sort(cuts.begin(), cuts.end());
  double area = 0.0;
  for (std::size_t m = 0; m + 1 < cuts.size(); ++m) {
    const double a = cuts[m], b = cuts[m + 1];
    const double xm = 0.5 * (a + b), sm = std::sqrt(std::max(0.0, r2 - xm * xm));
    const double top = std::min(y1, sm), bottom = std::max(y0, -sm);
    if (top <= bottom) continue;
    // chord = top - bottom, each of which is a constant or +-s(x) on this piece.
    const double ns = (top == sm ? 1.0 : 0.0) + (bottom == -sm ? 1.0 : 0.0);
    const double c = (top == sm ? 0.0 : top) - (bottom == -sm ? 0.0 : bottom);
    area += c * (b - a) + ns * (S(b) - S(a));
  }
  return area;
}

double sphere_box_volume(double R, Vec3 lo, Vec3 hi) {
  auto area = [&](double z) {
    const double rho2 = R * R - z * z;
    return rho2 > 0 ? disc_rectangle_area(std::sqrt(rho2), lo.x, hi.x, lo.y, hi.y) : 0.0;
  };
  std::vector<double> cuts = {-R, R};
  for (const double x : {lo.x, hi.x, 0.0})
    for (const double y : {lo.y, hi.y, 0.0}) {
      const double c = x * x + y * y;
      if (c < R * R) {
        cuts.push_back(std::sqrt(R * R - c));
        cuts.push_back(-std::sqrt(R * R - c));
      }
    }
  return integrate(area, std::max(lo.z, -R), std::min(hi.z, R), cuts);
}

TEST(CouplingReference, SphereBoxVolumeIsExactForKnownCases) {
  const double R = 1.0;
  EXPECT_NEAR(sphere_box_volume(R, {-2, -2, -2}, {2, 2, 2}), 4.0 / 3.0 * kPi, 1e-9);
  EXPECT_NEAR(sphere_box_volume(R, {0, -2, -2}, {2, 2, 2}), 2.0 / 3.0 * kPi, 1e-9);
  EXPECT_NEAR(sphere_box_volume(R, {0, 0, 0}, {2, 2, 2}), 1.0 / 6.0 * kPi, 1e-9);
  // Spherical cap of height h = 0.5: pi h^2 (3R - h) / 3.
  EXPECT_NEAR(sphere_box_volume(R, {-2, -2, 0.5}, {2, 2, 2}), kPi * 0.25 * 2.5 / 3.0, 1e-9);
}

// --- divided approach ---------------------------------------------------------------------

TEST(DividedVoidFraction, PointsHaveTheDocumentedRadiiAndWeights) {
  const auto pts = divided_points(2.0);
  EXPECT_EQ(norm(pts[0]), 0.0);
  int inner = 0, outer = 0;
  Vec3 sum{};
  for (int m = 1; m < kDividedPoints; ++m) {
    const double r = norm(pts[m]);
    if (std::abs(r - 2.0 * kDividedInnerRadius) < 1e-12) ++inner;
    if (std::abs(r - 2.0 * kDividedOuterRadius) < 1e-12) ++outer;
    sum += pts[m];
  }
  EXPECT_EQ(inner, 14);
  EXPECT_EQ(outer, 14);
  EXPECT_LT(norm(sum), 1e-15);  // symmetric: the centre of volume stays at the centre
}

TEST(DividedVoidFraction, TotalSolidVolumeIsConserved) {
  // Particles everywhere: near the periodic faces, across them, touching and beyond the walls.
  const FluidGrid g({100e-6, 80e-6, 60e-6}, {5, 4, 3});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(-10e-6, 110e-6), uy(-5e-6, 85e-6), uz(0.0, 60e-6), ua(3e-6, 9e-6);
  std::vector<Vec3> x;
  std::vector<double> a;
  for (int r = 0; r < 500; ++r) {
    x.push_back({ux(rng), uy(rng), uz(rng)});
    a.push_back(ua(rng));
  }
  const ParticleSet p = make_particles(x, a);
  const std::vector<double> phi = phi_of(g, p);
  double v = 0, v_exact = 0;
  for (double f : phi) v += f * g.cell_volume();
  for (double r : a) v_exact += sphere_volume(r);
  EXPECT_NEAR(v / v_exact, 1.0, 1e-14);
  // The shares of each particle sum to 1 (multiples of 1/29).
  ParticleCellShares s;
  compute_shares(g, p.x, p.y, p.z, p.radius, s);
  for (std::size_t r = 0; r < p.size(); ++r) {
    double w = 0;
    for (const CellShare& c : s.of(r)) {
      w += c.fraction();
      EXPECT_NEAR(c.fraction() * 29.0, std::round(c.fraction() * 29.0), 1e-12);
    }
    EXPECT_NEAR(w, 1.0, 1e-14);
  }
}

// A share keeps its fraction as a count of points (8 bytes instead of 16): the fraction it gives
// must be the bits of points / 29, and reading a fraction back (checkpoints) must give the count
// for those bits only.
TEST(DividedVoidFraction, ShareFractionIsPointsOverTwentyNineAndReadsBack) {
  for (int k = 0; k <= kDividedPoints; ++k) {
    const double f = static_cast<double>(k) / kDividedPoints;
    const CellShare s{7u, static_cast<std::uint32_t>(k)};
    EXPECT_EQ(s.fraction(), f) << k;
    EXPECT_EQ(divided_points_of(f), k == 0 ? -1 : k) << k;
  }
  EXPECT_EQ(CellShare({0u, 29u}).fraction(), 1.0);
  for (double bad : {0.0, -1.0 / 29, 1.0 / 3, 0.5, 30.0 / 29, std::nextafter(2.0 / 29, 1.0),
                     std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
    EXPECT_EQ(divided_points_of(bad), -1) << bad;
  EXPECT_EQ(sizeof(CellShare), 8u);
}

TEST(DividedVoidFraction, ShareRowsFromOutsideMustEachHoldAShare) {
  // A checkpoint's rows: offsets from 0, rising by at least one share a row, ending at the number
  // of shares; anything else is refused with the row named (never read past the shares).
  ParticleCellShares s;
  EXPECT_EQ(share_rows_problem(s), "");
  s.offset = {0, 1, 3};
  s.share = {{0u, 29u}, {1u, 20u}, {2u, 9u}};
  EXPECT_EQ(share_rows_problem(s), "");
  ParticleCellShares empty_row = s;
  empty_row.offset = {0, 1, 1, 3};
  EXPECT_NE(share_rows_problem(empty_row).find("row 1 holds no share"), std::string::npos) << share_rows_problem(empty_row);
  ParticleCellShares falling = s;
  falling.offset = {0, 2, 1, 3};
  EXPECT_NE(share_rows_problem(falling).find("row 1"), std::string::npos);
  ParticleCellShares late = s;
  late.offset = {1, 2, 3};
  EXPECT_NE(share_rows_problem(late).find("offset[0] = 1"), std::string::npos);
  ParticleCellShares short_end = s;
  short_end.offset = {0, 1, 2};
  EXPECT_NE(share_rows_problem(short_end).find("last offset is 2"), std::string::npos);
  ParticleCellShares no_offsets = s;
  no_offsets.offset.clear();
  EXPECT_NE(share_rows_problem(no_offsets), "");
}

TEST(DividedVoidFraction, PaddedShareIsTheRowThenItsLastCellWithNoPoints) {
  // The branch-free loops (beta, buoyancy) take kPaddedShares terms of every row: the row's own
  // shares, then its last cell with fraction 0; a scatter sends those to spare slots of their own.
  const CellShare row[3] = {{11u, 20u}, {12u, 6u}, {13u, 3u}};
  for (std::size_t size = 1; size <= 3; ++size)
    for (std::size_t j = 0; j < kPaddedShares; ++j) {
      const CellShare s = padded_share(row, size, j);
      EXPECT_EQ(s.cell, row[std::min(j, size - 1)].cell) << size << " " << j;
      EXPECT_EQ(s.points, j < size ? row[j].points : 0u) << size << " " << j;
      EXPECT_EQ(s.fraction(), j < size ? row[j].fraction() : 0.0) << size << " " << j;
      EXPECT_EQ(padded_target(s.cell, size, j, 100u), j < size ? row[j].cell : 100u + static_cast<std::uint32_t>(j))
          << size << " " << j;
    }
}

TEST(DividedVoidFraction, ParticleDeepInsideACellGivesItAllItsVolume) {
  const FluidGrid g({60e-6, 60e-6, 60e-6}, {3, 3, 3});
  // Cell (1, 2, 0) spans [20, 40] x [40, 60] x [0, 20] um; a particle of 10 um radius at its centre
  // reaches 9.18 um with its outer points: all 29 inside.
  const ParticleSet p = make_particles({{30e-6, 50e-6, 10e-6}}, {10e-6});
  const std::vector<double> phi = phi_of(g, p);
  const std::size_t c = g.packed_index(1, 2, 0);
  for (std::size_t m = 0; m < phi.size(); ++m)
    EXPECT_EQ(phi[m], m == c ? sphere_volume(10e-6) / g.cell_volume() : 0.0) << m;
}

TEST(DividedVoidFraction, SharesWrapAcrossPeriodicFaces) {
  const FluidGrid g({60e-6, 60e-6, 60e-6}, {3, 3, 3});
  const double R = 8e-6;
  // Centre 1 um right of the x = 0 face, mid-cell in y and z: the points with offset x < -1 um
  // belong to the last cell in x (i = 2). Offsets < -1 um: 3 on each sphere (-axis, 4 diagonals
  // have x = -r/sqrt(3) = -2.9 / -4.2 um): 1 + 4 on each sphere = 10 points.
  const ParticleSet p = make_particles({{1e-6, 30e-6, 30e-6}}, {R});
  const std::vector<double> phi = phi_of(g, p);
  const double vp = sphere_volume(R), vc = g.cell_volume();
  EXPECT_NEAR(phi[g.packed_index(2, 1, 1)] * vc / vp, 10.0 / 29.0, 1e-14);
  EXPECT_NEAR(phi[g.packed_index(0, 1, 1)] * vc / vp, 19.0 / 29.0, 1e-14);
  // The mirror image across the face gives the mirrored shares (x -> L - x).
  const ParticleSet q = make_particles({{59e-6, 30e-6, 30e-6}}, {R});
  const std::vector<double> psi = phi_of(g, q);
  EXPECT_NEAR(psi[g.packed_index(0, 1, 1)] * vc / vp, 10.0 / 29.0, 1e-14);
  EXPECT_NEAR(psi[g.packed_index(2, 1, 1)] * vc / vp, 19.0 / 29.0, 1e-14);
  // Same in y, and a particle entirely outside [0, L) is wrapped in.
  const ParticleSet w = make_particles({{30e-6 + 120e-6, 1e-6 - 60e-6, 30e-6}}, {R});
  const std::vector<double> pw = phi_of(g, w);
  EXPECT_NEAR(pw[g.packed_index(1, 2, 1)] * vc / vp, 10.0 / 29.0, 1e-14);
  EXPECT_NEAR(pw[g.packed_index(1, 0, 1)] * vc / vp, 19.0 / 29.0, 1e-14);
}

TEST(DividedVoidFraction, PointsBeyondAWallGiveTheirShareToTheCentreCell) {
  const FluidGrid g({60e-6, 60e-6, 60e-6}, {3, 3, 3});
  const double R = 8e-6, vp = sphere_volume(R), vc = 8e-15;
  // Centre at z = 1 um above the bottom wall (an overlapping particle): 10 points lie below
  // z = 0 and go back to the centre's cell; none is lost.
  const ParticleSet p = make_particles({{30e-6, 30e-6, 1e-6}}, {R});
  const std::vector<double> phi = phi_of(g, p);
  EXPECT_NEAR(phi[g.packed_index(1, 1, 0)] * vc / vp, 1.0, 1e-14);
  // The same at the top wall, with the particle also straddling a periodic face in x: the
  // x-shares still wrap, only the z-beyond shares return to the centre cell.
  const ParticleSet q = make_particles({{1e-6, 30e-6, 59e-6}}, {R});
  const std::vector<double> psi = phi_of(g, q);
  double total = 0;
  for (double f : psi) total += f * vc / vp;
  EXPECT_NEAR(total, 1.0, 1e-14);
  // Points with x < 0 and z <= 60 um go to (2, 1, 2): -x axis (1 per sphere), diagonals with
  // -x and -z (2 per sphere): 6 points; diagonals (-x, +z) are beyond the wall -> centre cell.
  EXPECT_NEAR(psi[g.packed_index(2, 1, 2)] * vc / vp, 6.0 / 29.0, 1e-14);
  EXPECT_NEAR(psi[g.packed_index(0, 1, 2)] * vc / vp, 23.0 / 29.0, 1e-14);
}

bool same_shares(const std::vector<CellShare>& a, const std::vector<CellShare>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t m = 0; m < a.size(); ++m)
    if (a[m].cell != b[m].cell || a[m].points != b[m].points) return false;
  return true;
}

// The divided-shares tests' particles on the 60 x 45 x 90 um grid of 3 x 3 x 4 cells: radii small
// and larger than a cell; centres across periodic faces, on faces, touching and beyond the walls
// (draws three numbers from rng).
constexpr double kSharesTestRadii[] = {2e-6, 7e-6, 14e-6, 25e-6};
Vec3 shares_test_centre(int t, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(-70e-6, 130e-6), uy(-50e-6, 100e-6), uz(-5e-6, 95e-6);
  Vec3 x{ux(rng), uy(rng), uz(rng)};
  if (t % 7 == 0) x.x = 20e-6 * (t % 3);  // centre on a face
  if (t % 11 == 0) x.z = 0.0;
  if (t % 13 == 0) x.z = 90e-6;
  return x;
}

TEST(DividedVoidFraction, SharesEqualPointByPointBinning) {
  // divided_shares finds the cells per axis (a fast path for the coupling); it must give exactly
  // the shares of binning the 29 points one by one with containing_cell (same cells, same order,
  // same fractions): random particles, small and larger than a cell, across periodic faces, on
  // cell faces, touching and beyond the walls.
  const FluidGrid g({60e-6, 45e-6, 90e-6}, {3, 3, 4});
  std::mt19937_64 rng(7);
  int checked = 0;
  for (int t = 0; t < 4000; ++t) {
    const double R = kSharesTestRadii[t % 4];
    const Vec3 x = shares_test_centre(t, rng);
    std::vector<CellShare> fast;
    divided_shares(g, x, R, fast);
    // Reference: the definition, point by point.
    const double Lz = g.length(2);
    const Vec3 centre{x.x, x.y, std::clamp(x.z, 0.0, Lz)};
    const auto centre_cell = static_cast<std::uint32_t>(containing_cell(g, centre));
    std::vector<std::uint32_t> cells;
    std::vector<int> counts;
    for (const Vec3& o : divided_points(R)) {
      const Vec3 q = centre + o;
      const auto c = (q.z < 0.0 || q.z > Lz) ? centre_cell : static_cast<std::uint32_t>(containing_cell(g, q));
      const auto it = std::find(cells.begin(), cells.end(), c);
      if (it == cells.end()) {
        cells.push_back(c);
        counts.push_back(1);
      } else {
        ++counts[static_cast<std::size_t>(it - cells.begin())];
      }
    }
    ASSERT_EQ(fast.size(), cells.size()) << t;
    for (std::size_t m = 0; m < cells.size(); ++m) {
      EXPECT_EQ(fast[m].cell, cells[m]) << t;
      EXPECT_EQ(fast[m].fraction(), static_cast<double>(counts[m]) / kDividedPoints) << t;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 4000);
}

TEST(DividedVoidFraction, RandomBedMeanEqualsTheBoxVolumeFraction) {
  // A uniform random (overlapping) bed, centres in [a, Lz - a]: the cell mean equals the box phi
  // (conservation), and the interior cells, far from the depleted wall layers, average to the
  // phi of the accessible slab within the sampling error.
  const Vec3 L{200e-6, 200e-6, 200e-6};
  const FluidGrid g(L, {10, 10, 10});
  const double a = 5e-6;
  const int n = 6000;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(0, L.x), uy(0, L.y), uz(a, L.z - a);
  std::vector<Vec3> x;
  for (int r = 0; r < n; ++r) x.push_back({ux(rng), uy(rng), uz(rng)});
  const ParticleSet p = make_particles(x, std::vector<double>(n, a));
  const std::vector<double> phi = phi_of(g, p);
  double mean = 0;
  for (double f : phi) mean += f;
  mean /= static_cast<double>(phi.size());
  const double box_phi = n * sphere_volume(a) / (L.x * L.y * L.z);
  EXPECT_NEAR(mean / box_phi, 1.0, 1e-13);
  double interior = 0, interior2 = 0;
  int cells = 0;
  for (int k = 1; k < g.nz() - 1; ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const double f = phi[g.packed_index(i, j, k)];
        interior += f;
        interior2 += f * f;
        ++cells;
      }
  interior /= cells;
  const double sd = std::sqrt(interior2 / cells - interior * interior);
  const double slab_phi = n * sphere_volume(a) / (L.x * L.y * (L.z - 2 * a));
  EXPECT_NEAR(interior, slab_phi, 4.0 * sd / std::sqrt(cells));
  std::printf("[random bed] box phi %.5f, cell mean %.5f, interior mean %.5f (slab %.5f), cell sd %.4f\n", box_phi,
              mean, interior, slab_phi, sd);
}

// Approximation quality against the exact sphere-cell intersection volumes: one sphere at many
// random positions in a grid of cubic cells of side h, for the two ratios a/h of this project
// (Table I grid: a/h = 0.15-0.23; Fig. 3 grid: a/h = 0.5-0.7).
struct DividedError {
  double max_abs;          // max over cells |V_divided - V_exact| / V_p
  double misplaced;        // mean over positions of (1/2) sum_cells |V_divided - V_exact| / V_p
  double misplaced_centre; // the same for "all the volume in the centre's cell"
};

DividedError divided_error(double a_over_h, int samples) {
  const double h = 10e-6, a = a_over_h * h;
  const FluidGrid g({5 * h, 5 * h, 5 * h}, {5, 5, 5});
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(2 * h, 3 * h);  // centre in the middle cell: no wall
  DividedError e{0, 0, 0};
  for (int s = 0; s < samples; ++s) {
    const Vec3 c{u(rng), u(rng), u(rng)};
    const ParticleSet p = make_particles({c}, {a});
    const std::vector<double> phi = phi_of(g, p);
    const std::size_t centre = containing_cell(g, c);
    for (int k = 1; k < 4; ++k)
      for (int j = 1; j < 4; ++j)
        for (int i = 1; i < 4; ++i) {
          const Vec3 lo{i * h - c.x, j * h - c.y, k * h - c.z};
          const Vec3 hi{lo.x + h, lo.y + h, lo.z + h};
          const double exact = sphere_box_volume(a, lo, hi) / sphere_volume(a);
          const double div = phi[g.packed_index(i, j, k)] * g.cell_volume() / sphere_volume(a);
          e.max_abs = std::max(e.max_abs, std::abs(div - exact));
          e.misplaced += 0.5 * std::abs(div - exact);
          e.misplaced_centre += 0.5 * std::abs((g.packed_index(i, j, k) == centre ? 1.0 : 0.0) - exact);
        }
  }
  e.misplaced /= samples;
  e.misplaced_centre /= samples;
  return e;
}

TEST(DividedVoidFraction, ApproximatesExactSphereCellVolumes) {
  // A cell receives a multiple of 1/29 of the particle, so a cell face passing just beside the
  // centre point misplaces up to |10/29 - 1/2| = 0.155 V_p (a half-space holds 10 or 19 of the
  // 29 points while the exact split is 1/2); corners add a little. Measured (300 random positions
  // per ratio, docs/physics_coupling.md): max per cell 0.169 and 0.170 V_p; misplaced volume
  // per particle 0.040 V_p (a/h = 0.2) and 0.104 V_p (a/h = 0.6), against 0.20 and 0.54 V_p for
  // the centre-cell method. Bounds: no cell off by more than 5 of the 29 points, and the divided
  // approach misplaces less than half of what the centre-cell method does.
  for (const double r : {0.2, 0.6}) {
    const DividedError e = divided_error(r, 300);
    std::printf("[divided vs exact] a/h = %.1f: max |error| per cell %.4f V_p; misplaced %.4f V_p "
                "(centre-cell method %.4f V_p)\n", r, e.max_abs, e.misplaced, e.misplaced_centre);
    EXPECT_LT(e.max_abs, 5.0 / 29.0) << r;
    EXPECT_LT(e.misplaced, 0.5 * e.misplaced_centre) << r;
  }
}

// --- momentum exchange ----------------------------------------------------------------------

FluidParams small_fluid(std::array<int, 3> cells, Vec3 size, Vec3 U = {0, 0, 0}) {
  FluidParams f;
  f.cells = cells;
  f.box_size = size;
  f.top_wall_velocity = U;
  f.viscosity = 1e-3;
  f.density = 1e3;
  return f;
}

ParticleSet random_suspension(const Vec3& L, int n, std::uint64_t seed, double velocity_scale) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, L.x), uy(0, L.y), uz(0, 1), uv(-1, 1);
  std::vector<Vec3> x;
  std::vector<double> a;
  for (int r = 0; r < n; ++r) {
    const double ar = (r % 2) ? 7e-6 : 5e-6;  // bidisperse: beta depends on a
    x.push_back({ux(rng), uy(rng), ar + (L.z - 2 * ar) * uz(rng)});
    a.push_back(ar);
  }
  ParticleSet p = make_particles(x, a);
  for (std::size_t r = 0; r < p.size(); ++r)
    p.set_velocity(r, velocity_scale * Vec3{uv(rng), uv(rng), uv(rng)});
  return p;
}

// A simple-shear fluid (top wall velocity U) on a small grid, n random particles in it
// (random_suspension), and their coupling: the set-up of several coupling tests.
struct ShearedSuspension {
  FluidSolver fluid;
  ParticleSet p;
  FluidParticleCoupling c;
  ShearedSuspension(const Vec3& L, std::array<int, 3> cells, Vec3 U, int n, std::uint64_t seed, double velocity_scale)
      : fluid(small_fluid(cells, L, U)), p(random_suspension(L, n, seed, velocity_scale)), c(fluid.grid(), fluid.params()) {
    fluid.initialise_simple_shear();
  }
};

// The fluid solver's own drag on its faces (fluid_solver.cpp: n beta_f (u_f - u_p,f), arithmetic
// face means) and body force (face means), summed over the faces it solves, from the fields it
// stores: an independent evaluation of what the fluid receives.
Vec3 fluid_received(const FluidSolver& s) {
  const FluidGrid& g = s.grid();
  const FluidFields& f = s.fields();
  double out[3] = {0, 0, 0};
  for (int d = 0; d < 2; ++d)
    for (int k = 0; k < g.nz(); ++k)
      for (int j = 0; j < g.ny(); ++j)
        for (int i = 0; i < g.nx(); ++i) {
          const int il = d == 0 ? (i + g.nx() - 1) % g.nx() : i, jl = d == 1 ? (j + g.ny() - 1) % g.ny() : j;
          const std::size_t P = g.index(i, j, k), L = g.index(il, jl, k);
          const double nb = 0.5 * (f.drag_coefficient[P] + f.drag_coefficient[L]);
          const double up = 0.5 * (f.solid_velocity[d][P] + f.solid_velocity[d][L]);
          const double fb = 0.5 * (f.body_force[d][P] + f.body_force[d][L]);
          out[d] += g.cell_volume() * (fb - nb * (f.velocity[d][P] - up));
        }
  return {out[0], out[1], 0.0};
}

TEST(CouplingExchange, FluidParticleMomentumExchangeSumsToZero) {
  const Vec3 L{120e-6, 90e-6, 150e-6};
  FluidSolver fluid(small_fluid({4, 3, 5}, L, {0.01, 0.002, 0}));
  // A non-trivial fluid velocity field, so that interpolation to the particles differs from the
  // cell values.
  fluid.set_velocity_field([&](const Vec3& x) {
    return Vec3{0.01 * x.z / L.z + 1e-3 * std::sin(2 * kPi * x.y / L.y), 2e-3 * std::cos(2 * kPi * x.x / L.x),
                1e-3 * std::sin(2 * kPi * x.x / L.x) * std::sin(kPi * x.z / L.z)};
  });
  ParticleSet p = random_suspension(L, 300, 5, 3e-3);
  FluidParticleCoupling c(fluid.grid(), fluid.params());
  c.to_fluid(p, fluid);  // no DEM step yet: instantaneous drag
  const CouplingExchange& e = c.last_exchange();
  const double scale = norm(e.particle_drag);
  ASSERT_GT(scale, 0);
  EXPECT_LT(c.exchange_residual(), 1e-13 * scale);
  // Independently, from the solver's stored fields: x and y (the periodic directions, where the
  // solver's face sums are conservative) equal minus the particle drag.
  const Vec3 recv = fluid_received(fluid);
  EXPECT_LT(std::abs(recv.x + e.particle_drag.x), 1e-12 * scale);
  EXPECT_LT(std::abs(recv.y + e.particle_drag.y), 1e-12 * scale);
  // Sum of n beta V over cells = sum of beta_r (Eq. 24 from Eq. 19).
  double nbv = 0, b = 0;
  for (double v : c.drag_coefficient()) nbv += v * fluid.grid().cell_volume();
  for (double v : c.particle_drag_coefficient()) b += v;
  EXPECT_NEAR(nbv / b, 1.0, 1e-13);

  // DEM steps with changing particle velocities, a fluid step in between: the next hand-over is
  // the interval mean of exactly what add_to_particles gave.
  fluid.step(1e-6);
  Vec3 given{};
  const int steps = 7;
  for (int s = 0; s < steps; ++s) {
    for (std::size_t r = 0; r < p.size(); ++r) p.vx[r] += 1e-4 * (s + 1) * (static_cast<double>(r % 3) - 1.0);
    given += c.add_to_particles(p, fluid, false);
  }
  c.to_fluid(p, fluid);
  EXPECT_EQ(c.last_exchange().steps, static_cast<std::size_t>(steps));
  EXPECT_LT(norm(c.last_exchange().particle_drag - given / steps), 1e-13 * norm(given / steps));
  EXPECT_LT(c.exchange_residual(), 1e-13 * norm(given / steps));
  const Vec3 recv2 = fluid_received(fluid);
  EXPECT_LT(std::abs(recv2.x + given.x / steps), 1e-12 * norm(given / steps));
  EXPECT_LT(std::abs(recv2.y + given.y / steps), 1e-12 * norm(given / steps));
}

TEST(CouplingExchange, ReSortingParticlesBetweenCouplingsChangesNothing) {
  const Vec3 L{120e-6, 90e-6, 150e-6};
  FluidSolver fa(small_fluid({4, 3, 5}, L, {0.01, 0, 0})), fb(small_fluid({4, 3, 5}, L, {0.01, 0, 0}));
  fa.initialise_simple_shear();
  fb.initialise_simple_shear();
  ParticleSet p = random_suspension(L, 50, 9, 1e-3), q = p;
  FluidParticleCoupling ca(fa.grid(), fa.params()), cb(fb.grid(), fb.params());
  ca.to_fluid(p, fa);
  cb.to_fluid(q, fb);
  fa.step(1e-6);
  fb.step(1e-6);
  // Reverse q's order (as a neighbour-list rebuild would re-sort it).
  ParticleSet rq = q;
  const std::size_t n = q.size();
  for (auto* v : rq.double_arrays()) std::reverse(v->begin(), v->end());
  std::reverse(rq.id.begin(), rq.id.end());
  std::reverse(rq.species.begin(), rq.species.end());
  const Vec3 ta = ca.add_to_particles(p, fa, true);
  const Vec3 tb = cb.add_to_particles(rq, fb, true);
  EXPECT_LT(norm(ta - tb), 1e-15 * norm(ta));
  for (std::size_t r = 0; r < n; ++r) {
    EXPECT_EQ(p.fx[r], rq.fx[n - 1 - r]);
    EXPECT_EQ(p.fz[r], rq.fz[n - 1 - r]);
    EXPECT_EQ(p.ty[r], rq.ty[n - 1 - r]);
  }
  ca.to_fluid(p, fa);
  cb.to_fluid(rq, fb);
  EXPECT_LT(norm(ca.last_exchange().particle_drag - cb.last_exchange().particle_drag), 1e-15 * norm(ta));
}

TEST(DividedVoidFraction, SlackPerAxisKeepsTheShares) {
  // Any move with |d_e| < slack_e (divided_shares_slack) along every axis must leave the shares
  // unchanged (same cells, same order, same fractions). Random particles,
  // small and larger than a cell, across periodic faces, on faces, touching and beyond the walls.
  const FluidGrid g({60e-6, 45e-6, 90e-6}, {3, 3, 4});
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u1(-1.0, 1.0);
  int positive = 0, moves = 0;
  double largest_axis_gain = 0;  // slack_e over the smallest of the three
  for (int t = 0; t < 4000; ++t) {
    const double R = kSharesTestRadii[t % 4];
    const Vec3 x = shares_test_centre(t, rng);
    std::vector<CellShare> plain;
    divided_shares(g, x, R, plain);
    const Vec3 slack = divided_shares_slack(g, x, R);
    ASSERT_GE(std::min({slack.x, slack.y, slack.z}), 0.0) << t;
    if (!(x.z >= 0.0 && x.z <= g.length(2))) {
      EXPECT_EQ(slack.x + slack.y + slack.z, 0.0) << t;  // beyond a wall: no bound kept
      continue;
    }
    if (std::min({slack.x, slack.y, slack.z}) > 0) ++positive;
    const double smallest = std::min({slack.x, slack.y, slack.z});
    if (smallest > 0) largest_axis_gain = std::max(largest_axis_gain, std::max({slack.x, slack.y, slack.z}) / smallest);
    for (int k = 0; k < 8; ++k) {  // moves inside the box of the slacks, some to its corners
      const double f = k < 4 ? 0.999999 : 1.0;
      const Vec3 d{f * slack.x * (k % 2 ? 1.0 : -1.0) * (k < 4 ? 1.0 : std::abs(u1(rng))),
                   f * slack.y * (k % 4 < 2 ? 1.0 : -1.0) * (k < 4 ? 1.0 : std::abs(u1(rng))),
                   f * slack.z * u1(rng)};
      std::vector<CellShare> moved;
      divided_shares(g, x + d, R, moved);
      ASSERT_TRUE(same_shares(plain, moved)) << t << " move " << k;
      ++moves;
    }
  }
  EXPECT_GT(positive, 2000);  // most particles keep a bound (2,622 of 4,000 here): the test moves them
  EXPECT_GT(largest_axis_gain, 10.0);  // per axis, not one bound for all three
  EXPECT_GT(moves, 20000);
}

TEST(DividedVoidFraction, ReachPerSideKeepsTheSharesAndHoldsTheSlackBox) {
  // divided_shares(..., reach) finds, per axis and side, how far the particle can move before a
  // point crosses a face; it must equal divided_shares_reach to the bit, contain the symmetric
  // slack's box (each side at least the slack), and any move inside it must leave the shares
  // unchanged. The same particles as the slack test: small and larger than a cell, across
  // periodic faces, on faces, touching and beyond the walls.
  const FluidGrid g({60e-6, 45e-6, 90e-6}, {3, 3, 4});
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u1(0.0, 1.0);
  int moves = 0, beyond_slack = 0;
  for (int t = 0; t < 4000; ++t) {
    const double R = kSharesTestRadii[t % 4];
    const Vec3 x = shares_test_centre(t, rng);
    std::vector<CellShare> plain, fused;
    ShareReach reach{{-1, -1, -1}, {-1, -1, -1}};
    divided_shares(g, x, R, plain);
    divided_shares(g, x, R, fused, reach);
    ASSERT_TRUE(same_shares(plain, fused)) << t;
    const ShareReach ref = divided_shares_reach(g, x, R);
    const Vec3 slack = divided_shares_slack(g, x, R);
    const double got[6] = {reach.below.x, reach.below.y, reach.below.z, reach.above.x, reach.above.y, reach.above.z};
    const double want[6] = {ref.below.x, ref.below.y, ref.below.z, ref.above.x, ref.above.y, ref.above.z};
    const double sl[3] = {slack.x, slack.y, slack.z};
    for (int m = 0; m < 6; ++m) {
      ASSERT_EQ(got[m], want[m]) << t << " " << m;
      ASSERT_GE(got[m], sl[m % 3]) << t << " " << m;  // never less than the symmetric slack
    }
    if (!(x.z >= 0.0 && x.z <= g.length(2))) {
      for (double v : got) EXPECT_EQ(v, 0.0) << t;  // beyond a wall: no bound kept
      continue;
    }
    const ShareBounds box = ShareBounds::around(x, reach);
    for (int k = 0; k < 8; ++k) {  // moves inside the reach, some to its corners
      const double f = k < 4 ? 0.999999 : u1(rng);
      const Vec3 d{f * (k % 2 ? reach.above.x : -reach.below.x), f * (k % 4 < 2 ? reach.above.y : -reach.below.y),
                   f * (k < 4 ? (k % 2 ? reach.above.z : -reach.below.z) : (u1(rng) - 0.5) * 2 * reach.above.z)};
      if (!box.holds(x + d)) continue;
      std::vector<CellShare> moved;
      divided_shares(g, x + d, R, moved);
      ASSERT_TRUE(same_shares(plain, moved)) << t << " move " << k;
      ++moves;
      beyond_slack += std::abs(d.x) >= slack.x || std::abs(d.y) >= slack.y || std::abs(d.z) >= slack.z;
    }
  }
  EXPECT_GT(moves, 15000);
  EXPECT_GT(beyond_slack, 5000);  // moves the symmetric slack would have recomputed
  EXPECT_FALSE(ShareBounds::none().holds({0.0, 0.0, 0.0}));
}

TEST(CouplingExchange, SharesKeptBetweenCouplingsEqualRecomputedShares) {
  // to_fluid keeps a particle's shares while it cannot have moved a point across a face
  // (divided_shares_reach); they must equal the shares computed afresh, coupling after coupling,
  // with particles moving slowly (rows kept), fast (rows recomputed), wrapped and re-sorted.
  const Vec3 L{120e-6, 90e-6, 150e-6};
  ShearedSuspension set(L, {4, 3, 5}, {0.01, 0, 0}, 200, 11, 1e-3);
  FluidSolver& fluid = set.fluid;
  ParticleSet& p = set.p;
  FluidParticleCoupling& c = set.c;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> step(0.0, 1.0);
  const Box box = [&] {
    Box b;
    b.set_size(L);
    return b;
  }();
  for (int k = 0; k < 40; ++k) {
    const double scale = k % 5 == 4 ? 3e-6 : 3e-8;  // mostly slow, sometimes a jump
    for (std::size_t r = 0; r < p.size(); ++r) {
      p.x[r] += scale * step(rng);
      p.y[r] += scale * step(rng);
      p.z[r] = std::clamp(p.z[r] + scale * step(rng), p.radius[r], L.z - p.radius[r]);
    }
    wrap_into_box(p, box);
    if (k % 7 == 3) {  // re-sort, as a neighbour rebuild does
      for (auto* v : p.double_arrays()) std::reverse(v->begin(), v->end());
      std::reverse(p.id.begin(), p.id.end());
      std::reverse(p.species.begin(), p.species.end());
    }
    c.to_fluid(p, fluid);
    ParticleCellShares fresh;
    compute_shares(fluid.grid(), p.x, p.y, p.z, p.radius, fresh);
    ASSERT_EQ(c.shares().offset, fresh.offset) << k;
    for (std::size_t m = 0; m < fresh.share.size(); ++m) {
      ASSERT_EQ(c.shares().share[m].cell, fresh.share[m].cell) << k;
      ASSERT_EQ(c.shares().share[m].points, fresh.share[m].points) << k;
    }
  }
}

TEST(CouplingExchange, ToFluidGivesTheSameBitsOnAnyTeam) {
  // to_fluid sums its cells in fixed chunks of rows (coupling/particle_chunks.hpp): 1, 2 and 3
  // threads must hand the fluid the same fields and the particles the same beta, to the bit,
  // over four couplings with drag intervals between them (moving particles, sorted by z). The
  // solid volume per cell also matches an independent serial sum over compute_shares.
  const Vec3 L{240e-6, 200e-6, 300e-6};
  struct Result {
    std::vector<double> solid, eps, n_beta, beta;
    std::vector<Vec3> u_p, body_force;
    Vec3 particle_drag, fluid_drag;
  };
  auto run = [&](int team) {
    omp_set_num_threads(team);
    FluidSolver fluid(small_fluid({8, 6, 10}, L, {0.01, 0.002, 0}));
    fluid.initialise_simple_shear();
    ParticleSet p = random_suspension(L, 20000, 23, 2e-3);
    // Sorted by z, as a neighbour build leaves them: each chunk a slab of cells.
    std::vector<std::size_t> order(p.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.z[a] < p.z[b]; });
    for (auto* v : p.double_arrays()) {
      ParticleArray w(v->size());
      for (std::size_t r = 0; r < order.size(); ++r) w[r] = (*v)[order[r]];
      *v = w;
    }
    FluidParticleCoupling c(fluid.grid(), fluid.params());
    for (int k = 0; k < 3; ++k) {
      c.to_fluid(p, fluid);
      for (int s = 0; s < 4; ++s) {
        for (auto* f : {&p.fx, &p.fy, &p.fz}) std::fill(f->begin(), f->end(), 0.0);
        c.add_to_particles(p, fluid, false, false);
        for (std::size_t r = 0; r < p.size(); ++r) p.x[r] += 1e-9 * (static_cast<double>(r % 7) - 3.0);
      }
    }
    c.to_fluid(p, fluid);  // the fourth, at the positions compared below
    Result out;
    out.solid.assign(c.solid_volume().begin(), c.solid_volume().end());
    out.eps.assign(c.void_fraction().begin(), c.void_fraction().end());
    out.n_beta.assign(c.drag_coefficient().begin(), c.drag_coefficient().end());
    out.beta.assign(c.particle_drag_coefficient().begin(), c.particle_drag_coefficient().end());
    out.u_p.assign(c.solid_velocity().begin(), c.solid_velocity().end());
    out.body_force.assign(c.body_force().begin(), c.body_force().end());
    out.particle_drag = c.last_exchange().particle_drag;
    out.fluid_drag = c.last_exchange().fluid_drag;
    // An independent serial sum of the solid volume at the shares' positions.
    ParticleCellShares fresh;
    compute_shares(fluid.grid(), p.x, p.y, p.z, p.radius, fresh);
    std::vector<double> serial(fluid.grid().owned_cells(), 0.0);
    solid_volume_per_cell(fresh, p.radius, serial);
    double worst = 0, scale = 0;
    for (std::size_t q = 0; q < serial.size(); ++q) {
      worst = std::max(worst, std::abs(serial[q] - out.solid[q]));
      scale = std::max(scale, serial[q]);
    }
    EXPECT_GT(scale, 0.0);
    EXPECT_LE(worst, 1e-14 * scale) << team;
    return out;
  };
  const int before = omp_get_max_threads();
  const Result one = run(1);
  for (int team : {2, 3}) {
    const Result r = run(team);
    EXPECT_EQ(r.solid, one.solid) << team;
    EXPECT_EQ(r.eps, one.eps) << team;
    EXPECT_EQ(r.n_beta, one.n_beta) << team;
    EXPECT_EQ(r.beta, one.beta) << team;
    for (std::size_t q = 0; q < one.u_p.size(); ++q) {
      ASSERT_EQ(r.u_p[q].x, one.u_p[q].x) << team << " cell " << q;
      ASSERT_EQ(r.u_p[q].z, one.u_p[q].z) << team << " cell " << q;
      ASSERT_EQ(r.body_force[q].x, one.body_force[q].x) << team << " cell " << q;
      ASSERT_EQ(r.body_force[q].y, one.body_force[q].y) << team << " cell " << q;
    }
    EXPECT_EQ(r.particle_drag.x, one.particle_drag.x) << team;
    EXPECT_EQ(r.fluid_drag.z, one.fluid_drag.z) << team;
  }
  omp_set_num_threads(before);
}

TEST(CouplingExchange, RowsFollowTheIdsDenseOrSparseAndRefuseUnknownOrRepeatedIds) {
  // After a re-sort the per-particle rows follow ParticleSet::id: through a table where the ids
  // are dense, a hash map where they are not; both give the same drag, and an id the last
  // coupling did not see, or a repeated id, is refused with the reason.
  const Vec3 L{120e-6, 90e-6, 150e-6};
  auto drag_after_resort = [&](std::int64_t id_stride) {
    FluidSolver fluid(small_fluid({4, 3, 5}, L, {0.01, 0, 0}));
    fluid.initialise_simple_shear();
    ParticleSet p = random_suspension(L, 300, 5, 1e-3);
    for (std::size_t r = 0; r < p.size(); ++r) p.id[r] = 7 + id_stride * static_cast<std::int64_t>(r);
    FluidParticleCoupling c(fluid.grid(), fluid.params());
    c.to_fluid(p, fluid);
    c.add_to_particles(p, fluid, false);
    for (auto* v : p.double_arrays()) std::reverse(v->begin(), v->end());
    std::reverse(p.id.begin(), p.id.end());
    std::vector<double> fx(p.size());
    for (auto* f : {&p.fx, &p.fy, &p.fz}) std::fill(f->begin(), f->end(), 0.0);
    c.add_to_particles(p, fluid, false);
    for (std::size_t r = 0; r < p.size(); ++r) fx[r] = p.fx[r];
    return fx;
  };
  const std::vector<double> dense = drag_after_resort(1), sparse = drag_after_resort(1000003);
  EXPECT_EQ(dense, sparse);
  EXPECT_NE(dense[0], 0.0);
  for (const std::int64_t stride : {1, 1000003}) {
    FluidSolver fluid(small_fluid({4, 3, 5}, L, {0.01, 0, 0}));
    fluid.initialise_simple_shear();
    ParticleSet p = random_suspension(L, 50, 5, 1e-3);
    for (std::size_t r = 0; r < p.size(); ++r) p.id[r] = stride * static_cast<std::int64_t>(r);
    FluidParticleCoupling c(fluid.grid(), fluid.params());
    c.to_fluid(p, fluid);
    ParticleSet q = p;
    q.id[3] = -5;  // never seen
    try {
      c.add_to_particles(q, fluid, false);
      ADD_FAILURE() << "an unknown id was accepted";
    } catch (const RuntimeFailure& e) {
      EXPECT_NE(std::string(e.what()).find("particle id -5 unknown"), std::string::npos) << e.what();
    }
    ParticleSet twice = p;
    twice.id[4] = twice.id[5];
    FluidParticleCoupling c2(fluid.grid(), fluid.params());
    c2.to_fluid(twice, fluid);
    std::swap(twice.id[0], twice.id[1]);  // a re-sort, so the rows must be followed
    EXPECT_THROW(c2.add_to_particles(twice, fluid, false), RuntimeFailure);
  }
}

TEST(FluidSampling, PackedFluidVelocityIsVelocityAtAtEveryWidth) {
  // sample_fluid_velocity (several particles per register) against FluidSolver::velocity_at on a
  // nonuniform field: every width the CPU has gives the scalar form's bits (lanes = 1, compiled
  // without fused multiply-adds as they are); velocity_at compiled here may fuse (--preset native),
  // so against it the bound is round-off. Centres inside, on faces, past the periodic faces (the
  // wrapped path), beyond the walls (clamped), and row ranges that leave a scalar tail.
  const Vec3 L{120e-6, 90e-6, 150e-6};
  FluidSolver fluid(small_fluid({4, 3, 5}, L, {0.01, 0.002, 0}));
  fluid.set_velocity_field([&](const Vec3& x) {
    return Vec3{0.01 * x.z / L.z + 0.003 * std::sin(7e4 * x.x + 2e4 * x.y), 0.002 * std::cos(5e4 * x.z + 3e4 * x.x),
                0.001 * std::sin(4e4 * x.y) * std::sin(M_PI * x.z / L.z)};
  });
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> ux(-0.2, 1.2), uz(-0.1, 1.1);
  const std::size_t n = 1003;
  std::vector<double> x(n), y(n), z(n);
  for (std::size_t r = 0; r < n; ++r) {
    const bool inside = r % 5 != 0;
    x[r] = (inside ? std::abs(ux(rng)) * 0.8 : ux(rng)) * L.x;
    y[r] = (inside ? std::abs(ux(rng)) * 0.8 : ux(rng)) * L.y;
    z[r] = uz(rng) * L.z;
    if (r % 17 == 0) x[r] = 30e-6;  // on a face
    if (r % 19 == 0) z[r] = 0.0;
    if (r % 23 == 0) z[r] = L.z;
  }
  std::vector<double> sx(n), sy(n), sz(n);
  sample_fluid_velocity(fluid, x.data(), y.data(), z.data(), 0, n, sx.data(), sy.data(), sz.data(), 1);
  for (std::size_t r = 0; r < n; ++r) {
    const Vec3 v = fluid.velocity_at({x[r], y[r], z[r]});
    ASSERT_NEAR(sx[r], v.x, 1e-15 * 0.02) << r;
    ASSERT_NEAR(sy[r], v.y, 1e-15 * 0.02) << r;
    ASSERT_NEAR(sz[r], v.z, 1e-15 * 0.02) << r;
  }
  int widths = 0;
  for (const int lanes : {2, 4, 8}) {
    if (!packed_pair_lanes_available(lanes)) continue;
    ++widths;
    for (const std::size_t lo : {std::size_t{0}, std::size_t{3}}) {
      std::vector<double> px(n, -1), py(n, -1), pz(n, -1);
      sample_fluid_velocity(fluid, x.data(), y.data(), z.data(), lo, n, px.data(), py.data(), pz.data(), lanes);
      for (std::size_t r = lo; r < n; ++r) {
        ASSERT_EQ(px[r], sx[r]) << lanes << " lanes, row " << r;
        ASSERT_EQ(py[r], sy[r]) << lanes << " lanes, row " << r;
        ASSERT_EQ(pz[r], sz[r]) << lanes << " lanes, row " << r;
      }
      for (std::size_t r = 0; r < lo; ++r) ASSERT_EQ(px[r], -1.0) << "row outside [lo, hi) written";
    }
  }
  EXPECT_GE(widths, 1);
  EXPECT_THROW(sample_fluid_velocity(fluid, x.data(), y.data(), z.data(), 0, n, sx.data(), sy.data(), sz.data(), 3),
               InputError);
}

TEST(DiFeliceDrag, FastMathFormWithinRoundOffOfLibmAndTheTableGivesItsBits) {
  // di_felice_beta takes its ln and exp from core/fast_math (under 1 ulp of libm's): against
  // Eqs. (20)-(23) written with std::pow and std::log10 it agrees to round-off over the range the
  // coupling meets (eps 0.1-1, slip 0 to 1 m/s, a 1-20 um). di_felice_table (several cells per
  // register) gives the scalar form's bits at every width, leaves the cells without solid alone.
  const double rho = 1e3, eta = 1e-3;
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const std::size_t n = 517;
  std::vector<double> slip(n), eps(n);
  std::vector<char> holds(n);
  double worst = 0;
  for (std::size_t c = 0; c < n; ++c) {
    slip[c] = c % 13 == 0 ? 0.0 : std::pow(10.0, -8.0 + 8.0 * u01(rng));
    eps[c] = 0.1 + 0.9 * u01(rng);
    holds[c] = c % 7 != 3;
    const double a = (1.0 + 19.0 * u01(rng)) * 1e-6;
    const double re = eps[c] * rho * slip[c] * 2.0 * a / eta;
    const double chi = re > 0 ? 3.7 - 0.65 * std::exp(-0.5 * std::pow(1.5 - std::log10(re), 2)) : 3.7;
    const double w_cd = 0.63 * 0.63 * slip[c] + 2.0 * 0.63 * 4.8 * std::sqrt(slip[c] * eta / (eps[c] * rho * 2.0 * a)) +
                        4.8 * 4.8 * eta / (eps[c] * rho * 2.0 * a);
    const double libm = M_PI * a * a * 0.5 * rho * w_cd * std::pow(eps[c], 2.0 - chi);
    worst = std::max(worst, std::abs(di_felice_beta(a, slip[c], eps[c], rho, eta) / libm - 1.0));
  }
  EXPECT_LT(worst, 1e-14);
  const double a = 7e-6;
  std::vector<double> scalar(n, -1.0);
  di_felice_table(a, slip.data(), eps.data(), holds.data(), n, rho, eta, scalar.data(), 1);
  for (std::size_t c = 0; c < n; ++c) {
    if (!holds[c]) {
      ASSERT_EQ(scalar[c], -1.0) << c;
      continue;
    }
    ASSERT_NEAR(scalar[c], di_felice_beta(a, slip[c], eps[c], rho, eta), 1e-15 * scalar[c]) << c;
  }
  for (const int lanes : {2, 4, 8}) {
    if (!packed_pair_lanes_available(lanes)) continue;
    std::vector<double> packed(n, -1.0);
    di_felice_table(a, slip.data(), eps.data(), holds.data(), n, rho, eta, packed.data(), lanes);
    for (std::size_t c = 0; c < n; ++c) ASSERT_EQ(packed[c], scalar[c]) << lanes << " lanes, cell " << c;
  }
}

TEST(CouplingExchange, BetaPerParticleIsTheDirectSumWhateverRadiiComeAndGo) {
  // beta_r = sum_c w_rc beta_c(a_r) (Eq. 22), beta_c(a) Di Felice's with the cell's eps and slip,
  // evaluated here directly per share; to_fluid tabulates beta_c(a) for the first four radii it
  // meets (kept from call to call, each row's slot found in the pass over the rows). Two radii,
  // then a third met later (added to the table), then six (two beyond the table: evaluated
  // directly), then the radii changed on the same rows: the same bits every time. A slot pointing
  // at another radius' table, or a table kept stale, fails it.
  const Vec3 L{240e-6, 200e-6, 300e-6};
  ShearedSuspension set(L, {8, 6, 10}, {0.01, 0.002, 0}, 9000, 41, 2e-3);
  FluidSolver& fluid = set.fluid;
  const FluidGrid& g = fluid.grid();
  ParticleSet& p = set.p;
  FluidParticleCoupling& c = set.c;
  // n beta per cell (Eq. 24) as to_fluid sums it: per chunk of rows (particle_chunks.hpp) in row
  // order, the chunks in order; a term scattered to the wrong cell fails it.
  std::vector<ParticleChunk> chunks;
  split_into_chunks(p.size(), chunks);
  ASSERT_GT(chunks.size(), 1u);
  auto check = [&](const char* what) {
    c.to_fluid(p, fluid);
    ParticleCellShares fresh;
    compute_shares(g, p.x, p.y, p.z, p.radius, fresh);
    const auto eps = c.void_fraction();
    const auto u_p = c.solid_velocity();
    const auto beta = c.particle_drag_coefficient();
    ASSERT_EQ(beta.size(), p.size()) << what;
    std::size_t wrong = 0, longer = 0;
    std::vector<double> n_beta(g.owned_cells(), 0.0), chunk_sum(g.owned_cells());
    for (const ParticleChunk& ch : chunks) {
      std::fill(chunk_sum.begin(), chunk_sum.end(), 0.0);
      for (std::size_t r = ch.begin; r < ch.end; ++r)
        for (const CellShare& s : fresh.of(r)) {
          const std::size_t k = s.cell / static_cast<std::uint32_t>(g.nx() * g.ny());
          const std::size_t j = s.cell / static_cast<std::uint32_t>(g.nx()) % static_cast<std::uint32_t>(g.ny());
          const Vec3 ue = fluid.cell_velocity(static_cast<int>(s.cell % static_cast<std::uint32_t>(g.nx())),
                                              static_cast<int>(j), static_cast<int>(k));
          chunk_sum[s.cell] += s.fraction() * di_felice_beta(p.radius[r], norm(ue - u_p[s.cell]), eps[s.cell],
                                                             fluid.params().density, fluid.params().viscosity);
        }
      for (std::size_t m = 0; m < n_beta.size(); ++m) n_beta[m] += chunk_sum[m];
    }
    std::size_t wrong_cells = 0;
    for (std::size_t m = 0; m < n_beta.size(); ++m)
      if (n_beta[m] / g.cell_volume() != c.drag_coefficient()[m]) ++wrong_cells;
    EXPECT_EQ(wrong_cells, 0u) << what;
    for (std::size_t r = 0; r < p.size(); ++r) {
      double b = 0;
      longer += fresh.of(r).size() > kPaddedShares;
      for (const CellShare& s : fresh.of(r)) {
        const int i = static_cast<int>(s.cell % static_cast<std::uint32_t>(g.nx()));
        const int j = static_cast<int>(s.cell / static_cast<std::uint32_t>(g.nx()) % static_cast<std::uint32_t>(g.ny()));
        const int k = static_cast<int>(s.cell / static_cast<std::uint32_t>(g.nx() * g.ny()));
        ASSERT_EQ(g.packed_index(i, j, k), s.cell);
        const double slip = norm(fluid.cell_velocity(i, j, k) - u_p[s.cell]);
        b += s.fraction() * di_felice_beta(p.radius[r], slip, eps[s.cell], fluid.params().density, fluid.params().viscosity);
      }
      if (b != beta[r]) ++wrong;
    }
    EXPECT_EQ(wrong, 0u) << what;
    EXPECT_GT(longer, 10u) << what << ": rows past the padded loop's kPaddedShares";
  };
  check("two radii");
  for (std::size_t r = 0; r < p.size(); r += 5) p.radius[r] = 6e-6;
  check("a third radius met later");
  const double six[] = {4e-6, 5e-6, 6e-6, 7e-6, 8e-6, 9e-6};
  for (std::size_t r = 0; r < p.size(); ++r) p.radius[r] = six[(r * 7) % 6];
  check("six radii");
  for (std::size_t r = 0; r < p.size(); ++r) p.radius[r] = six[(r * 5 + 3) % 6];
  check("six radii on other rows");
}

TEST(CouplingExchange, DragCoefficientPerCellIsDiFeliceWithTheCellSlip) {
  // One particle deep inside one cell: beta_r = beta(a, |u_e,c - u_p,c|, eps_c) and
  // n beta = beta_r / V_c; the drag is beta_r (u_e(x_r) - u_r).
  const Vec3 L{60e-6, 60e-6, 60e-6};
  FluidSolver fluid(small_fluid({3, 3, 3}, L, {0.02, 0, 0}));
  fluid.initialise_simple_shear();
  ParticleSet p = make_particles({{30e-6, 30e-6, 30e-6}}, {7e-6});
  p.set_velocity(0, {-0.01, 0.003, 0.002});
  FluidParticleCoupling c(fluid.grid(), fluid.params());
  c.to_fluid(p, fluid);
  const double vc = fluid.grid().cell_volume(), eps = 1 - sphere_volume(7e-6) / vc;
  const Vec3 ue = fluid.cell_velocity(1, 1, 1);
  const double beta = di_felice_beta(7e-6, norm(ue - p.velocity(0)), eps, 1e3, 1e-3);
  EXPECT_NEAR(c.particle_drag_coefficient()[0] / beta, 1.0, 1e-14);
  EXPECT_NEAR(c.drag_coefficient()[fluid.grid().packed_index(1, 1, 1)] * vc / beta, 1.0, 1e-14);
  EXPECT_NEAR(c.void_fraction()[fluid.grid().packed_index(1, 1, 1)], eps, 1e-15);
  const Vec3 f_expected = beta * (fluid.velocity_at(p.position(0)) - p.velocity(0));
  const Vec3 f = c.add_to_particles(p, fluid, false);
  EXPECT_LT(norm(f - f_expected), 1e-14 * norm(f_expected));
}

// --- prescribed flow: the drag law (fluid.drag) ----------------------------------------------

TEST(PrescribedFlowDrag, StokesIsSixPiEtaATimesTheSlipFromTheShearFlow) {
  // Lees-Edwards frame (z0 = Lz/2): u(z) = gamma-dot (z - z0) e_x. Two species, particles below,
  // at and above z0, each with its own velocity: f = 6 pi eta a (u(z) - v), bit for bit, with no
  // void-fraction factor (phi = 0.55 here) and whatever the slip.
  const double rate = 500, z0 = 88.7e-6, eta = 1.3e-3;
  const PrescribedShearFlow flow(rate, z0, 0.55, 1e3, eta, {0, 0, 0}, 1e3, DragLaw::Stokes);
  ASSERT_EQ(flow.drag_law(), DragLaw::Stokes);
  ParticleSet p = make_particles({{10e-6, 20e-6, 5e-6}, {50e-6, 60e-6, z0}, {90e-6, 100e-6, 170e-6}},
                                 {5e-6, 7e-6, 5e-6});
  p.set_velocity(0, {-0.03, 0.002, -0.001});
  p.set_velocity(1, {0.0, 0.0, 0.0});
  p.set_velocity(2, {0.2, -0.01, 0.5});
  std::vector<double> beta;
  flow.update_drag_coefficients(p, beta);
  ASSERT_EQ(beta.size(), 3u);
  std::vector<Vec3> expected;
  for (std::size_t r = 0; r < 3; ++r) {
    const double b = 6.0 * M_PI * eta * p.radius[r];
    EXPECT_EQ(beta[r], b) << r;
    EXPECT_EQ(beta[r], stokes_beta(p.radius[r], eta)) << r;
    const double u = rate * (p.z[r] - z0);
    expected.push_back({b * (u - p.vx[r]), b * (0.0 - p.vy[r]), b * (0.0 - p.vz[r])});
  }
  const Vec3 total = flow.add_forces(p, beta);
  Vec3 sum{0, 0, 0};
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_EQ(p.fx[r], expected[r].x) << r;
    EXPECT_EQ(p.fy[r], expected[r].y) << r;
    EXPECT_EQ(p.fz[r], expected[r].z) << r;
    sum = sum + expected[r];
  }
  EXPECT_LT(norm(total - sum), 1e-15 * norm(sum));
  EXPECT_EQ(drag_law_from_name("stokes"), DragLaw::Stokes);
  EXPECT_EQ(drag_law_from_name("di-felice"), DragLaw::DiFelice);
  EXPECT_THROW(drag_law_from_name("stoke"), InputError);
}

TEST(PrescribedFlowDrag, DiFeliceIsTheDefaultAndUnchanged) {
  // Without a drag law the flow is Di Felice's at the box's mean eps, from each particle's slip.
  const double rate = 500, eta = 1e-3, phi = 0.55;
  const PrescribedShearFlow flow(rate, 0.0, phi, 1e3, eta, {0, 0, 0}, 1e3);
  EXPECT_EQ(flow.drag_law(), DragLaw::DiFelice);
  ParticleSet p = make_particles({{10e-6, 20e-6, 30e-6}, {50e-6, 60e-6, 70e-6}}, {5e-6, 7e-6});
  p.set_velocity(0, {0.001, 0.002, -0.001});
  p.set_velocity(1, {0.05, 0.0, 0.0});
  std::vector<double> beta;
  flow.update_drag_coefficients(p, beta);
  for (std::size_t r = 0; r < 2; ++r) {
    const Vec3 slip{rate * p.z[r] - p.vx[r], -p.vy[r], -p.vz[r]};
    EXPECT_EQ(beta[r], di_felice_beta(p.radius[r], norm(slip), 1 - phi, 1e3, eta)) << r;
    // About 20x Stokes at phi = 0.55 (eps^-2.7 = 8.6 at zero slip, more at finite Re).
    EXPECT_GT(beta[r] / stokes_beta(p.radius[r], eta), 8.0) << r;
  }
}

// --- buoyancy and rotation ------------------------------------------------------------------

TEST(CouplingBuoyancy, HydrostaticFluidGivesArchimedesEverywhereIncludingWallCells) {
  const Vec3 L{90e-6, 90e-6, 120e-6};
  FluidParams prm = small_fluid({3, 3, 4}, L);
  prm.gravity = {0, 0, -9.81};
  FluidSolver fluid(prm);
  ParticleSet p = random_suspension(L, 60, 21, 0.0);  // at rest, nonuniform eps, wall cells too
  FluidParticleCoupling c(fluid.grid(), fluid.params());
  // The incremental projection relaxes to hydrostatics geometrically when dt is below the
  // viscous time rho h^2/eta (0.9 ms here); 150 steps of 0.1 ms converge to round-off.
  for (int s = 0; s < 150; ++s) {
    c.to_fluid(p, fluid);
    fluid.step(1e-4);
  }
  c.add_to_particles(p, fluid, false);
  double worst = 0;
  for (std::size_t r = 0; r < p.size(); ++r) {
    const Vec3 expected{0, 0, 1e3 * 9.81 * sphere_volume(p.radius[r])};  // -V_p grad p, grad p = rho g
    worst = std::max(worst, norm(c.particle_buoyancy(r) - expected) / norm(expected));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(CouplingBuoyancy, BuoyancyIsTheSumOverTheSharesOfTheStressDivergence) {
  // F_b = -V_p sum_c w_rc (div sigma)_c (Eq. 14's first term, the sampled effective stress
  // divergence), to the bit, on every row: rows of one to eight shares, in a sheared fluid whose
  // stress varies from cell to cell.
  ShearedSuspension set({240e-6, 200e-6, 300e-6}, {8, 6, 10}, {0.01, 0.002, 0}, 3000, 43, 2e-3);
  FluidSolver& fluid = set.fluid;
  ParticleSet& p = set.p;
  FluidParticleCoupling& c = set.c;
  for (int s = 0; s < 3; ++s) {
    c.to_fluid(p, fluid);
    fluid.step(1e-5);
  }
  c.add_to_particles(p, fluid, false);
  std::vector<Vec3> div;
  effective_stress_divergence(fluid, div);
  std::size_t wrong = 0, longer = 0, nonzero = 0;
  for (std::size_t r = 0; r < p.size(); ++r) {
    Vec3 d{};
    for (const CellShare& s : c.shares().of(r)) d += s.fraction() * div[s.cell];
    const Vec3 fb = -sphere_volume(p.radius[r]) * d;
    const Vec3 got = c.particle_buoyancy(r);
    if (got.x != fb.x || got.y != fb.y || got.z != fb.z) ++wrong;
    longer += c.shares().of(r).size() > kPaddedShares;
    nonzero += norm(fb) > 0;
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(longer, 5u);
  EXPECT_GT(nonzero, p.size() / 2);
}

TEST(CouplingRotation, FluidRotationOfSimpleShearIsHalfTheShearRate) {
  const Vec3 L{60e-6, 60e-6, 100e-6};
  const double U = 0.05, rate = U / L.z;
  FluidSolver fluid(small_fluid({3, 3, 5}, L, {U, 0, 0}));
  fluid.initialise_simple_shear();
  for (const double z : {0.0, 3e-6, 50e-6, 97e-6, 100e-6}) {
    const Vec3 w = fluid_rotation_at(fluid, {13e-6, 41e-6, z});
    EXPECT_NEAR(w.y, 0.5 * rate, 1e-9 * rate) << z;  // omega = (1/2) du/dz e_y
    EXPECT_NEAR(w.x, 0.0, 1e-9 * rate);
    EXPECT_NEAR(w.z, 0.0, 1e-9 * rate);
  }
  // Eq. (25) on a particle spinning at omega_r: l = 8 pi eta a^3 (omega_e - omega_r).
  ParticleSet p = make_particles({{30e-6, 30e-6, 50e-6}}, {5e-6});
  p.set_velocity(0, {U * 0.5, 0, 0});
  p.set_angular_velocity(0, {0.1 * rate, 0, 0});
  FluidParticleCoupling c(fluid.grid(), fluid.params());
  c.to_fluid(p, fluid);
  c.add_to_particles(p, fluid, true);
  const double k = 8 * kPi * 1e-3 * 125e-18;
  EXPECT_NEAR(p.tx[0], -k * 0.1 * rate, 1e-12 * k * rate);
  EXPECT_NEAR(p.ty[0], k * 0.5 * rate, 1e-9 * k * rate);
  EXPECT_NEAR(p.tz[0], 0.0, 1e-12 * k * rate);
}

}  // namespace
}  // namespace slurry
