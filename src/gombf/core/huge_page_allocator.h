// A std::allocator for large, hot, read-mostly arrays (the cascade's leaf tables): blocks of 1 MiB and
// more are 2 MiB-aligned, rounded up to whole 2 MiB pages and advised to the kernel as transparent huge
// pages (from 1 MiB, not 2: an int8 stage of 320 ferns, 32 leaves and 195 outputs is 1.9 MiB, and in
// 4 KiB pages its tracker loaded slower than the int16 one twice its size). A frame reads a few
// hundred rows scattered over tens of megabytes of leaves; with 4 KiB pages nearly every row was a TLB
// miss, and the leaf sums waited on page walks (docs/stage-regressor.md, "Session 11"). Smaller blocks
// come from operator new as usual. Where the kernel gives no huge pages the memory works all the same.
#pragma once

#include <cstddef>
#include <new>
#include <utility>

namespace gombf {

namespace detail {
inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
inline constexpr std::size_t kSmallestHugePageBlock = kHugePageBytes / 2;  // at most half a page unused
void* AllocateHugePageBlock(std::size_t bytes);  // bytes ≥ kSmallestHugePageBlock; throws std::bad_alloc
void FreeHugePageBlock(void* block) noexcept;
}  // namespace detail

// Advises the 2 MiB-aligned pages inside [data, data + bytes) as transparent huge pages, for a large
// block that is about to be written for the first time (a model's basis read from its file): its pages
// then fault in 2 MiB at a time. On a machine with slow page faults (a virtual machine's, 2 ms per MiB in
// 4 KiB pages) the 42 MB face model took 130 ms to read, almost all of it faults. Advice only: a block
// smaller than two huge pages, or a kernel without them, is left as it is.
void AdviseHugePages(void* data, std::size_t bytes) noexcept;

template <typename T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() noexcept = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(std::size_t count) {
    if (count > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    const std::size_t bytes = count * sizeof(T);
    if (bytes < detail::kSmallestHugePageBlock) return static_cast<T*>(::operator new(bytes));
    return static_cast<T*>(detail::AllocateHugePageBlock(bytes));
  }
  void deallocate(T* block, std::size_t count) noexcept {
    if (count * sizeof(T) < detail::kSmallestHugePageBlock)
      ::operator delete(block);
    else
      detail::FreeHugePageBlock(block);
  }
  template <typename U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

// The same, but `resize` leaves new elements default-initialised (for float or uint8_t: not written), for
// large scratch arrays that are filled in parallel right after: their pages are then first touched by the
// threads that fill them instead of by one zeroing pass (a fresh page costs microseconds on a VM).
template <typename T>
struct HugePageScratchAllocator : HugePageAllocator<T> {
  using HugePageAllocator<T>::HugePageAllocator;
  template <typename U, typename... Args>
  void construct(U* element, Args&&... args) {
    if constexpr (sizeof...(Args) == 0)
      ::new (static_cast<void*>(element)) U;
    else
      ::new (static_cast<void*>(element)) U(std::forward<Args>(args)...);
  }
};

}  // namespace gombf
