#pragma once
// An allocator for the arrays the hot loops stream side by side (the particles' structure of
// arrays, the coupling's per-particle rows, the neighbour list's reference positions): every
// block is 64-byte aligned, and every block of a page or more starts at its own cache line of the
// 4 KiB page, the next of a rotation, whatever the heap did before.
//
// Why (docs/performance.md, "Array placement (session 10)"): glibc serves a block above its mmap
// threshold (128 KiB, unless freeing a big chunk raised it) with its own mmap, page-aligned + 16
// bytes, so all of a large run's per-particle arrays started at the same address modulo 4096. A
// loop streaming 14-20 of them (the integrator, the per-DEM-step drag) then maps all its streams
// to the same set of the 8-way L1 data cache (and to 4K-aliased store/load pairs): Table I's run
// from a cached packing had twice the L1 misses and a 10% slower step than the same run whose
// in-process packing had freed big chunks first (and so moved the arrays onto the brk heap).
//
// Layout of a staggered block (n * sizeof(T) >= kStaggerFrom bytes):
//   base (64-aligned, from ::operator new) ... [header: base] [data, starting at slot * 64 mod 4096]
// with kPage bytes over-allocated (at most 64 of header and 4032 of shift) and the base pointer
// kept in the 8 bytes before the data. Smaller blocks are only 64-aligned, without a header; which
// of the two a block is follows from its size, which std::allocator_traits passes back on
// deallocation. Successive staggered blocks take the cache lines slot = 39 k mod 64 (k counting
// blocks, process-wide): 39/64 is near the golden ratio, so the blocks made one after the other
// (a ParticleSet's 24 arrays) are all on distinct lines, and any two of the next 16 at least 3
// lines apart (streams read one vector ahead of another's store do not 4K-alias).
#include <cstddef>
#include <new>
#include <type_traits>
#include <vector>

namespace slurry {

namespace staggered_detail {
inline constexpr std::size_t kLine = 64, kPage = 4096, kLinesPerPage = kPage / kLine;
inline constexpr std::size_t kStaggerFrom = kPage;  // bytes: smaller blocks are only aligned
inline constexpr std::size_t kSlotStep = 39;        // odd: a permutation of the 64 lines

// A block of `bytes` bytes placed as above, and its release (`bytes` as allocated). Out of line
// (staggered_allocator.cpp): not hot, and one rotation counter for the whole process.
void* allocate_bytes(std::size_t bytes);
void deallocate_bytes(void* data, std::size_t bytes) noexcept;
}  // namespace staggered_detail

template <class T>
struct StaggeredAllocator {
  static_assert(alignof(T) <= staggered_detail::kLine);
  using value_type = T;
  using is_always_equal = std::true_type;
  using propagate_on_container_move_assignment = std::true_type;

  StaggeredAllocator() noexcept = default;
  template <class U>
  StaggeredAllocator(const StaggeredAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / 2 / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(staggered_detail::allocate_bytes(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { staggered_detail::deallocate_bytes(p, n * sizeof(T)); }

  template <class U>
  bool operator==(const StaggeredAllocator<U>&) const noexcept {
    return true;
  }
};

// A std::vector whose blocks are placed as above.
template <class T>
using StaggeredVector = std::vector<T, StaggeredAllocator<T>>;

}  // namespace slurry
