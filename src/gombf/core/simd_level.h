// Which vector instruction set the hot kernels run with. The product builds for baseline x86-64 (so a
// binary runs anywhere); kernels that matter are compiled a second and third time for AVX2 and AVX-512
// (function target attributes) and pick one at run time through HostSimdLevel(). Integer kernels give
// identical results on every level; float kernels may differ in the last bits between levels (FMA),
// never between runs or thread counts on one machine.
#pragma once

#include <string_view>

namespace gombf {

enum class SimdLevel { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };

std::string_view SimdLevelName(SimdLevel level);  // "baseline", "avx2", "avx512"

// The widest level this CPU supports (AVX2 needs FMA too; AVX-512 means F + BW + VL), capped by the
// environment variable GOMBF_SIMD (baseline | avx2 | avx512) when set, e.g. to compare levels. Read
// once per process; an unknown GOMBF_SIMD value fails naming it.
SimdLevel HostSimdLevel();

// The levels this CPU can run, baseline first (tests compare each against the baseline).
bool CpuSupports(SimdLevel level);

}  // namespace gombf
