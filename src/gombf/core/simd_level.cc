#include "gombf/core/simd_level.h"

#include <cstdlib>
#include <string>

#include "gombf/core/error.h"

namespace gombf {

std::string_view SimdLevelName(SimdLevel level) {
  switch (level) {
    case SimdLevel::kBaseline: return "baseline";
    case SimdLevel::kAvx2: return "avx2";
    case SimdLevel::kAvx512: return "avx512";
  }
  return "unknown";
}

bool CpuSupports(SimdLevel level) {
  __builtin_cpu_init();
  switch (level) {
    case SimdLevel::kBaseline: return true;
    case SimdLevel::kAvx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case SimdLevel::kAvx512:
      return CpuSupports(SimdLevel::kAvx2) && __builtin_cpu_supports("avx512f") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  }
  return false;
}

namespace {

SimdLevel DetectHostSimdLevel() {
  SimdLevel level = CpuSupports(SimdLevel::kAvx512) ? SimdLevel::kAvx512
                    : CpuSupports(SimdLevel::kAvx2) ? SimdLevel::kAvx2
                                                    : SimdLevel::kBaseline;
  if (const char* cap = std::getenv("GOMBF_SIMD"); cap && *cap) {
    const std::string name(cap);
    SimdLevel requested;
    if (name == "baseline") requested = SimdLevel::kBaseline;
    else if (name == "avx2") requested = SimdLevel::kAvx2;
    else if (name == "avx512") requested = SimdLevel::kAvx512;
    else Fail("GOMBF_SIMD = '{}' (expected baseline, avx2 or avx512)", name);
    if (static_cast<int>(requested) < static_cast<int>(level)) level = requested;
  }
  return level;
}

}  // namespace

SimdLevel HostSimdLevel() {
  static const SimdLevel level = DetectHostSimdLevel();
  return level;
}

}  // namespace gombf
