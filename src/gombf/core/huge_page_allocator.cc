#include "gombf/core/huge_page_allocator.h"

#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>

namespace gombf::detail {

void* AllocateHugePageBlock(std::size_t bytes) {
  // aligned_alloc wants a multiple of the alignment; the tail of the last huge page is unused.
  const std::size_t rounded = (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
  void* block = std::aligned_alloc(kHugePageBytes, rounded);
  if (!block) throw std::bad_alloc();
  // Advice only: without transparent huge pages (or with them off) the block stays in 4 KiB pages.
  madvise(block, rounded, MADV_HUGEPAGE);
  return block;
}

void FreeHugePageBlock(void* block) noexcept { std::free(block); }

}  // namespace gombf::detail

namespace gombf {

void AdviseHugePages(void* data, std::size_t bytes) noexcept {
  using detail::kHugePageBytes;
  if (bytes < 2 * kHugePageBytes) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
  const std::uintptr_t last = (begin + bytes) / kHugePageBytes * kHugePageBytes;
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

}  // namespace gombf
