#include "gombf/regression/detail/dense_kernels.h"

#include <immintrin.h>

#include <Eigen/Core>

#include <algorithm>
#include <vector>

#include "gombf/core/simd_level.h"

namespace gombf::fern_detail {

namespace {

// Packs A (m × k) into panels of MR rows, [panel][p][row], zero-padded; B (k × n) into panels of NR
// columns, [panel][p][column]. Then every MR × NR block of C is one register-resident micro-kernel.
template <int MR, int NR, typename T, typename Kernel>
inline __attribute__((always_inline)) void PackedGemmSubtract(T* c, long ldc, Strided<T> a, Strided<T> b, int m, int n,
                                                              int k, Kernel kernel) {
  thread_local std::vector<T> a_pack, b_pack;
  const int m_panels = (m + MR - 1) / MR;
  const int n_panels = (n + NR - 1) / NR;
  a_pack.resize(static_cast<size_t>(m_panels) * MR * k);
  b_pack.resize(static_cast<size_t>(n_panels) * NR * k);
  for (int ip = 0; ip < m_panels; ++ip) {
    T* out = a_pack.data() + static_cast<size_t>(ip) * MR * k;
    for (int p = 0; p < k; ++p)
      for (int ii = 0; ii < MR; ++ii) {
        const int row = ip * MR + ii;
        out[p * MR + ii] = row < m ? a(row, p) : T{0};
      }
  }
  for (int jp = 0; jp < n_panels; ++jp) {
    T* out = b_pack.data() + static_cast<size_t>(jp) * NR * k;
    for (int p = 0; p < k; ++p)
      for (int jj = 0; jj < NR; ++jj) {
        const int column = jp * NR + jj;
        out[p * NR + jj] = column < n ? b(p, column) : T{0};
      }
  }
  alignas(64) T block[MR * NR];
  for (int ip = 0; ip < m_panels; ++ip) {
    const T* a_panel = a_pack.data() + static_cast<size_t>(ip) * MR * k;
    const int rows = std::min(MR, m - ip * MR);
    for (int jp = 0; jp < n_panels; ++jp) {
      kernel(k, a_panel, b_pack.data() + static_cast<size_t>(jp) * NR * k, block);
      const int columns = std::min(NR, n - jp * NR);
      for (int jj = 0; jj < columns; ++jj) {
        T* c_column = c + static_cast<long>(jp * NR + jj) * ldc + ip * MR;
        for (int ii = 0; ii < rows; ++ii) c_column[ii] -= block[jj * MR + ii];
      }
    }
  }
}

// 16 × 4 block: eight zmm accumulators, two A loads and four broadcasts per step.
__attribute__((target("avx512f"))) void KernelAvx512(int k, const double* a, const double* b, double* out) {
  __m512d c0[4], c1[4];
  for (int j = 0; j < 4; ++j) c0[j] = c1[j] = _mm512_setzero_pd();
  for (int p = 0; p < k; ++p) {
    const __m512d a0 = _mm512_loadu_pd(a + p * 16);
    const __m512d a1 = _mm512_loadu_pd(a + p * 16 + 8);
    for (int j = 0; j < 4; ++j) {
      const __m512d bj = _mm512_set1_pd(b[p * 4 + j]);
      c0[j] = _mm512_fmadd_pd(a0, bj, c0[j]);
      c1[j] = _mm512_fmadd_pd(a1, bj, c1[j]);
    }
  }
  for (int j = 0; j < 4; ++j) {
    _mm512_store_pd(out + j * 16, c0[j]);
    _mm512_store_pd(out + j * 16 + 8, c1[j]);
  }
}

// 8 × 4 block: eight ymm accumulators.
__attribute__((target("avx2,fma"))) void KernelAvx2(int k, const double* a, const double* b, double* out) {
  __m256d c0[4], c1[4];
  for (int j = 0; j < 4; ++j) c0[j] = c1[j] = _mm256_setzero_pd();
  for (int p = 0; p < k; ++p) {
    const __m256d a0 = _mm256_loadu_pd(a + p * 8);
    const __m256d a1 = _mm256_loadu_pd(a + p * 8 + 4);
    for (int j = 0; j < 4; ++j) {
      const __m256d bj = _mm256_set1_pd(b[p * 4 + j]);
      c0[j] = _mm256_fmadd_pd(a0, bj, c0[j]);
      c1[j] = _mm256_fmadd_pd(a1, bj, c1[j]);
    }
  }
  for (int j = 0; j < 4; ++j) {
    _mm256_store_pd(out + j * 8, c0[j]);
    _mm256_store_pd(out + j * 8 + 4, c1[j]);
  }
}

// Float 16 × 6 block: twelve ymm accumulators (enough independent FMAs to cover their latency), two A
// loads and six broadcasts per step.
__attribute__((target("avx2,fma"))) void KernelAvx2Float(int k, const float* a, const float* b, float* out) {
  __m256 c0[6], c1[6];
  for (int j = 0; j < 6; ++j) c0[j] = c1[j] = _mm256_setzero_ps();
  for (int p = 0; p < k; ++p) {
    const __m256 a0 = _mm256_loadu_ps(a + p * 16);
    const __m256 a1 = _mm256_loadu_ps(a + p * 16 + 8);
    for (int j = 0; j < 6; ++j) {
      const __m256 bj = _mm256_broadcast_ss(b + p * 6 + j);
      c0[j] = _mm256_fmadd_ps(a0, bj, c0[j]);
      c1[j] = _mm256_fmadd_ps(a1, bj, c1[j]);
    }
  }
  for (int j = 0; j < 6; ++j) {
    _mm256_store_ps(out + j * 16, c0[j]);
    _mm256_store_ps(out + j * 16 + 8, c1[j]);
  }
}

__attribute__((target("avx2,fma"))) void GemmAvx2Float(float* c, long ldc, StridedMatrixF a, StridedMatrixF b, int m,
                                                       int n, int k) {
  PackedGemmSubtract<16, 6>(c, ldc, a, b, m, n, k, KernelAvx2Float);
}

// Float 32 × 6 block for AVX-512: the same twelve accumulators, zmm wide. Every element is the same
// chain of FMAs over p as in the AVX2 kernel, so both give the same bits.
__attribute__((target("avx512f"))) void KernelAvx512Float(int k, const float* a, const float* b, float* out) {
  __m512 c0[6], c1[6];
  for (int j = 0; j < 6; ++j) c0[j] = c1[j] = _mm512_setzero_ps();
  for (int p = 0; p < k; ++p) {
    const __m512 a0 = _mm512_loadu_ps(a + p * 32);
    const __m512 a1 = _mm512_loadu_ps(a + p * 32 + 16);
    for (int j = 0; j < 6; ++j) {
      const __m512 bj = _mm512_set1_ps(b[p * 6 + j]);
      c0[j] = _mm512_fmadd_ps(a0, bj, c0[j]);
      c1[j] = _mm512_fmadd_ps(a1, bj, c1[j]);
    }
  }
  for (int j = 0; j < 6; ++j) {
    _mm512_store_ps(out + j * 32, c0[j]);
    _mm512_store_ps(out + j * 32 + 16, c1[j]);
  }
}

__attribute__((target("avx512f"))) void GemmAvx512Float(float* c, long ldc, StridedMatrixF a, StridedMatrixF b, int m,
                                                        int n, int k) {
  PackedGemmSubtract<32, 6>(c, ldc, a, b, m, n, k, KernelAvx512Float);
}

void GemmBaselineFloat(float* c, long ldc, StridedMatrixF a, StridedMatrixF b, int m, int n, int k) {
  Eigen::MatrixXf a_dense(m, k), b_dense(k, n);
  for (int p = 0; p < k; ++p)
    for (int r = 0; r < m; ++r) a_dense(r, p) = a(r, p);
  for (int col = 0; col < n; ++col)
    for (int p = 0; p < k; ++p) b_dense(p, col) = b(p, col);
  Eigen::Map<Eigen::MatrixXf, 0, Eigen::OuterStride<>> c_map(c, m, n, Eigen::OuterStride<>(ldc));
  c_map.noalias() -= a_dense * b_dense;
}

__attribute__((target("avx512f"))) void GemmAvx512(double* c, long ldc, StridedMatrix a, StridedMatrix b, int m, int n,
                                                   int k) {
  PackedGemmSubtract<16, 4>(c, ldc, a, b, m, n, k, KernelAvx512);
}

__attribute__((target("avx2,fma"))) void GemmAvx2(double* c, long ldc, StridedMatrix a, StridedMatrix b, int m, int n,
                                                  int k) {
  PackedGemmSubtract<8, 4>(c, ldc, a, b, m, n, k, KernelAvx2);
}

// Baseline x86-64: Eigen's own kernel (copies the strided operands into dense ones first).
void GemmBaseline(double* c, long ldc, StridedMatrix a, StridedMatrix b, int m, int n, int k) {
  Eigen::MatrixXd a_dense(m, k), b_dense(k, n);
  for (int p = 0; p < k; ++p)
    for (int r = 0; r < m; ++r) a_dense(r, p) = a(r, p);
  for (int col = 0; col < n; ++col)
    for (int p = 0; p < k; ++p) b_dense(p, col) = b(p, col);
  Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>> c_map(c, m, n, Eigen::OuterStride<>(ldc));
  c_map.noalias() -= a_dense * b_dense;
}

using GemmFunction = void (*)(double*, long, StridedMatrix, StridedMatrix, int, int, int);

struct Dispatch {
  GemmFunction function;
  std::string_view name;
};

Dispatch Choose() {
  switch (HostSimdLevel()) {
    case SimdLevel::kAvx512: return {GemmAvx512, "avx512"};
    case SimdLevel::kAvx2: return {GemmAvx2, "avx2"};
    case SimdLevel::kBaseline: break;
  }
  return {GemmBaseline, "baseline"};
}

const Dispatch& Chosen() {
  static const Dispatch dispatch = Choose();
  return dispatch;
}

using GemmFunctionFloat = void (*)(float*, long, StridedMatrixF, StridedMatrixF, int, int, int);

struct DispatchFloat {
  GemmFunctionFloat function;
  std::string_view name;
};

const DispatchFloat& ChosenFloat() {
  static const DispatchFloat dispatch = [] {
    switch (HostSimdLevel()) {
      case SimdLevel::kAvx512: return DispatchFloat{GemmAvx512Float, "avx512"};
      case SimdLevel::kAvx2: return DispatchFloat{GemmAvx2Float, "avx2"};
      case SimdLevel::kBaseline: break;
    }
    return DispatchFloat{GemmBaselineFloat, "baseline"};
  }();
  return dispatch;
}

}  // namespace

void GemmSubtract(float* c, long ldc, StridedMatrixF a, StridedMatrixF b, int m, int n, int k) {
  if (m <= 0 || n <= 0 || k <= 0) return;
  ChosenFloat().function(c, ldc, a, b, m, n, k);
}

std::string_view GemmKernelNameFloat() { return ChosenFloat().name; }

void GemmSubtract(double* c, long ldc, StridedMatrix a, StridedMatrix b, int m, int n, int k) {
  if (m <= 0 || n <= 0 || k <= 0) return;
  Chosen().function(c, ldc, a, b, m, n, k);
}

std::string_view GemmKernelName() { return Chosen().name; }

}  // namespace gombf::fern_detail
