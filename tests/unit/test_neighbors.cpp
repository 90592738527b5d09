// Neighbour list: complete against brute force (periodic images included), and contact
// histories carried across rebuilds and re-sorting by global id.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>
#include <set>

#include "slurry/neighbors/neighbor_list.hpp"
#include "slurry/particles/integrator.hpp"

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

// The sheared cell of the streaming tests below: 60 x 50 x 200 um (walls, or Lees-Edwards at the
// shear rate), cut-off 10.5 um, skin 0.5 um; build() wraps the particles and lists them at time t.
struct ShearedCell {
  Box box;
  NeighborBuilder builder;
  NeighborList list;
  std::vector<std::uint32_t> order;
  const double cut = 10.5e-6, skin = 0.5e-6;
  const std::vector<double> cut2{(cut + skin) * (cut + skin)};
  ShearedCell(bool lees_edwards, double rate) {
    box.set_size({60e-6, 50e-6, 200e-6});
    box.lees_edwards = lees_edwards;
    box.le_velocity = lees_edwards ? rate * box.L.z : 0.0;
    builder.configure(box, cut, skin);
    list.skin = skin;
    list.cutoff = cut + skin;
  }
  void build(ParticleSet& p, double t) {
    wrap_into_box(p, box);
    builder.build(p, list, box, cut2, 1, order);
    list.time0 = t;
  }
};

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

// Both ways of putting the histories back (NeighborBuilder::reattach_by_row for one rank with
// dense ids, the search through the kept pairs otherwise): every pair listed again gets its own
// history, the pairs no longer touching none, whether the ids are dense or sparse.
TEST(NeighborList, HistoryFollowsThePairAcrossRebuilds) {
  for (const std::int64_t id_step : {1, 1000}) {  // dense ids: the table; sparse: the search
    Box box;
    box.set_size({60e-6, 60e-6, 60e-6});
    ParticleSet p = random_particles(200, box, 3);
    for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = 5 + id_step * p.id[i];
    NeighborBuilder b;
    b.configure(box, 10.5e-6, 0.5e-6);
    NeighborList l;
    l.skin = 0.5e-6;
    std::vector<std::uint32_t> order;
    std::vector<double> cut2{11e-6 * 11e-6};
    b.build(p, l, box, cut2, 1, order);
    // Mark every other listed pair with a history derived from its ids; the others not touching.
    std::size_t marked = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (auto k = l.first[i]; k < l.first[i + 1]; ++k) {
        const bool touching = (p.id[i] + p.id[l.partner[k]]) % 2 == 0;
        l.shear_x[k] = touching ? static_cast<double>(p.id[i]) : 0.0;
        l.shear_y[k] = touching ? static_cast<double>(p.id[l.partner[k]]) : 0.0;
        l.shear_z[k] = touching ? 1.0 : 0.0;
        l.touching[k] = touching ? 1 : 0;
        marked += touching;
      }
    // Shuffle storage order (as a rebuild after motion would), then rebuild.
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = std::fmod(p.x[i] + 1e-9 * static_cast<double>(i % 7), box.L.x);
    b.build(p, l, box, cut2, 1, order);
    std::size_t checked = 0, touching_again = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (auto k = l.first[i]; k < l.first[i + 1]; ++k) {
        const bool touching = (p.id[i] + p.id[l.partner[k]]) % 2 == 0;
        EXPECT_EQ(l.touching[k], touching ? 1 : 0) << id_step;
        EXPECT_EQ(l.shear_x[k], touching ? static_cast<double>(p.id[i]) : 0.0) << id_step;
        EXPECT_EQ(l.shear_y[k], touching ? static_cast<double>(p.id[l.partner[k]]) : 0.0) << id_step;
        EXPECT_EQ(l.shear_z[k], touching ? 1.0 : 0.0) << id_step;
        ++checked;
        touching_again += touching;
      }
    EXPECT_GT(checked, 50u);
    EXPECT_EQ(touching_again, marked) << id_step;
    EXPECT_GT(marked, 20u);
  }
}

