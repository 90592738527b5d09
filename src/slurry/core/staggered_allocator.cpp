// core/staggered_allocator.hpp: the placement of the staggered blocks.
#include "slurry/core/staggered_allocator.hpp"

#include <atomic>
#include <cstdint>

namespace slurry::staggered_detail {

namespace {
// The cache line (0..63) of the page at which the next staggered block starts.
std::size_t next_slot() {
  static std::atomic<std::size_t> counter{0};
  return (counter.fetch_add(1, std::memory_order_relaxed) * kSlotStep) % kLinesPerPage;
}

}  // namespace

void* allocate_bytes(std::size_t bytes) {
  if (bytes < kStaggerFrom) return ::operator new(bytes, std::align_val_t{kLine});
  const std::size_t total = bytes + kPage;
  auto* base = static_cast<std::byte*>(::operator new(total, std::align_val_t{kLine}));
  const auto first = reinterpret_cast<std::uintptr_t>(base) + kLine;  // room for the header
  const std::uintptr_t want = next_slot() * kLine;
  const std::uintptr_t shift = (want - first % kPage + kPage) % kPage;  // a multiple of 64, < 4096
  std::byte* data = base + kLine + shift;
  reinterpret_cast<std::byte**>(data)[-1] = base;
  return data;
}

void deallocate_bytes(void* data, std::size_t bytes) noexcept {
  if (bytes < kStaggerFrom) {
    ::operator delete(data, bytes, std::align_val_t{kLine});
    return;
  }
  std::byte* base = static_cast<std::byte**>(data)[-1];
  ::operator delete(base, bytes + kPage, std::align_val_t{kLine});
}
}  // namespace slurry::staggered_detail
