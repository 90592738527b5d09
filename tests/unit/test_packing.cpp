// Unit tests of the initial packing generator (src/slurry/particles/packing.hpp): volume
// fraction and species shares as requested, no overlap above the bound (checked by brute force
// over all pairs and periodic images, and against the walls), reproducibility from the seed
// (also across OpenMP thread counts), random (not crystalline) structure, and refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "slurry/core/error.hpp"
#include "slurry/particles/packing.hpp"

namespace slurry {
namespace {

constexpr double kUm = 1e-6;

PackingRequest small_request(double phi, bool walls = true, Vec3 box = {40 * kUm, 40 * kUm, 40 * kUm}) {
  PackingRequest r;
  r.box = box;
  r.walls_z = walls;
  r.radii = {5 * kUm, 7 * kUm};
  r.volume_shares = {0.5, 0.5};
  r.volume_fraction = phi;
  r.seed = 7;
  return r;
}

double sphere_volume(double a) { return 4.0 / 3.0 * std::numbers::pi * a * a * a; }

// Largest overlap over all pairs (every periodic image within one box length) and the walls,
// relative to the smallest radius: O(N^2), independent of the generator's cell lists.
double brute_force_max_overlap(const PackingRequest& r, const Packing& p) {
  const double a_min = std::min(r.radii.front(), r.radii.back());
  const int nz = r.walls_z ? 0 : 1;
  double worst = 0;
  const std::size_t n = p.position.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec3 d0 = p.position[i] - p.position[j];
      for (int ix = -1; ix <= 1; ++ix)
        for (int iy = -1; iy <= 1; ++iy)
          for (int iz = -nz; iz <= nz; ++iz) {
            const Vec3 d = d0 + Vec3{ix * r.box.x, iy * r.box.y, iz * r.box.z};
            worst = std::max(worst, p.radius[i] + p.radius[j] - norm(d));
          }
    }
    if (r.walls_z) {
      worst = std::max(worst, p.radius[i] - p.position[i].z);
      worst = std::max(worst, p.position[i].z - (r.box.z - p.radius[i]));
    }
  }
  return worst / a_min;
}

void expect_inside_box(const PackingRequest& r, const Packing& p) {
  for (std::size_t i = 0; i < p.position.size(); ++i) {
    const Vec3& x = p.position[i];
    ASSERT_GE(x.x, 0.0);
    ASSERT_LT(x.x, r.box.x);
    ASSERT_GE(x.y, 0.0);
    ASSERT_LT(x.y, r.box.y);
    if (r.walls_z) {
      ASSERT_GE(x.z, p.radius[i]);
      ASSERT_LE(x.z, r.box.z - p.radius[i]);
    } else {
      ASSERT_GE(x.z, 0.0);
      ASSERT_LT(x.z, r.box.z);
    }
  }
}

// Mean local bond-orientational order q6 (Steinhardt, Nelson & Ronchetti 1983) over bonds
// shorter than 1.2 (a_i + a_j): about 0.35-0.4 in random packings, 0.5 and more in crystals.
double mean_local_q6(const PackingRequest& r, const Packing& p) {
  const std::size_t n = p.position.size();
  std::vector<std::complex<double>> q(n * 7);
  std::vector<int> bonds(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      Vec3 d = p.position[i] - p.position[j];
      d.x -= r.box.x * std::round(d.x / r.box.x);
      d.y -= r.box.y * std::round(d.y / r.box.y);
      if (!r.walls_z) d.z -= r.box.z * std::round(d.z / r.box.z);
      const double dist = norm(d);
      if (dist > 1.2 * (p.radius[i] + p.radius[j])) continue;
      const double theta = std::acos(d.z / dist), phi = std::atan2(d.y, d.x);
      for (int m = 0; m <= 6; ++m) {
        const std::complex<double> y = std::sph_legendre(6, m, theta) * std::polar(1.0, m * phi);
        q[i * 7 + m] += y;
        q[j * 7 + m] += (m % 2 ? -1.0 : 1.0) * y;  // the bond seen from j points the other way
      }
      ++bonds[i];
      ++bonds[j];
    }
  double sum = 0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (bonds[i] == 0) continue;
    double s = std::norm(q[i * 7]);
    for (int m = 1; m <= 6; ++m) s += 2 * std::norm(q[i * 7 + m]);
    sum += std::sqrt(4 * std::numbers::pi / 13 * s) / bonds[i];
    ++counted;
  }
  return sum / static_cast<double>(counted);
}

