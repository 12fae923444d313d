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

// Rigid motion and pinhole projection of n points given as coordinate arrays (x_cm[i], y_cm[i],
// z_cm[i], model frame): p_cam = R · p + t (R row-major), then x_px = f · p_cam.x / p_cam.z + cx,
// y_px = f · p_cam.y / p_cam.z + cy, and depth_cm = p_cam.z. Single precision (a landmark moves by
// ~1e-5 px against double).
struct RigidProjection {
  float R[9];
  float t[3];
  float focal_length_px, cx, cy;
};
void ProjectPoints(const RigidProjection& projection, const float* x_cm, const float* y_cm, const float* z_cm, int n,
                   float* x_px, float* y_px, float* depth_cm);

}  // namespace gombf::regression_detail
