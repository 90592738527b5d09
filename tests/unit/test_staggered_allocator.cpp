// core/staggered_allocator.hpp: every block 64-byte aligned; blocks of a page or more each on
// their own cache line of the page (consecutive blocks on distinct lines, whatever the heap's
// state), freed through the header; a StaggeredVector behaves as a std::vector under resize,
// copy, move and swap. Run under the asan preset too (the header, the over-allocation).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <set>
#include <utility>
#include <vector>

#include "slurry/core/staggered_allocator.hpp"
#include "slurry/particles/particle_set.hpp"

using namespace slurry;

namespace {

std::uintptr_t address(const void* p) { return reinterpret_cast<std::uintptr_t>(p); }
std::uintptr_t in_page(const void* p) { return address(p) % 4096; }

bool filled_with_index(const ParticleArray& v) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i] != static_cast<double>(i)) return false;
  return true;
}

}  // namespace

TEST(StaggeredAllocator, EveryBlockIs64ByteAligned) {
  StaggeredAllocator<double> a;
  for (std::size_t n : {1u, 3u, 7u, 100u, 511u, 512u, 513u, 37909u, 300000u}) {
    double* p = a.allocate(n);
    EXPECT_EQ(address(p) % 64, 0u) << n;
    for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<double>(i);  // the whole block is usable
    a.deallocate(p, n);
  }
}

TEST(StaggeredAllocator, ConsecutiveLargeBlocksStartOnDistinctLinesOfThePage) {
  // 64 blocks of the size glibc serves with its own mmap (page + 16 bytes each, the case that
  // aliased), and of a size whose brk chunks are a whole number of pages apart: each block on
  // its own line, all 64 lines taken.
  for (std::size_t n : {37909u, 4094u, 600000u}) {
    StaggeredAllocator<double> a;
    std::vector<double*> blocks;
    std::set<std::uintptr_t> lines;
    for (int k = 0; k < 64; ++k) {
      blocks.push_back(a.allocate(n));
      EXPECT_EQ(in_page(blocks.back()) % 64, 0u);
      lines.insert(in_page(blocks.back()) / 64);
    }
    EXPECT_EQ(lines.size(), 64u) << n;
    for (double* p : blocks) a.deallocate(p, n);
  }
}

TEST(StaggeredAllocator, ConsecutiveBlocksAreAtLeastThreeLinesApart) {
  // Any two of 16 consecutive blocks: at least 3 lines apart around the page (a load one or two
  // vectors ahead of another stream's store does not share its 12 low address bits).
  StaggeredAllocator<double> a;
  std::vector<double*> blocks;
  for (int k = 0; k < 16; ++k) blocks.push_back(a.allocate(10000));
  for (std::size_t i = 0; i < blocks.size(); ++i)
    for (std::size_t j = i + 1; j < blocks.size(); ++j) {
      const long d = static_cast<long>(in_page(blocks[i]) / 64) - static_cast<long>(in_page(blocks[j]) / 64);
      const long around = std::min((d % 64 + 64) % 64, (-d % 64 + 64) % 64);
      EXPECT_GE(around, 3) << i << " " << j;
    }
  for (double* p : blocks) a.deallocate(p, 10000);
}

TEST(StaggeredAllocator, ParticleSetArraysStartOnDistinctLines) {
  ParticleSet p;
  p.resize(37909);
  std::set<std::uintptr_t> lines;
  for (auto* v : p.double_arrays()) lines.insert(in_page(v->data()) / 64);
  EXPECT_EQ(lines.size(), p.double_arrays().size());
}

TEST(StaggeredAllocator, EqualAcrossTypes) {
  EXPECT_TRUE(StaggeredAllocator<double>{} == StaggeredAllocator<int>{});
  EXPECT_FALSE(StaggeredAllocator<double>{} != StaggeredAllocator<double>{});
}

TEST(StaggeredVector, ResizeKeepsTheValuesAndTheAlignment) {
  ParticleArray v;
  for (std::size_t n : {10u, 1000u, 37909u, 5u, 200000u, 0u, 600u}) {
    const std::size_t old = v.size();
    v.resize(n, -1.0);
    for (std::size_t i = old; i < n; ++i) v[i] = static_cast<double>(i);
    EXPECT_TRUE(filled_with_index(v)) << n;
    if (n > 0) {
      EXPECT_EQ(address(v.data()) % 64, 0u) << n;
    }
  }
  v.shrink_to_fit();
  EXPECT_EQ(v.size(), 600u);
  EXPECT_TRUE(filled_with_index(v));
  for (int k = 0; k < 5000; ++k) v.push_back(static_cast<double>(v.size()));  // growth through both sizes
  EXPECT_TRUE(filled_with_index(v));
}

TEST(StaggeredVector, CopyMoveAndSwap) {
  ParticleArray a(37909), b(100);
  std::iota(a.begin(), a.end(), 0.0);
  std::iota(b.begin(), b.end(), 0.0);

  ParticleArray c = a;  // copy: its own block, its own line
  EXPECT_EQ(c, a);
  EXPECT_NE(c.data(), a.data());
  EXPECT_NE(in_page(c.data()), in_page(a.data()));

  const double* block = a.data();
  ParticleArray d = std::move(a);  // move: the same block
  EXPECT_EQ(d.data(), block);
  EXPECT_TRUE(filled_with_index(d));

  d.swap(b);  // swap: the blocks change hands, large and small
  EXPECT_EQ(b.data(), block);
  EXPECT_EQ(b.size(), 37909u);
  EXPECT_EQ(d.size(), 100u);
  EXPECT_TRUE(filled_with_index(b));
  EXPECT_TRUE(filled_with_index(d));

  c = d;  // copy-assign a small one over a large one, then the reverse
  EXPECT_EQ(c, d);
  c = b;
  EXPECT_EQ(c, b);
  d = std::move(c);  // move-assign frees the small block, takes the large one
  EXPECT_EQ(d, b);

  std::vector<ParticleArray> many(8, b);  // vectors of them, copied and destroyed together
  for (const ParticleArray& m : many) EXPECT_TRUE(filled_with_index(m));
  many.resize(3);
  many.emplace_back(std::move(d));
  EXPECT_TRUE(filled_with_index(many.back()));
}
