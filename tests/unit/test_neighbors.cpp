// Neighbour list: complete against brute force (periodic images included), and contact
// histories carried across rebuilds and re-sorting by global id.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "slurry/neighbors/neighbor_list.hpp"

using namespace slurry;

namespace {

ParticleSet random_particles(std::size_t n, const Box& box, std::uint64_t seed) {
  ParticleSet p;
  p.resize(n);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = u(rng) * box.L.x;
    p.y[i] = u(rng) * box.L.y;
    p.z[i] = 5e-6 + u(rng) * (box.L.z - 10e-6);
    p.radius[i] = 5e-6;
    p.id[i] = static_cast<std::int64_t>(i);
  }
  return p;
}

std::set<std::pair<std::int64_t, std::int64_t>> listed(const ParticleSet& p, const NeighborList& l) {
  std::set<std::pair<std::int64_t, std::int64_t>> s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = l.first[i]; k < l.first[i + 1]; ++k) s.insert({p.id[i], p.id[l.partner[k]]});
  return s;
}

}  // namespace

TEST(NeighborList, CompleteAgainstBruteForce) {
  for (bool le : {false, true}) {
    Box box;
    box.set_size({60e-6, 50e-6, 70e-6});
    box.lees_edwards = le;
    box.le_offset = le ? 17e-6 : 0;
    ParticleSet p = random_particles(300, box, 7);
    const double cut = 10.5e-6, skin = 0.5e-6;
    NeighborBuilder b;
    b.configure(box, cut, skin);
    NeighborList l;
    l.skin = skin;
    std::vector<std::uint32_t> order;
    std::vector<double> cut2{(cut + skin) * (cut + skin)};
    b.build(p, l, box, cut2, 1, order);
    std::set<std::pair<std::int64_t, std::int64_t>> brute;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = 0; j < p.size(); ++j) {
        if (p.id[j] <= p.id[i]) continue;
        int zs;
        if (norm(box.minimum_image(p.position(j) - p.position(i), zs)) < cut + skin) brute.insert({p.id[i], p.id[j]});
      }
    EXPECT_EQ(listed(p, l), brute) << (le ? "Lees-Edwards" : "walls");
    EXPECT_GT(brute.size(), 100u);
  }
}

TEST(NeighborList, HistoryFollowsThePairAcrossRebuilds) {
  Box box;
  box.set_size({60e-6, 60e-6, 60e-6});
  ParticleSet p = random_particles(200, box, 3);
  NeighborBuilder b;
  b.configure(box, 10.5e-6, 0.5e-6);
  NeighborList l;
  l.skin = 0.5e-6;
  std::vector<std::uint32_t> order;
  std::vector<double> cut2{11e-6 * 11e-6};
  b.build(p, l, box, cut2, 1, order);
  // Mark every listed pair with a history derived from its ids.
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = l.first[i]; k < l.first[i + 1]; ++k) {
      l.shear_x[k] = static_cast<double>(p.id[i]);
      l.shear_y[k] = static_cast<double>(p.id[l.partner[k]]);
      l.shear_z[k] = 1.0;
      l.touching[k] = 1;
    }
  // Shuffle storage order (as a rebuild after motion would), then rebuild.
  for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = std::fmod(p.x[i] + 1e-9 * static_cast<double>(i % 7), box.L.x);
  b.build(p, l, box, cut2, 1, order);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = l.first[i]; k < l.first[i + 1]; ++k) {
      EXPECT_EQ(l.shear_x[k], static_cast<double>(p.id[i]));
      EXPECT_EQ(l.shear_y[k], static_cast<double>(p.id[l.partner[k]]));
      ++checked;
    }
  EXPECT_GT(checked, 50u);
}