double expected_phi(const PackingRequest& r) {
  const auto counts = species_counts(r);
  double solid = 0;
  for (std::size_t s = 0; s < counts.size(); ++s)
    solid += static_cast<double>(counts[s]) * sphere_volume(r.radii[s]);
  return solid / (r.box.x * r.box.y * r.box.z);
}

TEST(Packing, SpeciesCountsOfTableI) {
  PackingRequest r;
  r.box = {0.23e-3, 0.23e-3, 1e-3};
  r.radii = {5e-6, 7e-6};
  r.volume_shares = {0.5, 0.5};
  r.volume_fraction = 0.55;
  const auto n = species_counts(r);
  ASSERT_EQ(n.size(), 2u);
  EXPECT_EQ(n[0], 27784u);
  EXPECT_EQ(n[1], 10125u);
}

TEST(Packing, ReachesTargetVolumeFractionWithoutOverlap) {
  const PackingRequest r = small_request(0.55);
  const Packing p = generate_packing(r);
  ASSERT_EQ(p.position.size(), p.radius.size());
  ASSERT_EQ(p.position.size(), p.species.size());
  double solid = 0;
  for (double a : p.radius) solid += sphere_volume(a);
  const double phi = solid / (r.box.x * r.box.y * r.box.z);
  EXPECT_NEAR(p.achieved_volume_fraction, expected_phi(r), 1e-12);
  EXPECT_NEAR(phi, p.achieved_volume_fraction, 1e-12);
  EXPECT_NEAR(phi, r.volume_fraction, 0.01 * r.volume_fraction);
  const double overlap = brute_force_max_overlap(r, p);
  EXPECT_LE(overlap, r.max_overlap);
  EXPECT_NEAR(p.max_overlap, overlap, 1e-9);  // the reported value is the true one
  expect_inside_box(r, p);
}

TEST(Packing, SpeciesAtTheirVolumeShares) {
  const PackingRequest r = small_request(0.58);
  const Packing p = generate_packing(r);
  const auto counts = species_counts(r);
  std::vector<std::size_t> seen(2, 0);
  std::vector<double> volume(2, 0.0);
  for (std::size_t i = 0; i < p.species.size(); ++i) {
    const auto s = static_cast<std::size_t>(p.species[i]);
    ASSERT_LT(s, 2u);
    EXPECT_EQ(p.radius[i], r.radii[s]);
    ++seen[s];
    volume[s] += sphere_volume(p.radius[i]);
  }
  const double box_volume = r.box.x * r.box.y * r.box.z;
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_EQ(seen[s], counts[s]);
    // Integer rounding: within half a particle of the requested share of the solid volume.
    const double target = r.volume_fraction * box_volume * r.volume_shares[s];
    EXPECT_LE(std::abs(volume[s] - target), 0.5 * sphere_volume(r.radii[s]) + 1e-30) << "species " << s;
  }
}

TEST(Packing, ReproducibleFromSeedAndDifferentAcrossSeeds) {
  PackingRequest r = small_request(0.58);
  const Packing a = generate_packing(r);
  const Packing b = generate_packing(r);
  ASSERT_EQ(a.position.size(), b.position.size());
  for (std::size_t i = 0; i < a.position.size(); ++i) {
    ASSERT_EQ(a.position[i].x, b.position[i].x);
    ASSERT_EQ(a.position[i].y, b.position[i].y);
    ASSERT_EQ(a.position[i].z, b.position[i].z);
    ASSERT_EQ(a.species[i], b.species[i]);
  }
  r.seed = 8;
  const Packing c = generate_packing(r);
  ASSERT_EQ(a.position.size(), c.position.size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.position.size(); ++i)
    same += (a.position[i].x == c.position[i].x && a.position[i].y == c.position[i].y) ? 1 : 0;
  EXPECT_EQ(same, 0u);
}

#ifdef _OPENMP
// Big enough (> 4096 particles) for the parallel loops to run.
TEST(Packing, IndependentOfThreadCount) {
  const PackingRequest r = small_request(0.45, true, {220 * kUm, 220 * kUm, 150 * kUm});
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Packing a = generate_packing(r);
  omp_set_num_threads(2);
  const Packing b = generate_packing(r);
  omp_set_num_threads(threads);
  ASSERT_GT(a.position.size(), 4096u);
  ASSERT_EQ(a.position.size(), b.position.size());
  for (std::size_t i = 0; i < a.position.size(); ++i) {
    ASSERT_EQ(a.position[i].x, b.position[i].x) << i;
    ASSERT_EQ(a.position[i].y, b.position[i].y) << i;
    ASSERT_EQ(a.position[i].z, b.position[i].z) << i;
  }
  EXPECT_LE(a.max_overlap, r.max_overlap);
}
#endif

