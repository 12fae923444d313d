#include "gombf/core/simd_level.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace gombf {
namespace {

TEST(SimdLevel, HostLevelIsSupportedAndHonoursTheCap) {
  EXPECT_TRUE(CpuSupports(SimdLevel::kBaseline));
  const SimdLevel host = HostSimdLevel();
  EXPECT_TRUE(CpuSupports(host));
  // A wider level implies the narrower ones.
  if (CpuSupports(SimdLevel::kAvx512)) EXPECT_TRUE(CpuSupports(SimdLevel::kAvx2));
  // ctest also runs the kernel tests with GOMBF_SIMD set; the host level never exceeds it.
  if (const char* cap = std::getenv("GOMBF_SIMD"); cap && *cap)
    EXPECT_LE(static_cast<int>(host), static_cast<int>(std::string_view(cap) == "baseline" ? SimdLevel::kBaseline
                                                       : std::string_view(cap) == "avx2"   ? SimdLevel::kAvx2
                                                                                           : SimdLevel::kAvx512));
  EXPECT_EQ(SimdLevelName(SimdLevel::kBaseline), "baseline");
  EXPECT_EQ(SimdLevelName(SimdLevel::kAvx2), "avx2");
  EXPECT_EQ(SimdLevelName(SimdLevel::kAvx512), "avx512");
}

}  // namespace
}  // namespace gombf
