#include "gombf/core/huge_page_allocator.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <vector>

namespace gombf {
namespace {

TEST(HugePageAllocator, LargeBlocksAreHugePageAlignedAndSmallOnesOrdinary) {
  std::vector<int16_t, HugePageAllocator<int16_t>> large(3 << 20);  // 6 MiB
  EXPECT_EQ(reinterpret_cast<uintptr_t>(large.data()) % detail::kHugePageBytes, 0u);
  std::iota(large.begin(), large.end(), int16_t{0});
  EXPECT_EQ(large[40000], static_cast<int16_t>(40000));
  EXPECT_EQ(large.back(), static_cast<int16_t>((3 << 20) - 1));
  // An int8 stage's leaf table (320 ferns × 32 leaves × 195 outputs, 1.9 MiB) is a huge-page block too.
  std::vector<int8_t, HugePageAllocator<int8_t>> int8_stage(320 * 32 * 195, int8_t{-7});
  EXPECT_EQ(reinterpret_cast<uintptr_t>(int8_stage.data()) % detail::kHugePageBytes, 0u);
  EXPECT_EQ(int8_stage.back(), -7);
  std::vector<float, HugePageAllocator<float>> small(1000, 2.5f);
  EXPECT_EQ(small[999], 2.5f);
  EXPECT_NE(reinterpret_cast<uintptr_t>(small.data()) % detail::kHugePageBytes, 0u);
  // Growth moves the elements across both kinds of block.
  std::vector<uint8_t, HugePageAllocator<uint8_t>> growing;
  for (int i = 0; i < (5 << 20); ++i) growing.push_back(static_cast<uint8_t>(i));
  EXPECT_EQ(growing[123456], static_cast<uint8_t>(123456));
  EXPECT_EQ(reinterpret_cast<uintptr_t>(growing.data()) % detail::kHugePageBytes, 0u);
}

TEST(HugePageAllocator, AnImpossibleSizeThrowsBadAlloc) {
  HugePageAllocator<double> allocator;
  EXPECT_THROW((void)allocator.allocate(static_cast<std::size_t>(-1) / 4), std::bad_alloc);
}

}  // namespace
}  // namespace gombf