// The rebuild test in the frame streaming with the imposed shear (needs_rebuild_streaming, with
// kick_drift's displacements relative to the flow): particles stream with u = gamma-dot (z - z_ref)
// plus their own constant velocities (Gaussian, and a probe pair closing in head-on faster than
// any other particle moves: a limit twice too loose misses 35 pairs); between rebuilds every pair within the
// interaction cut-off (brute force, by the minimum image, Lees-Edwards images included) must be
// listed, with walls (positions wrapped across the periodic x/y faces every 10 steps, as the
// resolved coupling does) and with Lees-Edwards; and the streaming test must rebuild several times
// less often than the absolute one on the same motion (and rebuilding only when both fail, as the
// engine does, no more often than the streaming one alone).
TEST(NeighborList, StreamingRebuildTestMissesNoPair) {
  for (bool le : {false, true}) {
    int builds[3] = {0, 0, 0};
    for (int streaming = 0; streaming < 3; ++streaming) {  // absolute, streaming, both must fail
      const double rate = 2000.0, dt = 1e-8;
      ShearedCell cell(le, rate);
      Box& box = cell.box;
      const NeighborList& l = cell.list;
      const double z_ref = le ? 0.5 * box.L.z : 0.0, cut = cell.cut, skin = cell.skin;
      ParticleSet p = random_particles(500, box, 11);
      const double gap = cut + skin * 1.01;  // the probe pair (below), not listed at the start
      p.x[0] = p.x[1] = 0.5 * box.L.x;
      p.z[0] = p.z[1] = z_ref + 0.25 * box.L.z;
      p.y[0] = 0.5 * (box.L.y - gap);
      p.y[1] = 0.5 * (box.L.y + gap);
      std::mt19937_64 rng(5);
      std::normal_distribution<double> g(0.0, 0.02);  // m/s
      double t = 0;
      const auto rebuild = [&] { cell.build(p, t); };
      rebuild();
      std::size_t missed = 0, checked = 0;
      std::vector<double> own(3 * p.size());  // the particles' own velocities
      for (double& v : own) v = g(rng);
      // A probe pair just beyond the listing distance, closing in head-on faster than any other
      // particle moves: it uses up the whole skin at the rebuild limit, so that a limit too loose
      // lets it inside the cut-off unlisted.
      const double v_probe = 0.12;
      own[0] = own[2] = own[3] = own[5] = 0;
      own[1] = v_probe;
      own[4] = -v_probe;
      for (int step = 1; step <= 3000; ++step) {
        for (std::size_t i = 0; i < p.size(); ++i) {  // by id: rebuilds re-sort the particles
          const std::size_t k = 3 * static_cast<std::size_t>(p.id[i]);
          p.vx[i] = rate * (p.z[i] - z_ref) + own[k];
          p.vy[i] = own[k + 1];
          p.vz[i] = own[k + 2];
        }
        const double strain = rate * (t + dt - l.time0);
        const std::array<double, 2> st = streaming ? std::array<double, 2>{strain, -strain * z_ref} : std::array<double, 2>{0, 0};
        double m2_absolute = 0;
        const double m2 = kick_drift(p, dt, l.x0, l.y0, l.z0, box.L.x, box.L.y, st, &m2_absolute);
        t += dt;
        if (le) box.le_offset = std::fmod(box.le_velocity * t, box.L.x);
        if (!le && step % 10 == 0) wrap_into_box(p, box);
        const bool need = streaming == 0 ? NeighborBuilder::needs_rebuild(m2, l, box)
                          : streaming == 1 ? NeighborBuilder::needs_rebuild_streaming(m2, strain, l, box)
                                           : NeighborBuilder::needs_rebuild(m2_absolute, l, box) &&
                                                 NeighborBuilder::needs_rebuild_streaming(m2, strain, l, box);
        if (need) {
          rebuild();
          ++builds[streaming];
          continue;
        }
        if (step % 4 != 0) continue;  // a pair that came too close stays close for many steps
        const auto have = listed(p, l);
        for (std::size_t i = 0; i < p.size(); ++i)
          for (std::size_t j = i + 1; j < p.size(); ++j) {
            int zs;
            if (norm(box.minimum_image(p.position(j) - p.position(i), zs)) >= cut) continue;
            ++checked;
            const auto key = std::minmax(p.id[i], p.id[j]);
            if (!have.count({key.first, key.second})) ++missed;
          }
      }
      EXPECT_EQ(missed, 0u) << (le ? "Lees-Edwards" : "walls") << ", test " << streaming;
      EXPECT_GT(checked, 10000u);
    }
    EXPECT_GE(builds[1], 1) << "the motion must need some rebuilds";
    EXPECT_LE(builds[2], builds[1]);
    EXPECT_LE(3 * builds[1], builds[0]) << (le ? "Lees-Edwards" : "walls") << ": " << builds[1] << " streaming rebuilds, "
                                        << builds[0] << " absolute";
  }
  NeighborList l;
  l.skin = 0.5e-6;
  l.cutoff = 11e-6;
  Box box;
  box.set_size({60e-6, 50e-6, 200e-6});
  EXPECT_TRUE(NeighborBuilder::needs_rebuild_streaming(0.0, std::numeric_limits<double>::quiet_NaN(), l, box));
  EXPECT_FALSE(NeighborBuilder::needs_rebuild_streaming(0.0, 0.0, l, box));
}

