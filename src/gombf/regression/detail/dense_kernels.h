// The dense kernel behind GoMBF's global optimisation: C −= A·B on tiles of the (K·2^F)² ridge system.
// The product build targets baseline x86-64 (SSE2), where Eigen's double GEMM reaches a few GFLOPS; this
// kernel is compiled for AVX-512 and AVX2+FMA as well and picks the widest the CPU supports at run time
// (core/simd_level.h: GOMBF_SIMD caps it),
// so the ~3.6·10^11 flops of a 10,240² Cholesky take seconds instead of minutes. Results are
// deterministic on a given machine (fixed blocking, independent of the thread count); machines with
// different vector units may differ in the last bits.
#pragma once

#include <string_view>

namespace gombf::fern_detail {

// A matrix operand given by its base pointer and the strides of its two indices:
// element (r, c) is at data[r * row_stride + c * col_stride].
template <typename T>
struct Strided {
  const T* data;
  long row_stride;
  long col_stride;
  T operator()(long r, long c) const { return data[r * row_stride + c * col_stride]; }
};
using StridedMatrix = Strided<double>;
using StridedMatrixF = Strided<float>;

// C (m × n, column-major with leading dimension ldc) −= A (m × k) · B (k × n).
void GemmSubtract(double* c, long ldc, StridedMatrix a, StridedMatrix b, int m, int n, int k);
// The same in single precision (the ridge system's factorisation): a 16 × 6 AVX2+FMA micro-kernel
// (twice the flops per instruction of the double one; also used on AVX-512 machines, so both give the
// same bits), Eigen's float product on baseline x86-64.
void GemmSubtract(float* c, long ldc, StridedMatrixF a, StridedMatrixF b, int m, int n, int k);

// Which kernel GemmSubtract runs here: "avx512", "avx2" or "baseline" (double); "avx2" or "baseline" (float).
std::string_view GemmKernelName();
std::string_view GemmKernelNameFloat();

}  // namespace gombf::fern_detail