// Walls cost density (about 0.3 diameters of packing per wall): a box 25 diameters tall.
TEST(Packing, ReachesPhi064WithWalls) {
  const PackingRequest r = small_request(0.64, true, {40 * kUm, 40 * kUm, 300 * kUm});
  const Packing p = generate_packing(r);
  EXPECT_NEAR(p.achieved_volume_fraction, 0.64, 0.01 * 0.64);
  EXPECT_LE(brute_force_max_overlap(r, p), r.max_overlap);
  expect_inside_box(r, p);
  EXPECT_LT(mean_local_q6(r, p), 0.45);  // amorphous
}

TEST(Packing, PeriodicInZ) {
  const PackingRequest r = small_request(0.62, false);
  const Packing p = generate_packing(r);
  EXPECT_NEAR(p.achieved_volume_fraction, expected_phi(r), 1e-12);
  EXPECT_NEAR(p.achieved_volume_fraction, r.volume_fraction, 0.01 * r.volume_fraction);
  EXPECT_LE(brute_force_max_overlap(r, p), r.max_overlap);
  expect_inside_box(r, p);
  // Particles cross z = 0 / Lz: some sit closer to those planes than their radius.
  std::size_t near_plane = 0;
  for (std::size_t i = 0; i < p.position.size(); ++i)
    near_plane += (p.position[i].z < p.radius[i] || p.position[i].z > r.box.z - p.radius[i]) ? 1 : 0;
  EXPECT_GT(near_plane, 0u);
}

TEST(Packing, OneSpecies) {
  PackingRequest r = small_request(0.55);
  r.radii = {6 * kUm};
  r.volume_shares = {1.0};
  const Packing p = generate_packing(r);
  EXPECT_NEAR(p.achieved_volume_fraction, expected_phi(r), 1e-12);
  EXPECT_LE(brute_force_max_overlap(r, p), r.max_overlap);
  for (int s : p.species) EXPECT_EQ(s, 0);
}

TEST(Packing, RandomNotCrystalline) {
  // The metric sees a crystal: an FCC lattice (4 x 4 x 4 cells) has q6 = 0.575.
  PackingRequest fcc_box = small_request(0.5, false, {4.0, 4.0, 4.0});
  Packing fcc;
  const double b = std::sqrt(2.0) / 2;  // nearest-neighbour distance 0.707 -> radius b/2
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        for (const Vec3 o : {Vec3{0, 0, 0}, Vec3{0.5, 0.5, 0}, Vec3{0.5, 0, 0.5}, Vec3{0, 0.5, 0.5}}) {
          fcc.position.push_back(Vec3{1.0 * i, 1.0 * j, 1.0 * k} + o);
          fcc.radius.push_back(b / 2);
        }
  EXPECT_GT(mean_local_q6(fcc_box, fcc), 0.55);

  const PackingRequest r = small_request(0.6, false, {60 * kUm, 60 * kUm, 60 * kUm});
  const Packing p = generate_packing(r);
  EXPECT_LT(mean_local_q6(r, p), 0.45);
}

TEST(Packing, ImpossibleVolumeFractionIsRefused) {
  const PackingRequest r = small_request(0.72);
  try {
    generate_packing(r);
    FAIL() << "phi = 0.72 should be refused";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "particles.volume_fraction");
    EXPECT_NE(std::string(e.what()).find("lower volume fraction"), std::string::npos) << e.what();
  }
}

TEST(Packing, NonsenseRequestsAreRefused) {
  auto key_of = [](const PackingRequest& r) -> std::string {
    try {
      generate_packing(r);
    } catch (const InputError& e) {
      return e.key();
    }
    return "";
  };
  PackingRequest r = small_request(0.5);
  r.radii = {5 * kUm, 6 * kUm, 7 * kUm};
  r.volume_shares = {0.3, 0.3, 0.4};
  EXPECT_EQ(key_of(r), "particles.radii");
  r = small_request(0.5);
  r.volume_shares = {0.5, 0.6};
  EXPECT_EQ(key_of(r), "particles.volume_shares");
  r = small_request(0.5, true, {20 * kUm, 40 * kUm, 40 * kUm});  // 20 um < 4 x 7 um
  EXPECT_EQ(key_of(r), "domain.size");
  r = small_request(0.0);
  EXPECT_EQ(key_of(r), "particles.volume_fraction");
  r = small_request(0.8);
  EXPECT_EQ(key_of(r), "particles.volume_fraction");
}

}  // namespace
}  // namespace slurry