// NeighborList::row_image: the pair pass skips the x-y minimum image for the rows marked 0 at
// the build. That is exact while positions are not wrapped between builds and the rebuild tests
// hold: on the streaming motion of the test above (walls, the engine's rule: rebuild when both
// tests fail), at every step, every listed pair of an unmarked row has a raw separation within
// half the box in x and y (the minimum image would not change it), and the marked rows are a
// minority (the faces' layers). With wraps between builds (the resolved coupling), every row is
// marked.
TEST(NeighborList, ImageRowsStayExactBetweenRebuilds) {
  const double rate = 2000.0, dt = 1e-8;
  ShearedCell cell(false, rate);
  const Box& box = cell.box;
  NeighborList& l = cell.list;
  ParticleSet p = random_particles(500, box, 11);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 0.02);  // m/s
  double t = 0;
  std::size_t marked = 0, rows = 0, builds = 0, checked = 0, wrong = 0;
  const auto rebuild = [&] {
    cell.build(p, t);
    mark_image_rows(p, l, box);
    for (std::uint8_t m : l.row_image) marked += m;
    rows += l.row_image.size();
    ++builds;
  };
  rebuild();
  std::vector<double> own(3 * p.size());
  for (double& v : own) v = g(rng);
  for (int step = 1; step <= 3000; ++step) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::size_t k = 3 * static_cast<std::size_t>(p.id[i]);
      p.vx[i] = rate * p.z[i] + own[k];
      p.vy[i] = own[k + 1];
      p.vz[i] = own[k + 2];
    }
    const double strain = rate * (t + dt - l.time0);
    double m2_absolute = 0;
    const double m2 = kick_drift(p, dt, l.x0, l.y0, l.z0, 0.0, 0.0, {strain, 0.0}, &m2_absolute);
    t += dt;
    if (NeighborBuilder::needs_rebuild(m2_absolute, l, box) && NeighborBuilder::needs_rebuild_streaming(m2, strain, l, box)) {
      rebuild();
      continue;
    }
    for (std::size_t i = 0; i + 1 < l.first.size(); ++i) {
      if (l.row_image[i]) continue;
      for (std::uint32_t q = l.first[i]; q < l.first[i + 1]; ++q) {
        const std::uint32_t j = l.partner[q];
        ++checked;
        if (std::abs(p.x[j] - p.x[i]) > 0.5 * box.L.x || std::abs(p.y[j] - p.y[i]) > 0.5 * box.L.y) ++wrong;
      }
    }
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(checked, 1000000u) << marked << " of " << rows << " rows marked, " << builds << " builds";
  EXPECT_GE(builds, 3u);  // the flags were made again at rebuilds, from streamed positions
  EXPECT_GT(marked, 0u);
  EXPECT_LT(2 * marked, rows);  // most rows need no image
  // Wrapped between builds: no row may skip the image.
  l.wraps_between_builds = true;
  mark_image_rows(p, l, box);
  for (std::uint8_t m : l.row_image) EXPECT_EQ(m, 1);
}

TEST(NeighborList, ATeamBuildsTheListOfOneThread) {
  // sort_by_cell permutes the arrays with a team and list_pairs lists its rows in one block per
  // thread: 1, 2 and 3 threads must give the same order, the same rows and partners and the same
  // histories carried over, to the bit (6,000 particles: above the parallel threshold).
  Box box;
  box.set_size({150e-6, 150e-6, 150e-6});
  struct Built {
    ParticleArray x;
    std::vector<double> shear_x;
    std::vector<std::uint32_t> order, first, partner;
    std::vector<std::uint8_t> touching;
  };
  auto build = [&](int team) {
    omp_set_num_threads(team);
    ParticleSet p = random_particles(6000, box, 41);
    NeighborBuilder b;
    b.configure(box, 10.5e-6, 0.5e-6);
    NeighborList l;
    l.skin = 0.5e-6;
    std::vector<std::uint32_t> order;
    const std::vector<double> cut2{11e-6 * 11e-6};
    b.build(p, l, box, cut2, 1, order);
    for (std::size_t k = 0; k < l.partner.size(); ++k) {  // histories to carry over
      l.shear_x[k] = 1e-9 * static_cast<double>(k);
      l.touching[k] = k % 3 == 0;
    }
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = std::fmod(p.x[i] + 2e-7 * static_cast<double>(i % 5), box.L.x);
    b.build(p, l, box, cut2, 1, order);
    Built out{p.x, l.shear_x, order, l.first, l.partner, {}};
    out.touching.assign(l.touching.begin(), l.touching.end());
    return out;
  };
  const int before = omp_get_max_threads();
  const Built one = build(1);
  EXPECT_GT(one.partner.size(), 6000u);
  for (int team : {2, 3}) {
    const Built t = build(team);
    EXPECT_EQ(t.x, one.x) << team;
    EXPECT_EQ(t.order, one.order) << team;
    EXPECT_EQ(t.first, one.first) << team;
    EXPECT_EQ(t.partner, one.partner) << team;
    EXPECT_EQ(t.shear_x, one.shear_x) << team;
    EXPECT_EQ(t.touching, one.touching) << team;
  }
  omp_set_num_threads(before);
}
