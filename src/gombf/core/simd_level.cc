#include "gombf/core/enum_names.h"
#include "gombf/core/simd_level.h"

#include <cstdlib>
#include <string>

#include "gombf/core/error.h"

namespace gombf {

namespace {
constexpr std::array<EnumName<SimdLevel>, 3> kSimdLevelNames{
    {{SimdLevel::kBaseline, "baseline"}, {SimdLevel::kAvx2, "avx2"}, {SimdLevel::kAvx512, "avx512"}}};
}  // namespace

std::string_view SimdLevelName(SimdLevel level) { return NameOf(kSimdLevelNames, level); }

bool CpuSupports(SimdLevel level) {
  __builtin_cpu_init();
  switch (level) {
    case SimdLevel::kBaseline: return true;
    case SimdLevel::kAvx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case SimdLevel::kAvx512:
      return CpuSupports(SimdLevel::kAvx2) && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl");
  }
  return false;
}

namespace {

SimdLevel DetectHostSimdLevel() {
  SimdLevel level = CpuSupports(SimdLevel::kAvx512) ? SimdLevel::kAvx512
                    : CpuSupports(SimdLevel::kAvx2) ? SimdLevel::kAvx2
                                                    : SimdLevel::kBaseline;
  if (const char* cap = std::getenv("GOMBF_SIMD"); cap && *cap) {
    const SimdLevel requested = ValueNamed(kSimdLevelNames, cap, "GOMBF_SIMD level");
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
