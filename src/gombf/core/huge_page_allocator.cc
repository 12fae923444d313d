#include "gombf/core/huge_page_allocator.h"

#include <sys/mman.h>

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
