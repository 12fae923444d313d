#include "gombf/regression/detail/fern_training.h"

#include <omp.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "gombf/core/error.h"
#include "gombf/core/huge_page_allocator.h"
#include "gombf/core/simd_level.h"
#include "gombf/core/random.h"
#include "gombf/core/stopwatch.h"
#include "gombf/regression/detail/dense_kernels.h"

namespace gombf::fern_detail {

namespace {

// Rows per float GEMM of the pixel second moments: 256 · 255² < 2^24, so every partial sum of these
// integer products is exact in float and the result does not depend on summation order.
constexpr int kMomentChunk = 256;
// The fixed partition of the samples for every floating-point reduction (independent of threads).
constexpr int kSampleChunk = 4096;
// Samples per float accumulation block of ΦᵀY before it is added to the double total.
constexpr int kRhsBlock = 1024;
constexpr int kRhsFernGroup = 8;
constexpr int kRhsStep = 128;
constexpr int kCholeskyBlock = 256;
constexpr int kSolveColumnBlocks = 4;
// Relative ridge λ from which the ridge system is factorised in single precision.
constexpr double kSinglePrecisionMinLambda = 0.01;

int NumChunks(int count, int chunk) { return (count + chunk - 1) / chunk; }

// TaskLoop's tasks per thread (fern_training.h says why).
constexpr int kTasksPerThread = 32;
int TaskCount(int items) { return std::max(1, std::min(items, kTasksPerThread * omp_get_num_threads())); }

using RowMajorMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Per-chunk partial sums of one fern pass (reused across ferns).
struct ChunkSums {
  std::vector<int32_t> count;        // L
  std::vector<int32_t> pixel_sum;    // L × M
  std::vector<double> residual_sum;  // L × Q
  std::vector<double> squares;       // Q (final pass only)
};

// max_n |a[n] − b[n]|.
int MaxAbsDifference(const uint8_t* __restrict a, const uint8_t* __restrict b, int count) {
  int best = 0;
  for (int n = 0; n < count; ++n) best = std::max(best, std::abs(int{a[n]} - int{b[n]}));
  return best;
}

// leaf[n] |= (a[n] − b[n] > threshold) << bit.
void SetLeafBit(const uint8_t* __restrict a, const uint8_t* __restrict b, int count, int threshold, int bit,
                uint8_t* __restrict leaf) {
  const uint8_t mask = static_cast<uint8_t>(1u << bit);
  for (int n = 0; n < count; ++n) leaf[n] |= (int{a[n]} - int{b[n]} > threshold) ? mask : 0;
}

// s += y.
inline void AddRow(float* __restrict s, const float* __restrict y, int count) {
  for (int p = 0; p < count; ++p) s[p] += y[p];
}

// r −= w for one sample's residual.
inline void SubtractRow(float* __restrict r, const float* __restrict w, int count) {
  for (int q = 0; q < count; ++q) r[q] -= w[q];
}

// Moves one leaf's 16-bit pixel sums into the 32-bit ones.
inline __attribute__((always_inline)) void FlushNarrow(uint16_t* __restrict narrow, int32_t* __restrict wide, int leaf,
                                                       int M, int* pending) {
  uint16_t* __restrict from = narrow + static_cast<size_t>(leaf) * M;
  int32_t* __restrict to = wide + static_cast<size_t>(leaf) * M;
  for (int m = 0; m < M; ++m) {
    to[m] += from[m];
    from[m] = 0;
  }
  pending[leaf] = 0;
}

constexpr int kPassPrefetch = 4;  // samples ahead

// sums[m] += x[m] in 16 bits, in fixed blocks of 32 and 8 so that every M of interest (600) runs as
// whole vectors: a plain loop left a scalar tail of 24 of the 600, as costly as the vector part.
inline __attribute__((always_inline)) void AddPixelRow(uint16_t* __restrict sums, const uint8_t* __restrict x, int M) {
  int m = 0;
  for (; m + 32 <= M; m += 32)
    for (int j = 0; j < 32; ++j) sums[m + j] = static_cast<uint16_t>(sums[m + j] + x[m + j]);
  for (; m + 8 <= M; m += 8)
    for (int j = 0; j < 8; ++j) sums[m + j] = static_cast<uint16_t>(sums[m + j] + x[m + j]);
  for (; m < M; ++m) sums[m] = static_cast<uint16_t>(sums[m] + x[m]);
}

// One fern pass over samples [begin, end) of a chunk, for one module: applies the previous fern's leaves
// to the residual (when there is one), then sums the residual and the pixels over this fern's leaves.
// Pixel sums accumulate in 16 bits (`narrow`, L × M: an L1-sized table, 8 lanes per SIMD add) and move
// to the chunk's 32-bit sums every 256 samples of a leaf (`pending` counts them; the caller flushes the
// rest at the chunk's end).
inline __attribute__((always_inline)) void FernPassRangeBody(
    int begin, int end, int M, int Q, const uint8_t* __restrict pixel_rows, float* __restrict residual,
    const float* __restrict previous_leaves, const uint8_t* __restrict previous_leaf_of,
    const uint8_t* __restrict leaf_of, ChunkSums& s, uint16_t* __restrict narrow, int* __restrict pending) {
  int32_t* __restrict pixel_sum = s.pixel_sum.data();
  double* __restrict residual_sum = s.residual_sum.data();
  int32_t* __restrict count = s.count.data();
  for (int n = begin; n < end; ++n) {
    if (n + kPassPrefetch < end) {
      // The pass streams two rows per sample; the hardware prefetcher alone left it waiting on them.
      const char* next_pixels = reinterpret_cast<const char*>(pixel_rows + static_cast<size_t>(n + kPassPrefetch) * M);
      for (int byte = 0; byte < M; byte += 64) __builtin_prefetch(next_pixels + byte);
      const char* next_residual = reinterpret_cast<const char*>(residual + static_cast<size_t>(n + kPassPrefetch) * Q);
      for (int byte = 0; byte < Q * 4; byte += 64) __builtin_prefetch(next_residual + byte, 1);
    }
    float* __restrict r = residual + static_cast<size_t>(n) * Q;
    if (previous_leaves) SubtractRow(r, previous_leaves + static_cast<size_t>(previous_leaf_of[n]) * Q, Q);
    const int leaf = leaf_of[n];
    ++count[leaf];
    double* __restrict rs = residual_sum + static_cast<size_t>(leaf) * Q;
    for (int q = 0; q < Q; ++q) rs[q] += r[q];
    uint16_t* __restrict ps = narrow + static_cast<size_t>(leaf) * M;
    const uint8_t* __restrict x = pixel_rows + static_cast<size_t>(n) * M;
    AddPixelRow(ps, x, M);
    if (++pending[leaf] == 256) FlushNarrow(narrow, pixel_sum, leaf, M, pending);  // 257·255 > 2^16
  }
}

#define GOMBF_FERN_PASS_ARGS                                                                          \
  int begin, int end, int M, int Q, const uint8_t *__restrict pixel_rows, float *__restrict residual, \
      const float *__restrict previous_leaves, const uint8_t *__restrict previous_leaf_of,            \
      const uint8_t *__restrict leaf_of, ChunkSums &s, uint16_t *__restrict narrow, int *__restrict pending
void FernPassRangeBaseline(GOMBF_FERN_PASS_ARGS) {
  FernPassRangeBody(begin, end, M, Q, pixel_rows, residual, previous_leaves, previous_leaf_of, leaf_of, s, narrow,
                    pending);
}
// The same code for AVX2 (twice the SIMD width); every sum keeps its order and there are no
// multiplications (nothing to contract into FMA), so results are bit-identical. (An AVX-512 build of
// it measured no faster, with one module or four.)
__attribute__((target("avx2"))) void FernPassRangeAvx2(GOMBF_FERN_PASS_ARGS) {
  FernPassRangeBody(begin, end, M, Q, pixel_rows, residual, previous_leaves, previous_leaf_of, leaf_of, s, narrow,
                    pending);
}
#undef GOMBF_FERN_PASS_ARGS

void FernPassRange(int begin, int end, int M, int Q, const uint8_t* pixel_rows, float* residual,
                   const float* previous_leaves, const uint8_t* previous_leaf_of, const uint8_t* leaf_of, ChunkSums& s,
                   uint16_t* narrow, int* pending) {
  static const auto function = [] {
    return HostSimdLevel() == SimdLevel::kBaseline ? FernPassRangeBaseline : FernPassRangeAvx2;
  }();
  function(begin, end, M, Q, pixel_rows, residual, previous_leaves, previous_leaf_of, leaf_of, s, narrow, pending);
}

// The pass after the last fern: apply it and sum the squared residual per output.
void FinalPassChunk(int begin, int end, int Q, float* __restrict residual, const float* __restrict previous_leaves,
                    const uint8_t* __restrict previous_leaf_of, ChunkSums& s) {
  std::fill(s.squares.begin(), s.squares.end(), 0.0);
  double* __restrict squares = s.squares.data();
  for (int n = begin; n < end; ++n) {
    float* __restrict r = residual + static_cast<size_t>(n) * Q;
    if (previous_leaves) SubtractRow(r, previous_leaves + static_cast<size_t>(previous_leaf_of[n]) * Q, Q);
    for (int q = 0; q < Q; ++q) squares[q] += static_cast<double>(r[q]) * r[q];
  }
}

// product −= XᵀX for the rows × M row-major block X (integer values 0..255, rows ≤ kMomentChunk), by
// row panels of the lower triangle on the float kernel (AVX2 when available): every partial sum is an
// integer below 2^24, so the result is exact whatever the kernel's order. Entries above the diagonal
// outside the diagonal panels stay untouched.
void NegatedLowerGram(const float* x, int rows, int M, Eigen::MatrixXf& product) {
  constexpr int kPanel = 96;
  for (int i0 = 0; i0 < M; i0 += kPanel) {
    const int panel = std::min(kPanel, M - i0);
    GemmSubtract(product.data() + i0, M, {x + i0, 1, M}, {x, M, 1}, panel, i0 + panel, rows);
  }
}

// Row j of ΦᵀΦ's lower triangle: the leaf counts of fern j (its diagonal block) and the co-occurrence
// histogram of fern j with every fern k < j. Four ferns k share one pass over fern j's leaves (one load
// of its leaf per sample for four increments, and four independent histograms, so consecutive
// increments rarely wait on one another; measured 15–20 % less CPU than one fern per pass with four
// interleaved histograms, the increments themselves, ~1.5 cycles each, being the floor). Integer
// counts: the result does not depend on the order.
inline void CountFernRowBody(const uint8_t* __restrict all_leaves, int N, int depth, int j, Eigen::MatrixXf& gram) {
  const int L = 1 << depth;
  const int bins = L * L;
  const uint8_t* __restrict lj = all_leaves + static_cast<size_t>(j) * N;
  thread_local std::vector<uint32_t> histogram;
  histogram.assign(static_cast<size_t>(4) * bins, 0u);
  uint32_t* __restrict h = histogram.data();
  {
    uint32_t* __restrict counts = h;
    for (int n = 0; n < N; ++n) ++counts[lj[n]];
    for (int a = 0; a < L; ++a) gram(j * L + a, j * L + a) = static_cast<float>(counts[a]);
    std::fill_n(counts, L, 0u);
  }
  for (int k0 = 0; k0 < j; k0 += 4) {
    const int group = std::min(4, j - k0);
    const uint8_t* __restrict l0 = all_leaves + static_cast<size_t>(k0) * N;
    uint32_t* __restrict h0 = h;
    uint32_t* __restrict h1 = h + bins;
    uint32_t* __restrict h2 = h + 2 * bins;
    uint32_t* __restrict h3 = h + 3 * bins;
    if (group == 4) {
      const uint8_t* __restrict l1 = l0 + N;
      const uint8_t* __restrict l2 = l1 + N;
      const uint8_t* __restrict l3 = l2 + N;
      for (int n = 0; n < N; ++n) {
        const unsigned code = static_cast<unsigned>(lj[n]) << depth;
        ++h0[code | l0[n]];
        ++h1[code | l1[n]];
        ++h2[code | l2[n]];
        ++h3[code | l3[n]];
      }
    } else {
      for (int g = 0; g < group; ++g) {
        const uint8_t* __restrict lk = l0 + static_cast<size_t>(g) * N;
        uint32_t* __restrict hg = h + static_cast<size_t>(g) * bins;
        for (int n = 0; n < N; ++n) ++hg[(static_cast<unsigned>(lj[n]) << depth) | lk[n]];
      }
    }
    for (int g = 0; g < group; ++g) {
      uint32_t* __restrict hg = h + static_cast<size_t>(g) * bins;
      const int k = k0 + g;
      for (int b = 0; b < L; ++b) {  // column k·L + b, rows j·L + a: contiguous in the column-major gram
        float* __restrict column = &gram(j * L, k * L + b);
        for (int a = 0; a < L; ++a) column[a] = static_cast<float>(hg[a * L + b]);
      }
      std::fill_n(hg, bins, 0u);
    }
  }
}

void CountFernRow(const uint8_t* all_leaves, int N, int depth, int j, Eigen::MatrixXf& gram) {
  CountFernRowBody(all_leaves, N, depth, j, gram);
}

// s += y (always inlined, so it takes the vector width of the caller's target).
inline __attribute__((always_inline)) void AddTargetRow(float* __restrict s, const float* __restrict y, int count) {
  for (int p = 0; p < count; ++p) s[p] += y[p];
}

// ΦᵀY rows of fern group g (kRhsFernGroup ferns): per block of kRhsBlock samples the float sums of the
// target rows over each leaf, added to double totals block by block. Additions only, in the same order on
// every SIMD level, so the AVX2 build gives the same bits as the baseline one.
inline __attribute__((always_inline)) void LeafTargetSumsBody(const uint8_t* __restrict all_leaves, int N, int K,
                                                              int depth, int g, const RowMajorMatrixXf& target_rows,
                                                              Eigen::MatrixXd& rhs) {
  const int L = 1 << depth;
  const int P = static_cast<int>(target_rows.cols());
  const int first = g * kRhsFernGroup;
  const int count = std::min(kRhsFernGroup, K - first);
  std::vector<float> block_sum(static_cast<size_t>(count) * L * P);
  std::vector<double> total(static_cast<size_t>(count) * L * P, 0.0);
  const float* __restrict y = target_rows.data();
  for (int begin = 0; begin < N; begin += kRhsBlock) {
    const int end = std::min(N, begin + kRhsBlock);
    std::fill(block_sum.begin(), block_sum.end(), 0.f);
    // Steps of kRhsStep samples for every fern of the group: the step's target rows stay in L2 while
    // the group's ferns re-read them (each sum still takes its samples in order, so the bits are those
    // of one fern after the other over the whole block).
    for (int step = begin; step < end; step += kRhsStep) {
      const int step_end = std::min(end, step + kRhsStep);
      for (int f = 0; f < count; ++f) {
        const uint8_t* __restrict leaves = all_leaves + static_cast<size_t>(first + f) * N;
        float* __restrict fern_sum = block_sum.data() + static_cast<size_t>(f) * L * P;
        for (int n = step; n < step_end; ++n)
          AddTargetRow(fern_sum + static_cast<size_t>(leaves[n]) * P, y + static_cast<size_t>(n) * P, P);
      }
    }
    double* __restrict t = total.data();
    const float* __restrict b = block_sum.data();
    for (size_t i = 0; i < total.size(); ++i) t[i] += b[i];
  }
  for (int f = 0; f < count; ++f)
    for (int l = 0; l < L; ++l)
      for (int p = 0; p < P; ++p) rhs((first + f) * L + l, p) = total[(static_cast<size_t>(f) * L + l) * P + p];
}

void LeafTargetSumsBaseline(const uint8_t* all_leaves, int N, int K, int depth, int g,
                            const RowMajorMatrixXf& target_rows, Eigen::MatrixXd& rhs) {
  LeafTargetSumsBody(all_leaves, N, K, depth, g, target_rows, rhs);
}
__attribute__((target("avx2"))) void LeafTargetSumsAvx2(const uint8_t* all_leaves, int N, int K, int depth, int g,
                                                        const RowMajorMatrixXf& target_rows, Eigen::MatrixXd& rhs) {
  LeafTargetSumsBody(all_leaves, N, K, depth, g, target_rows, rhs);
}

void LeafTargetSums(const uint8_t* all_leaves, int N, int K, int depth, int g, const RowMajorMatrixXf& target_rows,
                    Eigen::MatrixXd& rhs) {
  static const auto function = [] {
    return HostSimdLevel() == SimdLevel::kBaseline ? LeafTargetSumsBaseline : LeafTargetSumsAvx2;
  }();
  function(all_leaves, N, K, depth, g, target_rows, rhs);
}

}  // namespace

void TaskLoop(int items, const std::function<void(int)>& body) {
#pragma omp taskloop num_tasks(TaskCount(items)) default(shared)
  for (int i = 0; i < items; ++i) body(i);
}

void ParallelTasks(int threads, const std::function<void()>& work) {
  const int eigen_threads = Eigen::nbThreads();
  const bool eigen_automatic = eigen_threads == omp_get_max_threads();
  Eigen::setNbThreads(1);
  std::exception_ptr error;
#pragma omp parallel num_threads(std::max(1, threads))
#pragma omp single
  {
    try {
      work();
    } catch (...) {
      error = std::current_exception();
    }
  }
  Eigen::setNbThreads(eigen_automatic ? -1 : eigen_threads);
  if (error) std::rethrow_exception(error);
}

PixelStatistics ComputePixelStatistics(const FeatureMatrix& pixels) {
  const int N = pixels.num_samples;
  const int M = pixels.num_features;
  PixelStatistics stats;
  stats.num_samples = N;
  stats.num_features = M;
  stats.by_feature.resize(static_cast<size_t>(N) * M);

  // Second moments as exact integer sums: one accumulator per thread is order-independent.
  const int team = omp_get_num_threads();
  std::vector<Eigen::MatrixXd> moments(team, Eigen::MatrixXd::Zero(M, M));
  std::vector<Eigen::VectorXd> sums(team, Eigen::VectorXd::Zero(M));
  std::vector<RowMajorMatrixXf> blocks(team, RowMajorMatrixXf(kMomentChunk, M));
  std::vector<Eigen::MatrixXf> products(team, Eigen::MatrixXf(M, M));
  const int chunks = NumChunks(N, kMomentChunk);
  uint8_t* by_feature = stats.by_feature.data();
  TaskLoop(chunks, [&](int c) {
    const int thread = omp_get_thread_num();
    const int begin = c * kMomentChunk;
    const int rows = std::min(kMomentChunk, N - begin);
    RowMajorMatrixXf& block = blocks[thread];
    for (int r = 0; r < rows; ++r) {
      const uint8_t* x = pixels.row(begin + r);
      float* out = block.row(r).data();
      for (int m = 0; m < M; ++m) out[m] = x[m];
    }
    auto used = block.topRows(rows);
    Eigen::MatrixXf& product = products[thread];
    product.setZero();
    NegatedLowerGram(block.data(), rows, M, product);  // −XᵀX on and below the diagonal blocks, exact
    moments[thread] -= product.cast<double>();
    sums[thread] += used.colwise().sum().transpose().cast<double>();
    for (int m = 0; m < M; ++m) {
      uint8_t* column = by_feature + static_cast<size_t>(m) * N + begin;
      for (int r = 0; r < rows; ++r) column[r] = pixels.row(begin + r)[m];
    }
  });
  Eigen::MatrixXd moment = Eigen::MatrixXd::Zero(M, M);
  stats.sum = Eigen::VectorXd::Zero(M);
  for (int t = 0; t < team; ++t) {
    moment += moments[t];
    stats.sum += sums[t];
  }
  stats.covariance.resize(M, M);
  for (int b = 0; b < M; ++b) {
    for (int a = b; a < M; ++a) {
      const double c = (moment(a, b) - stats.sum[a] * stats.sum[b] / N) / N;
      stats.covariance(a, b) = c;
      stats.covariance(b, a) = c;
    }
  }
  return stats;
}

std::pair<int, int> SelectPixelPair(const Eigen::VectorXd& cov_with_target, const Eigen::MatrixXd& pixel_covariance,
                                    int num_samples) {
  const int M = static_cast<int>(cov_with_target.size());
  // The variance of a difference of 8-bit pixels that differ in at least one of N samples is at least
  // about 1/N; anything below half of that is rounding noise of an identical pair.
  const double min_variance = 0.5 / std::max(1, num_samples);
  double best = -1.0;
  std::pair<int, int> chosen{0, std::min(1, M - 1)};
  const double* c = cov_with_target.data();
  for (int a = 0; a < M; ++a) {
    const double ca = c[a];
    const double vaa = pixel_covariance(a, a);
    const double* column_a = pixel_covariance.col(a).data();
    for (int b = a + 1; b < M; ++b) {
      const double variance = vaa + pixel_covariance(b, b) - 2.0 * column_a[b];
      const double d = ca - c[b];
      // corr² ∝ d² / variance (var(y) is the same for every pair)
      if (variance > min_variance && d * d > best * variance) {
        best = d * d / variance;
        chosen = {a, b};
      }
    }
  }
  return chosen;
}

namespace {

// Samples per step of the joint fern pass: each module runs this many samples in turn, so the pixel
// rows it reads stay in L2 for the next module (128 × M = 75 KB at M = 600, plus every module's
// residual rows and 16-bit leaf sums).
constexpr int kModuleStep = 128;

// One module's boosted ferns while they are trained.
struct ModuleTraining {
  FernModule spec;
  BoostedFerns out;
  uint8_t* training_leaf = nullptr;                              // K × N, inside ModularBoostedFerns::training_leaf
  std::vector<float, HugePageScratchAllocator<float>> residual;  // N × Q, row-major (starts as the targets)
  Eigen::MatrixXd pixel_residual;  // Σ_n x_n r_nᵀ (M × Q), kept up to date analytically
  Eigen::VectorXd residual_total;  // Σ_n r_n (Q)
  std::vector<ChunkSums> chunk_sums;
  const float* previous_leaves = nullptr;  // the fern whose update the next pass applies
  const uint8_t* previous_leaf_of = nullptr;
};

// Picks fern k's F node tests by ESR's correlation-based selection and sets every sample's leaf bits.
void SelectFernTests(ModuleTraining& module, int k, const PixelStatistics& stats, const FernTrainingOptions& options,
                     uint64_t seed) {
  const int N = stats.num_samples;
  const int M = stats.num_features;
  const int Q = module.spec.num_outputs;
  const int F = options.depth;
  Rng rng(SeedForItem(seed, module.spec.stream, static_cast<uint64_t>(k)));
  uint8_t* leaf_of = module.training_leaf + static_cast<size_t>(k) * N;
  std::fill_n(leaf_of, N, uint8_t{0});
  Eigen::VectorXd direction(Q);
  Eigen::VectorXd cov_with_target(M);
  for (int f = 0; f < F; ++f) {
    // y = R·direction; cov(x_i, y) = (Σ x_i y − Σx_i Σy / N) / N for every pixel at once.
    for (int q = 0; q < Q; ++q) direction[q] = StandardNormal(rng);
    const double y_total = module.residual_total.dot(direction);
    cov_with_target.noalias() = module.pixel_residual * direction;
    cov_with_target = (cov_with_target - stats.sum * (y_total / N)) / N;
    const auto [a, b] = SelectPixelPair(cov_with_target, stats.covariance, N);
    const int max_difference = MaxAbsDifference(stats.column(a), stats.column(b), N);
    const double range = options.threshold_fraction * max_difference;
    // Differences are integers, so d > t ⇔ d > floor(t): the stored threshold is exact.
    const int threshold = static_cast<int>(std::floor(UniformDouble(rng, -range, range)));
    module.out.tests[static_cast<size_t>(k) * F + f] = {static_cast<uint16_t>(a), static_cast<uint16_t>(b),
                                                        static_cast<int16_t>(threshold)};
    SetLeafBit(stats.column(a), stats.column(b), N, threshold, f, leaf_of);
  }
}

// Fern k's leaves (ESR's shrinkage) from the chunk sums of its pass, then the analytic update of
// Σ x rᵀ and Σ r for the module's next fern.
void FinishFern(ModuleTraining& module, int k, int N, int M, const FernTrainingOptions& options) {
  const int Q = module.spec.num_outputs;
  const int L = 1 << options.depth;
  std::vector<int64_t> leaf_count(L, 0);
  std::vector<int64_t> leaf_pixel_sum(static_cast<size_t>(L) * M, 0);
  Eigen::MatrixXd leaf_residual_sum = Eigen::MatrixXd::Zero(Q, L);  // column l: Σ residual over leaf l
  for (const ChunkSums& s : module.chunk_sums) {
    for (int l = 0; l < L; ++l) leaf_count[l] += s.count[l];
    for (size_t i = 0; i < leaf_pixel_sum.size(); ++i) leaf_pixel_sum[i] += s.pixel_sum[i];
    leaf_residual_sum += Eigen::Map<const Eigen::MatrixXd>(s.residual_sum.data(), Q, L);
  }
  float* w = module.out.leaves.data() + static_cast<size_t>(k) * L * Q;
  Eigen::VectorXd count(L);
  for (int l = 0; l < L; ++l) {
    count[l] = static_cast<double>(leaf_count[l]);
    const double denominator = count[l] + options.shrinkage;
    for (int q = 0; q < Q; ++q)
      w[static_cast<size_t>(l) * Q + q] =
          denominator > 0 ? static_cast<float>(leaf_residual_sum(q, l) / denominator) : 0.f;
  }
  const Eigen::MatrixXd w_double = Eigen::Map<const RowMajorMatrixXf>(w, L, Q).cast<double>();  // L × Q as used
  const Eigen::MatrixXd pixel_sum =
      Eigen::Map<const Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic>>(leaf_pixel_sum.data(), M, L)
          .cast<double>();
  module.pixel_residual.noalias() -= pixel_sum * w_double;
  module.residual_total.noalias() -= w_double.transpose() * count;
  module.previous_leaves = w;
  module.previous_leaf_of = module.training_leaf + static_cast<size_t>(k) * N;
}

// Fern k's pass over chunk c for every module that has a fern k, in steps of kModuleStep samples.
void JointFernPassChunk(std::vector<ModuleTraining*>& active, int k, int c, int N, int M, int L,
                        const uint8_t* pixel_rows) {
  const int begin = c * kSampleChunk;
  const int end = std::min(N, begin + kSampleChunk);
  const size_t table = static_cast<size_t>(L) * M;
  thread_local std::vector<uint16_t> narrow;
  thread_local std::vector<int> pending;
  narrow.assign(table * active.size(), 0);
  pending.assign(static_cast<size_t>(L) * active.size(), 0);
  for (ModuleTraining* module : active) {
    ChunkSums& s = module->chunk_sums[c];
    std::fill(s.count.begin(), s.count.end(), 0);
    std::fill(s.pixel_sum.begin(), s.pixel_sum.end(), 0);
    std::fill(s.residual_sum.begin(), s.residual_sum.end(), 0.0);
  }
  for (int step = begin; step < end; step += kModuleStep) {
    const int step_end = std::min(end, step + kModuleStep);
    for (size_t i = 0; i < active.size(); ++i) {
      ModuleTraining& module = *active[i];
      FernPassRange(step, step_end, M, module.spec.num_outputs, pixel_rows, module.residual.data(),
                    module.previous_leaves, module.previous_leaf_of, module.training_leaf + static_cast<size_t>(k) * N,
                    module.chunk_sums[c], narrow.data() + i * table, pending.data() + i * L);
    }
  }
  for (size_t i = 0; i < active.size(); ++i)
    for (int l = 0; l < L; ++l)
      if (pending[i * L + l])
        FlushNarrow(narrow.data() + i * table, active[i]->chunk_sums[c].pixel_sum.data(), l, M, pending.data() + i * L);
}

}  // namespace

ModularBoostedFerns TrainModularBoostedFerns(const FeatureMatrix& pixels, const PixelStatistics& stats,
                                             const Eigen::MatrixXf& targets, const std::vector<FernModule>& modules,
                                             const FernTrainingOptions& options, uint64_t seed) {
  const int N = pixels.num_samples;
  const int M = pixels.num_features;
  const int F = options.depth;
  const int L = 1 << F;
  const int chunks = NumChunks(N, kSampleChunk);
  const int num_modules = static_cast<int>(modules.size());
  ModularBoostedFerns result;
  std::vector<ModuleTraining> training(modules.size());
  int most_ferns = 0;
  size_t total_ferns = 0;
  for (int i = 0; i < num_modules; ++i) {
    const FernModule& spec = modules[i];
    GOMBF_CHECK(spec.num_outputs >= 1 && spec.first_output >= 0 &&
                    spec.first_output + spec.num_outputs <= targets.cols() && spec.ferns >= 0,
                "boosted ferns: module {} (columns {}..{}, {} ferns) does not fit {} target columns", i,
                spec.first_output, spec.first_output + spec.num_outputs - 1, spec.ferns, targets.cols());
    most_ferns = std::max(most_ferns, spec.ferns);
    total_ferns += static_cast<size_t>(spec.ferns);
  }
  result.training_leaf.resize(total_ferns * N);  // each fern's row is cleared by its own selection
  size_t fern_offset = 0;
  for (int i = 0; i < num_modules; ++i) {
    ModuleTraining& module = training[i];
    module.spec = modules[i];
    const int Q = module.spec.num_outputs, K = module.spec.ferns;
    module.out.depth = F;
    module.out.num_outputs = Q;
    module.out.tests.resize(static_cast<size_t>(K) * F);
    module.out.leaves.assign(static_cast<size_t>(K) * L * Q, 0.f);
    module.training_leaf = result.training_leaf.data() + fern_offset * N;
    fern_offset += static_cast<size_t>(K);
    module.residual.resize(static_cast<size_t>(N) * Q);  // filled by the first pass below
    module.chunk_sums.resize(chunks);
    for (ChunkSums& s : module.chunk_sums) {
      s.count.resize(L);
      s.pixel_sum.resize(static_cast<size_t>(L) * M);
      s.residual_sum.resize(static_cast<size_t>(L) * Q);
      s.squares.resize(Q);
    }
  }

  // Σ_n x_n r_nᵀ and Σ_n r_n of every module: after this pass they are kept up to date analytically from
  // each fern's per-leaf pixel sums, so feature selection never touches the samples again.
  {
    std::vector<Eigen::MatrixXd> partial(static_cast<size_t>(num_modules) * chunks);
    std::vector<Eigen::VectorXd> partial_total(partial.size());
    TaskLoop(chunks, [&](int c) {
      const int begin = c * kSampleChunk;
      const int rows = std::min(kSampleChunk, N - begin);
      RowMajorMatrixXf x(rows, M);  // the chunk's pixels, converted once for every module
      for (int r = 0; r < rows; ++r) {
        const uint8_t* row = pixels.row(begin + r);
        for (int m = 0; m < M; ++m) x(r, m) = row[m];
      }
      for (int i = 0; i < num_modules; ++i) {
        ModuleTraining& module = training[i];
        const int Q = module.spec.num_outputs;
        for (int q = 0; q < Q; ++q) {
          const float* column = targets.col(module.spec.first_output + q).data();
          for (int n = begin; n < begin + rows; ++n) module.residual[static_cast<size_t>(n) * Q + q] = column[n];
        }
        Eigen::Map<const RowMajorMatrixXf> r_block(module.residual.data() + static_cast<size_t>(begin) * Q, rows, Q);
        Eigen::MatrixXf product = Eigen::MatrixXf::Zero(M, Q);  // −Xᵀ R, 256 samples per kernel call
        for (int p0 = 0; p0 < rows; p0 += kMomentChunk)
          GemmSubtract(product.data(), M, {x.data() + static_cast<size_t>(p0) * M, 1, M},
                       {r_block.data() + static_cast<size_t>(p0) * Q, Q, 1}, M, Q, std::min(kMomentChunk, rows - p0));
        partial[static_cast<size_t>(i) * chunks + c] = -product.cast<double>();
        partial_total[static_cast<size_t>(i) * chunks + c] = r_block.colwise().sum().transpose().cast<double>();
      }
    });
    for (int i = 0; i < num_modules; ++i) {
      ModuleTraining& module = training[i];
      module.pixel_residual = Eigen::MatrixXd::Zero(M, module.spec.num_outputs);
      module.residual_total = Eigen::VectorXd::Zero(module.spec.num_outputs);
      for (int c = 0; c < chunks; ++c) {
        module.pixel_residual += partial[static_cast<size_t>(i) * chunks + c];
        module.residual_total += partial_total[static_cast<size_t>(i) * chunks + c];
      }
    }
  }

  std::vector<ModuleTraining*> active;
  for (int k = 0; k < most_ferns; ++k) {
    active.clear();
    for (ModuleTraining& module : training)
      if (k < module.spec.ferns) active.push_back(&module);
    const int count = static_cast<int>(active.size());
    TaskLoop(count, [&](int i) { SelectFernTests(*active[i], k, stats, options, seed); });
    TaskLoop(chunks, [&](int c) { JointFernPassChunk(active, k, c, N, M, L, pixels.values.data()); });
    TaskLoop(count, [&](int i) { FinishFern(*active[i], k, N, M, options); });
  }

  // Apply each module's last fern and measure what is left.
  TaskLoop(num_modules * chunks, [&](int item) {
    ModuleTraining& module = training[item / chunks];
    const int c = item % chunks;
    FinalPassChunk(c * kSampleChunk, std::min(N, (c + 1) * kSampleChunk), module.spec.num_outputs,
                   module.residual.data(), module.previous_leaves, module.previous_leaf_of, module.chunk_sums[c]);
  });
  result.modules.reserve(training.size());
  for (ModuleTraining& module : training) {
    module.out.residual_sum_squares = Eigen::VectorXd::Zero(module.spec.num_outputs);
    for (int c = 0; c < chunks; ++c)
      module.out.residual_sum_squares +=
          Eigen::Map<const Eigen::VectorXd>(module.chunk_sums[c].squares.data(), module.spec.num_outputs);
    result.modules.push_back(std::move(module.out));
  }
  return result;
}

namespace {

template <typename Matrix>
void BlockedCholeskyImpl(Matrix& matrix, const char* what) {
  using Scalar = typename Matrix::Scalar;
  using Dense = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const int n = static_cast<int>(matrix.rows());
  const long ld = matrix.outerStride();
  const int blocks = NumChunks(n, kCholeskyBlock);
  auto start = [](int block) { return block * kCholeskyBlock; };
  auto size = [n](int block) { return std::min(kCholeskyBlock, n - block * kCholeskyBlock); };
  std::vector<std::pair<int, int>> tiles;
  for (int j = 0; j < blocks; ++j) {
    const int j0 = start(j), bj = size(j);
    Eigen::Ref<Dense> diagonal = matrix.block(j0, j0, bj, bj);
    Eigen::LLT<Eigen::Ref<Dense>, Eigen::Lower> llt(diagonal);  // in place, lower triangle
    GOMBF_CHECK(llt.info() == Eigen::Success, "{}: the matrix is not positive definite (diagonal block {} of {})", what,
                j + 1, blocks);
    // Panel L_ij = A_ij · L_jj^{-T}, as a product with the explicit inverse so it runs on the fast kernel
    // (the diagonal blocks are well conditioned: their condition number is the square root of A_jj's).
    Dense inverse_transpose = Dense::Identity(bj, bj);
    matrix.block(j0, j0, bj, bj).template triangularView<Eigen::Lower>().solveInPlace(inverse_transpose);
    inverse_transpose = (-inverse_transpose.transpose()).eval();  // −L_jj^{-T}: GemmSubtract subtracts
    TaskLoop(blocks - (j + 1), [&](int item) {
      const int i = j + 1 + item;
      const int i0 = start(i), bi = size(i);
      Dense panel = Dense::Zero(bi, bj);
      GemmSubtract(panel.data(), bi, {&matrix(i0, j0), 1, ld}, {inverse_transpose.data(), 1, bj}, bi, bj, bj);
      matrix.block(i0, j0, bi, bj) = panel;
    });
    // Trailing update of the lower triangle: A_ik −= L_ij · L_kjᵀ, one task per tile.
    tiles.clear();
    for (int i = j + 1; i < blocks; ++i)
      for (int k = j + 1; k <= i; ++k) tiles.emplace_back(i, k);
    const int num_tiles = static_cast<int>(tiles.size());
    TaskLoop(num_tiles, [&](int t) {
      const int i = tiles[t].first, k = tiles[t].second;
      GemmSubtract(&matrix(start(i), start(k)), ld, {&matrix(start(i), j0), 1, ld}, {&matrix(start(k), j0), ld, 1},
                   size(i), size(k), bj);
    });
  }
}

template <typename Matrix>
void CholeskySolveInPlaceImpl(const Matrix& factor, Matrix& rhs) {
  const int n = static_cast<int>(factor.rows());
  const long ld = factor.outerStride();
  const long ldr = rhs.outerStride();
  const int columns = static_cast<int>(rhs.cols());
  const int groups = std::min(columns, kSolveColumnBlocks);
  const int blocks = NumChunks(n, kCholeskyBlock);
  auto start = [](int block) { return block * kCholeskyBlock; };
  auto size = [n](int block) { return std::min(kCholeskyBlock, n - block * kCholeskyBlock); };
  // Block forward then backward substitution; the off-diagonal products run on the fast kernel.
  TaskLoop(groups, [&](int g) {
    const int c0 = static_cast<int>(static_cast<int64_t>(columns) * g / groups);
    const int nc = static_cast<int>(static_cast<int64_t>(columns) * (g + 1) / groups) - c0;
    for (int i = 0; i < blocks; ++i) {  // L Z = B
      const int i0 = start(i), bi = size(i);
      for (int j = 0; j < i; ++j)
        GemmSubtract(&rhs(i0, c0), ldr, {&factor(i0, start(j)), 1, ld}, {&rhs(start(j), c0), 1, ldr}, bi, nc, size(j));
      auto x = rhs.block(i0, c0, bi, nc);
      factor.block(i0, i0, bi, bi).template triangularView<Eigen::Lower>().solveInPlace(x);
    }
    for (int i = blocks - 1; i >= 0; --i) {  // Lᵀ X = Z
      const int i0 = start(i), bi = size(i);
      for (int j = i + 1; j < blocks; ++j)
        GemmSubtract(&rhs(i0, c0), ldr, {&factor(start(j), i0), ld, 1}, {&rhs(start(j), c0), 1, ldr}, bi, nc, size(j));
      auto x = rhs.block(i0, c0, bi, nc);
      factor.block(i0, i0, bi, bi).template triangularView<Eigen::Lower>().transpose().solveInPlace(x);
    }
  });
}

}  // namespace

void BlockedCholesky(Eigen::MatrixXd& matrix, const char* what) { BlockedCholeskyImpl(matrix, what); }
void BlockedCholesky(Eigen::MatrixXf& matrix, const char* what) { BlockedCholeskyImpl(matrix, what); }
void CholeskySolveInPlace(const Eigen::MatrixXd& factor, Eigen::MatrixXd& rhs) {
  CholeskySolveInPlaceImpl(factor, rhs);
}
void CholeskySolveInPlace(const Eigen::MatrixXf& factor, Eigen::MatrixXf& rhs) {
  CholeskySolveInPlaceImpl(factor, rhs);
}

namespace {

// The part of a D × D matrix that BlockedCholesky and CholeskySolveInPlace read: in column c, the rows
// from the start of c's kCholeskyBlock tile down (the lower triangle, and the diagonal tiles whole).
// The rest, the upper triangle outside the diagonal tiles, is never written or read: the ridge system's
// matrix is fresh memory, and faulting in its pages (about 2 ms per MiB on a virtual machine) cost more
// than a second when one thread zeroed all of it.
int FirstRowRead(int column) { return column / kCholeskyBlock * kCholeskyBlock; }

// Sizes `matrix` D × D on pages advised as huge and sets that region column by column,
// set(segment, column, first_row), in a task loop, so both threads touch its fresh pages.
template <typename Matrix, typename Set>
void SetCholeskyRegion(Matrix& matrix, int D, const Set& set) {
  matrix.resize(D, D);
  AdviseHugePages(matrix.data(), static_cast<size_t>(matrix.size()) * sizeof(typename Matrix::Scalar));
  TaskLoop(NumChunks(D, kCholeskyBlock), [&](int t) {
    for (int c = t * kCholeskyBlock; c < std::min(D, (t + 1) * kCholeskyBlock); ++c) {
      const int first = FirstRowRead(c);
      set(matrix.col(c).segment(first, D - first), c, first);
    }
  });
}

// to = from on that region.
template <typename To, typename From>
void CopyCholeskyRegion(const From& from, To& to) {
  const int D = static_cast<int>(from.rows());
  SetCholeskyRegion(to, D, [&](auto segment, int c, int first) {
    segment = from.col(c).segment(first, D - first).template cast<typename To::Scalar>();
  });
}

}  // namespace

RidgeSystem BuildRidgeSystem(std::span<const uint8_t> training_leaf, int num_ferns, int depth,
                             const Eigen::MatrixXf& targets) {
  const int N = static_cast<int>(targets.rows());
  const int P = static_cast<int>(targets.cols());
  const int K = num_ferns;
  const int L = 1 << depth;
  const int D = K * L;
  GOMBF_CHECK(training_leaf.size() == static_cast<size_t>(K) * N,
              "global refit: {} leaf indices for {} ferns × {} samples", training_leaf.size(), K, N);
  // Wall and process CPU time for the debug log: on a shared machine the wall time says little.
  Stopwatch clock;

  // ΦᵀΦ, lower triangle: block (j, k) counts the samples in leaf a of fern j and leaf b of fern k. The
  // diagonal blocks are diagonal (a fern's leaves are exclusive). Integer counts: any order is exact.
  RidgeSystem system;
  system.num_samples = N;
  system.depth = depth;
  Eigen::MatrixXf& gram = system.gram;
  SetCholeskyRegion(gram, D, [](auto segment, int, int) { segment.setZero(); });
  TaskLoop(K, [&](int i) { CountFernRow(training_leaf.data(), N, depth, K - 1 - i, gram); });  // costliest rows first

  const TimeSpan gram_time = clock.Lap();
  // ΦᵀY: per fern, the sum of the targets over each leaf. Samples row-major so a leaf adds whole rows;
  // float sums over blocks of kRhsBlock samples, then double, in a fixed order.
  RowMajorMatrixXf target_rows(N, P);
  AdviseHugePages(target_rows.data(), static_cast<size_t>(target_rows.size()) * sizeof(float));
  TaskLoop(NumChunks(N, kSampleChunk), [&](int c) {
    const int begin = c * kSampleChunk, rows = std::min(kSampleChunk, N - begin);
    target_rows.middleRows(begin, rows) = targets.middleRows(begin, rows);
  });
  system.rhs.resize(D, P);
  Eigen::MatrixXd& rhs = system.rhs;
  const int groups = NumChunks(K, kRhsFernGroup);
  TaskLoop(groups, [&](int g) { LeafTargetSums(training_leaf.data(), N, K, depth, g, target_rows, rhs); });

  const TimeSpan rhs_time = clock.Lap();
  system.target_squares = targets.cast<double>().colwise().squaredNorm().transpose();
  spdlog::debug("ridge system of {} leaves × {} outputs: ΦᵀΦ {:.2f} s ({:.2f} s CPU), ΦᵀY {:.2f} s ({:.2f} s CPU)", D,
                P, gram_time.wall_seconds, gram_time.cpu_seconds, rhs_time.wall_seconds, rhs_time.cpu_seconds);
  return system;
}

std::vector<float> SolveRidgeSystem(RidgeSystem& system, double ridge_lambda, bool keep_system,
                                    Eigen::VectorXd* residual_sum_squares) {
  Stopwatch clock;
  const int D = static_cast<int>(system.gram.rows());
  const int P = static_cast<int>(system.rhs.cols());
  // λ relative to the mean diagonal of ΦᵀΦ (the mean leaf population N / 2^F), so its strength does not
  // change with N or K.
  const double lambda = ridge_lambda * static_cast<double>(system.num_samples) / (1 << system.depth);
  // Single precision: twice the flops per instruction and half the memory of double. Its errors are
  // largest along the directions ΦᵀΦ nearly annihilates (e.g. a constant added to every leaf of one
  // fern and subtracted from another's), which change no prediction; measured: training and held-out
  // RMSE unchanged to 4 digits (docs/stage-regressor.md). The smallest pivots are about λ, so a very
  // small ridge λ (relative < kSinglePrecisionMinLambda) is factorised in double as before.
  const bool single = ridge_lambda >= kSinglePrecisionMinLambda;
  Eigen::MatrixXf solution_float;
  Eigen::MatrixXd solution_double;
  TimeSpan cholesky_time;
  if (single) {
    Eigen::MatrixXf copy;
    if (keep_system) CopyCholeskyRegion(system.gram, copy);
    Eigen::MatrixXf& factor = keep_system ? copy : system.gram;
    for (int i = 0; i < D; ++i) factor(i, i) = static_cast<float>(static_cast<double>(factor(i, i)) + lambda);
    BlockedCholesky(factor, "GoMBF global optimisation (ΦᵀΦ + λI)");
    cholesky_time = clock.Lap();
    solution_float = system.rhs.cast<float>();
    CholeskySolveInPlace(factor, solution_float);
  } else {
    Eigen::MatrixXd factor;
    CopyCholeskyRegion(system.gram, factor);
    if (!keep_system) system.gram = Eigen::MatrixXf();
    for (int i = 0; i < D; ++i) factor(i, i) += lambda;
    BlockedCholesky(factor, "GoMBF global optimisation (ΦᵀΦ + λI)");
    cholesky_time = clock.Lap();
    solution_double = system.rhs;
    CholeskySolveInPlace(factor, solution_double);
  }
  const auto solution = [&](int i, int p) {
    return single ? static_cast<double>(solution_float(i, p)) : solution_double(i, p);
  };
  if (residual_sum_squares) {
    residual_sum_squares->resize(P);
    for (int p = 0; p < P; ++p) {
      double dot = 0, squares = 0;
      for (int i = 0; i < D; ++i) {
        const double w = solution(i, p);
        dot += w * system.rhs(i, p);
        squares += w * w;
      }
      (*residual_sum_squares)[p] = std::max(0.0, system.target_squares[p] - dot - lambda * squares);
    }
  }
  if (!keep_system) system = RidgeSystem();
  const TimeSpan solve_time = clock.Elapsed();
  spdlog::debug("ridge solve (λ = {}, {}, {} kernel): Cholesky {:.2f} s ({:.2f} s CPU), solve {:.2f} s ({:.2f} s CPU)",
                ridge_lambda, single ? "float" : "double", single ? GemmKernelNameFloat() : GemmKernelName(),
                cholesky_time.wall_seconds, cholesky_time.cpu_seconds, solve_time.wall_seconds, solve_time.cpu_seconds);

  std::vector<float> leaves(static_cast<size_t>(D) * P);
  for (int p = 0; p < P; ++p)
    for (int i = 0; i < D; ++i) leaves[static_cast<size_t>(i) * P + p] = static_cast<float>(solution(i, p));
  return leaves;
}

std::vector<float> GlobalLeafRefit(std::span<const uint8_t> training_leaf, int num_ferns, int depth,
                                   const Eigen::MatrixXf& targets, double ridge_lambda,
                                   Eigen::VectorXd* residual_sum_squares) {
  RidgeSystem system = BuildRidgeSystem(training_leaf, num_ferns, depth, targets);
  return SolveRidgeSystem(system, ridge_lambda, false, residual_sum_squares);
}

}  // namespace gombf::fern_detail
