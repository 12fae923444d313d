#include "gombf/regression/detail/vector_kernels.h"

#include <cstddef>
#include <cstring>

#include "gombf/core/error.h"

namespace gombf::regression_detail {

namespace {

// One kernel source for every level: GCC vector types of W floats, compiled inside functions with the
// level's target (and contraction into FMA where the level has it).
// (A struct typedef: GCC drops vector attributes on alias templates.)
template <int W>
struct FloatVectorOf {
  typedef float type __attribute__((vector_size(W * sizeof(float))));
  // The same in memory at any float address.
  typedef float unaligned __attribute__((vector_size(W * sizeof(float)), aligned(sizeof(float)), may_alias));
};
template <int W>
using FloatVector = typename FloatVectorOf<W>::type;
// Vectors are loaded and stored in place (no helper returning one: that would be an ABI question for
// the baseline build, which GCC warns about).
template <int W>
using UnalignedFloatVector = typename FloatVectorOf<W>::unaligned;

// R vectors of rows starting at r0, L weight vectors: the accumulators stay in registers, each basis
// value is loaded once per block and used L times.
template <int W, int R, int L>
inline __attribute__((always_inline)) void CombineBlock(const float* basis, int rows, int cols, const float* weights,
                                                        const float* offset, float* out, int r0) {
  using V = FloatVector<W>;
  static_assert(sizeof(V) == W * sizeof(float));
  V acc[L][R];
  for (int l = 0; l < L; ++l)
    for (int i = 0; i < R; ++i) acc[l][i] = *reinterpret_cast<const UnalignedFloatVector<W>*>(offset + r0 + W * i);
  for (int c = 0; c < cols; ++c) {
    V column[R];
    for (int i = 0; i < R; ++i)
      column[i] = *reinterpret_cast<const UnalignedFloatVector<W>*>(basis + static_cast<size_t>(c) * rows + r0 + W * i);
    for (int l = 0; l < L; ++l) {
      const float w = weights[static_cast<size_t>(l) * cols + c];
      for (int i = 0; i < R; ++i) acc[l][i] = acc[l][i] + column[i] * w;
    }
  }
  for (int l = 0; l < L; ++l)
    for (int i = 0; i < R; ++i)
      *reinterpret_cast<UnalignedFloatVector<W>*>(out + static_cast<size_t>(l) * rows + r0 + W * i) = acc[l][i];
}

// One vector: blocks of 8 registers (8 independent chains hide the multiply-add latency). Several:
// 32 rows × as many vectors as fill 8 accumulators, so the basis block is read from L1 once per group.
template <int W>
inline __attribute__((always_inline)) void Combine(const float* basis, int rows, int cols, const float* weights,
                                                   int count, const float* offset, float* out) {
  constexpr int kSmallRegisters = kCombineRowAlignment / W;
  constexpr int kGroup = kSmallRegisters >= 8 ? 1 : 8 / kSmallRegisters;
  if (count == 1) {
    int r0 = 0;
    for (; r0 + 8 * W <= rows; r0 += 8 * W) CombineBlock<W, 8, 1>(basis, rows, cols, weights, offset, out, r0);
    for (; r0 < rows; r0 += kCombineRowAlignment)
      CombineBlock<W, kSmallRegisters, 1>(basis, rows, cols, weights, offset, out, r0);
    return;
  }
  for (int r0 = 0; r0 < rows; r0 += kCombineRowAlignment) {
    int l = 0;
    for (; l + kGroup <= count; l += kGroup)
      CombineBlock<W, kSmallRegisters, kGroup>(basis, rows, cols, weights + static_cast<size_t>(l) * cols, offset,
                                               out + static_cast<size_t>(l) * rows, r0);
    for (; l < count; ++l)
      CombineBlock<W, kSmallRegisters, 1>(basis, rows, cols, weights + static_cast<size_t>(l) * cols, offset,
                                          out + static_cast<size_t>(l) * rows, r0);
  }
}

void CombineBaseline(const float* basis, int rows, int cols, const float* weights, int count, const float* offset,
                     float* out) {
  Combine<4>(basis, rows, cols, weights, count, offset, out);
}

__attribute__((target("avx2,fma"), optimize("fp-contract=fast"))) void CombineAvx2(const float* basis, int rows,
                                                                                   int cols, const float* weights,
                                                                                   int count, const float* offset,
                                                                                   float* out) {
  Combine<8>(basis, rows, cols, weights, count, offset, out);
}

__attribute__((target("avx512f"), optimize("fp-contract=fast"))) void CombineAvx512(const float* basis, int rows,
                                                                                    int cols, const float* weights,
                                                                                    int count, const float* offset,
                                                                                    float* out) {
  Combine<16>(basis, rows, cols, weights, count, offset, out);
}

inline __attribute__((always_inline)) void ProjectBody(const RigidProjection& q, const float* __restrict x_cm,
                                                       const float* __restrict y_cm, const float* __restrict z_cm,
                                                       int n, float* __restrict x_px, float* __restrict y_px,
                                                       float* __restrict depth_cm) {
  const RigidProjection p = q;  // local copy: no aliasing with the outputs
  for (int i = 0; i < n; ++i) {
    const float x = p.R[0] * x_cm[i] + p.R[1] * y_cm[i] + p.R[2] * z_cm[i] + p.t[0];
    const float y = p.R[3] * x_cm[i] + p.R[4] * y_cm[i] + p.R[5] * z_cm[i] + p.t[1];
    const float z = p.R[6] * x_cm[i] + p.R[7] * y_cm[i] + p.R[8] * z_cm[i] + p.t[2];
    x_px[i] = p.focal_length_px * x / z + p.cx;
    y_px[i] = p.focal_length_px * y / z + p.cy;
    depth_cm[i] = z;
  }
}

void ProjectBaseline(const RigidProjection& p, const float* x_cm, const float* y_cm, const float* z_cm, int n,
                     float* x_px, float* y_px, float* depth_cm) {
  ProjectBody(p, x_cm, y_cm, z_cm, n, x_px, y_px, depth_cm);
}

__attribute__((target("avx2,fma"), optimize("fp-contract=fast"))) void ProjectAvx2(const RigidProjection& p,
                                                                                   const float* x_cm, const float* y_cm,
                                                                                   const float* z_cm, int n,
                                                                                   float* x_px, float* y_px,
                                                                                   float* depth_cm) {
  ProjectBody(p, x_cm, y_cm, z_cm, n, x_px, y_px, depth_cm);
}

__attribute__((target("avx512f"), optimize("fp-contract=fast"))) void ProjectAvx512(
    const RigidProjection& p, const float* x_cm, const float* y_cm, const float* z_cm, int n, float* x_px, float* y_px,
    float* depth_cm) {
  ProjectBody(p, x_cm, y_cm, z_cm, n, x_px, y_px, depth_cm);
}

void Run(SimdLevel level, const float* basis, int rows, int cols, const float* weights, int count, const float* offset,
         float* out) {
  GOMBF_CHECK(rows % kCombineRowAlignment == 0, "vector kernels: {} rows is not a multiple of {}", rows,
              kCombineRowAlignment);
  switch (level) {
    case SimdLevel::kAvx512: return CombineAvx512(basis, rows, cols, weights, count, offset, out);
    case SimdLevel::kAvx2: return CombineAvx2(basis, rows, cols, weights, count, offset, out);
    case SimdLevel::kBaseline: return CombineBaseline(basis, rows, cols, weights, count, offset, out);
  }
}

}  // namespace

void AffineColumnCombination(SimdLevel level, const float* basis, int rows, int cols, const float* weights, int count,
                             const float* offset, float* out) {
  GOMBF_CHECK(CpuSupports(level), "vector kernels: this CPU cannot run the {} kernel", SimdLevelName(level));
  Run(level, basis, rows, cols, weights, count, offset, out);
}

void AffineColumnCombination(const float* basis, int rows, int cols, const float* weights, int count,
                             const float* offset, float* out) {
  Run(HostSimdLevel(), basis, rows, cols, weights, count, offset, out);
}

void ProjectPoints(const RigidProjection& projection, const float* x_cm, const float* y_cm, const float* z_cm, int n,
                   float* x_px, float* y_px, float* depth_cm) {
  switch (HostSimdLevel()) {
    case SimdLevel::kAvx512: return ProjectAvx512(projection, x_cm, y_cm, z_cm, n, x_px, y_px, depth_cm);
    case SimdLevel::kAvx2: return ProjectAvx2(projection, x_cm, y_cm, z_cm, n, x_px, y_px, depth_cm);
    case SimdLevel::kBaseline: return ProjectBaseline(projection, x_cm, y_cm, z_cm, n, x_px, y_px, depth_cm);
  }
}

}  // namespace gombf::regression_detail
