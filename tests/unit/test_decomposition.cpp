// The bricks of a distributed run (domain/decomposition.*): layout choice, ownership, the
// distance to a brick over periodic and Lees-Edwards images, partners.
#include <gtest/gtest.h>

#include <algorithm>

#include "slurry/domain/decomposition.hpp"

using namespace slurry;

namespace {
Box box(double lx, double ly, double lz, bool le = false) {
  Box b;
  b.set_size({lx, ly, lz});
  b.lees_edwards = le;
  return b;
}
}  // namespace

TEST(Decomposition, ShearCellGetsZSlabs) {
  // Table I's cell, 230 x 230 x 1000 um: z-slabs for 2, 3 and 4 ranks (the least interface area).
  const Box b = box(230e-6, 230e-6, 1000e-6);
  EXPECT_EQ(Decomposition::choose(2, b, 16e-6), (std::array<int, 3>{1, 1, 2}));
  EXPECT_EQ(Decomposition::choose(3, b, 16e-6), (std::array<int, 3>{1, 1, 3}));
  EXPECT_EQ(Decomposition::choose(4, b, 16e-6), (std::array<int, 3>{1, 1, 4}));
  EXPECT_EQ(Decomposition::choose(1, b, 16e-6), (std::array<int, 3>{1, 1, 1}));
  // 64 ranks: 1000/64 um slabs would be thinner than the reach; bricks instead.
  const auto many = Decomposition::choose(64, b, 30e-6);
  EXPECT_EQ(many[0] * many[1] * many[2], 64);
  EXPECT_GE(1000e-6 / many[2], 30e-6);
}

TEST(Decomposition, FlatBoxIsCutAcrossItsLongSide) {
  const Box b = box(1000e-6, 100e-6, 100e-6);
  EXPECT_EQ(Decomposition::choose(2, b, 16e-6), (std::array<int, 3>{2, 1, 1}));
}

TEST(Decomposition, OwnerAndBricks) {
  const Box b = box(1.0, 1.0, 3.0);
  const Decomposition d({1, 1, 3}, b);
  EXPECT_EQ(d.owner({0.5, 0.5, 0.1}), 0);
  EXPECT_EQ(d.owner({0.5, 0.5, 1.5}), 1);
  EXPECT_EQ(d.owner({0.5, 0.5, 2.9}), 2);
  EXPECT_EQ(d.owner({0.5, 0.5, 3.0}), 2);   // on the top wall: the top brick
  EXPECT_EQ(d.owner({0.5, 0.5, -0.01}), 0);
  EXPECT_DOUBLE_EQ(d.lo(1).z, 1.0);
  EXPECT_DOUBLE_EQ(d.hi(1).z, 2.0);
  EXPECT_EQ(d.describe(), "1 x 1 x 3 (z-slabs)");
}

TEST(Decomposition, DistanceOverPeriodicImages) {
  const Box b = box(1.0, 1.0, 1.0);
  const Decomposition d({2, 1, 1}, b);  // x-bricks [0, 0.5) and [0.5, 1)
  EXPECT_DOUBLE_EQ(d.distance2({0.45, 0.5, 0.5}, 1), 0.05 * 0.05);
  EXPECT_NEAR(d.distance2({0.02, 0.5, 0.5}, 1), 0.02 * 0.02, 1e-15);  // through the periodic x-face
  EXPECT_DOUBLE_EQ(d.distance2({0.7, 0.5, 0.5}, 1), 0.0);
  // Walls in z: no image across z.
  const Decomposition z({1, 1, 2}, b);
  EXPECT_NEAR(z.distance2({0.5, 0.5, 0.98}, 0), 0.48 * 0.48, 1e-15);
}

TEST(Decomposition, LeesEdwardsFaceIsSeenAtAnyX) {
  // Across the sliding z-face the images are offset in x by a changing amount: a brick there is
  // taken as at x-distance 0.
  const Box b = box(1.0, 1.0, 1.0, true);
  const Decomposition d({2, 1, 2}, b);
  const int top_right = d.rank_of_brick({1, 0, 1});
  EXPECT_NEAR(d.distance2({0.1, 0.5, 0.01}, top_right), 0.01 * 0.01, 1e-15);
  const auto p = d.partners(d.rank_of_brick({0, 0, 0}), 0.05);
  EXPECT_TRUE(std::find(p.begin(), p.end(), top_right) != p.end());
}

TEST(Decomposition, PartnersAreSymmetricAndNear) {
  const Box b = box(1.0, 1.0, 4.0);
  const Decomposition d({1, 1, 4}, b);
  for (int r = 0; r < 4; ++r)
    for (int q : d.partners(r, 0.1)) {
      const auto back = d.partners(q, 0.1);
      EXPECT_TRUE(std::find(back.begin(), back.end(), r) != back.end());
      EXPECT_EQ(std::abs(q - r), 1);  // walls: only the slabs above and below
    }
  EXPECT_EQ(d.partners(0, 0.1), (std::vector<int>{1}));
  EXPECT_EQ(d.partners(1, 0.1), (std::vector<int>{0, 2}));
}
