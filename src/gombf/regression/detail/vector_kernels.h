// Dense float kernels of the per-frame path, compiled for baseline x86-64, AVX2+FMA and AVX-512 and
// chosen at run time (core/simd_level.h).
#pragma once

#include "gombf/core/simd_level.h"

namespace gombf::regression_detail {

// Rows of AffineColumnCombination's operands are padded to a multiple of this.
inline constexpr int kCombineRowAlignment = 32;
inline constexpr int PaddedCombineRows(int rows) {
  return (rows + kCombineRowAlignment - 1) / kCombineRowAlignment * kCombineRowAlignment;
}

// For each of `count` weight vectors: out[l · rows + r] = offset[r] + Σ_c basis[c · rows + r] ·
// weights[l · cols + c] — a column-major matrix times vectors plus an offset (the landmark points of
// expressions: identity points + expression basis · δ). rows must be a multiple of
// kCombineRowAlignment (pad with zeros). Each output is one multiply-add chain over c in order, however
// many vectors are combined at once, so a vector's result does not depend on its batch. `level` picks
// the kernel (AVX2 and AVX-512 fuse the multiply-adds, the baseline does not); the overload without it
// uses HostSimdLevel().
void AffineColumnCombination(const float* basis, int rows, int cols, const float* weights, int count,
                             const float* offset, float* out);
void AffineColumnCombination(SimdLevel level, const float* basis, int rows, int cols, const float* weights, int count,
                             const float* offset, float* out);

}  // namespace gombf::regression_detail
