#include "gombf/regression/stage_regressor.h"

#include <omp.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"
#include "gombf/core/simd_level.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"
#include "gombf/regression/detail/fern_training.h"

namespace gombf {

namespace {

constexpr uint32_t kStageTag = 0x47545347;  // "GSTG" little-endian
constexpr uint32_t kStageVersion = 1;
// Randomness streams of the boosted ferns: ESR's one, then one per modality (stream 1 + modality).
constexpr uint64_t kEsrStream = 0x45535200;

// Σ over leaves of one fern's row into an accumulator, for each leaf representation.
template <typename Leaf, typename Accumulator>
inline __attribute__((always_inline)) void AddRow(const Leaf* __restrict row, Accumulator* __restrict acc, int count) {
  for (int p = 0; p < count; ++p) acc[p] += static_cast<Accumulator>(row[p]);
}

// acc += add − subtract, exact in integers.
template <typename Leaf, typename Accumulator>
inline __attribute__((always_inline)) void AddRowDifference(const Leaf* __restrict add, const Leaf* __restrict subtract,
                                                            Accumulator* __restrict acc, int count) {
  for (int p = 0; p < count; ++p) acc[p] += static_cast<Accumulator>(add[p]) - static_cast<Accumulator>(subtract[p]);
}

// The leaf most of `count` samples reached (ties: the lowest index). Any choice gives the same sums (see
// AccumulateLeaves); the most frequent one means the fewest row differences. With up to 32 leaves and
// 255 samples the counts are 32 byte lanes of one vector, so no count waits on the store of the one
// before (a scalar histogram did: the tracker's starts mostly reach the same leaf).
inline __attribute__((always_inline)) int MostFrequentLeaf(const uint8_t* leaf_of, int count, int leaves) {
  typedef uint8_t LeafCounts __attribute__((vector_size(32)));
  if (leaves <= 32 && count <= 255) {
    LeafCounts counts = {};
    const LeafCounts index = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15,
                              16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};
    for (int n = 0; n < count; ++n) counts -= reinterpret_cast<LeafCounts>(index == leaf_of[n]);  // lanes −1 or 0
    // The largest count in every lane (halving shuffles), then the first lane that has it. Lanes at and
    // past `leaves` hold 0 and a leaf was reached, so they are never chosen.
    LeafCounts top = counts;
    const auto keep_larger = [&top](LeafCounts other) { top = top > other ? top : other; };
    keep_larger(__builtin_shufflevector(top, top, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 0, 1,
                                        2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
    keep_larger(__builtin_shufflevector(top, top, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7, 24, 25, 26, 27,
                                        28, 29, 30, 31, 16, 17, 18, 19, 20, 21, 22, 23));
    keep_larger(__builtin_shufflevector(top, top, 4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11, 20, 21, 22, 23,
                                        16, 17, 18, 19, 28, 29, 30, 31, 24, 25, 26, 27));
    keep_larger(__builtin_shufflevector(top, top, 2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13, 18, 19, 16, 17,
                                        22, 23, 20, 21, 26, 27, 24, 25, 30, 31, 28, 29));
    keep_larger(__builtin_shufflevector(top, top, 1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14, 17, 16, 19, 18,
                                        21, 20, 23, 22, 25, 24, 27, 26, 29, 28, 31, 30));
    const LeafCounts is_top = reinterpret_cast<LeafCounts>(counts == top);
    uint64_t words[4];
    std::memcpy(words, &is_top, sizeof(words));
    for (int w = 0; w < 4; ++w)
      if (words[w] != 0) return 8 * w + __builtin_ctzll(words[w]) / 8;
    return 0;
  }
  uint16_t votes[256] = {};
  int common = 0;
  for (int n = 0; n < count; ++n) ++votes[leaf_of[n]];
  for (int leaf = 1; leaf < leaves; ++leaf)
    if (votes[leaf] > votes[common]) common = leaf;
  return common;
}

// The leaf sums of `count` samples, ferns outer and samples inner. `leaf_of` holds each fern's leaf per
// sample (fern-major: leaf_of[k · count + n]); sample n's sums go to acc[n · acc_stride, + P), and
// acc has count + 1 rows (the last is scratch).
// The rows of one fern are prefetched a few ferns ahead: a stage's table (K·2^F·P values, megabytes)
// does not fit in cache, so the adds would otherwise wait on memory.
// Integer leaves: the tracker's L starts reach the same leaf of most ferns (measured: 14% of the rows
// of a frame are distinct), so the sum of each fern's most common leaf is formed once (the last acc
// row), and each sample adds only its differences from it — exact in integer arithmetic, so the
// result is the plain sum whatever the batch. Float leaves are summed directly, in fern order.
template <typename Leaf, typename Accumulator>
inline __attribute__((always_inline)) void AccumulateLeaves(const StageRegressor& stage, const Leaf* leaves,
                                                            const uint8_t* leaf_of, int count, Accumulator* acc,
                                                            int acc_stride) {
  constexpr int kAhead = 3;
  constexpr bool kShareCommonLeaves = std::is_integral_v<Accumulator>;
  const int P = stage.output_size();
  const int K = stage.num_ferns();
  const size_t rows_per_fern = size_t{1} << stage.depth();
  const size_t row_bytes = sizeof(Leaf) * P;
  std::fill_n(acc, static_cast<size_t>(count + 1) * acc_stride, Accumulator{0});
  Accumulator* common_sum = acc + static_cast<size_t>(count) * acc_stride;
  const auto prefetch_fern = [&](int k) {
    uint64_t seen[4] = {0, 0, 0, 0};  // leaves of this fern already prefetched (2^F ≤ 256)
    for (int n = 0; n < count; ++n) {
      const int leaf = leaf_of[static_cast<size_t>(k) * count + n];
      if (seen[leaf >> 6] >> (leaf & 63) & 1) continue;
      seen[leaf >> 6] |= uint64_t{1} << (leaf & 63);
      const char* bytes = reinterpret_cast<const char*>(leaves + (k * rows_per_fern + leaf) * P);
      for (size_t offset = 0; offset < row_bytes; offset += 64) __builtin_prefetch(bytes + offset);
    }
  };
  for (int k = 0; k < std::min(kAhead, K); ++k) prefetch_fern(k);
  for (int k = 0; k < K; ++k) {
    if (k + kAhead < K) prefetch_fern(k + kAhead);
    const Leaf* fern_rows = leaves + k * rows_per_fern * P;
    const uint8_t* fern_leaf_of = leaf_of + static_cast<size_t>(k) * count;
    if constexpr (kShareCommonLeaves) {
      const int common = MostFrequentLeaf(fern_leaf_of, count, static_cast<int>(rows_per_fern));
      const Leaf* common_row = fern_rows + common * P;
      AddRow(common_row, common_sum, P);
      for (int n = 0; n < count; ++n)
        if (fern_leaf_of[n] != common)
          AddRowDifference(fern_rows + fern_leaf_of[n] * P, common_row, acc + static_cast<size_t>(n) * acc_stride, P);
    } else {
      for (int n = 0; n < count; ++n)
        AddRow(fern_rows + fern_leaf_of[n] * P, acc + static_cast<size_t>(n) * acc_stride, P);
    }
  }
  if constexpr (kShareCommonLeaves)
    for (int n = 0; n < count; ++n) AddRow(common_sum, acc + static_cast<size_t>(n) * acc_stride, P);
}

// The leaf sums compiled for the baseline target, AVX2 and AVX-512, chosen once at run time. Integer
// and float sums keep their order on every level, so predictions are bit-identical across levels.
template <typename Leaf, typename Accumulator>
using AccumulateFunction = void (*)(const StageRegressor&, const Leaf*, const uint8_t*, int, Accumulator*, int);

template <typename Leaf, typename Accumulator>
void AccumulateBaseline(const StageRegressor& stage, const Leaf* leaves, const uint8_t* leaf_of, int count,
                        Accumulator* acc, int acc_stride) {
  AccumulateLeaves(stage, leaves, leaf_of, count, acc, acc_stride);
}

template <typename Leaf, typename Accumulator>
__attribute__((target("avx2"))) void AccumulateAvx2(const StageRegressor& stage, const Leaf* leaves,
                                                    const uint8_t* leaf_of, int count, Accumulator* acc,
                                                    int acc_stride) {
  AccumulateLeaves(stage, leaves, leaf_of, count, acc, acc_stride);
}

template <typename Leaf, typename Accumulator>
__attribute__((target("avx512f,avx512bw,avx512vl"))) void AccumulateAvx512(const StageRegressor& stage,
                                                                           const Leaf* leaves, const uint8_t* leaf_of,
                                                                           int count, Accumulator* acc,
                                                                           int acc_stride) {
  AccumulateLeaves(stage, leaves, leaf_of, count, acc, acc_stride);
}

template <typename Leaf, typename Accumulator>
AccumulateFunction<Leaf, Accumulator> ChooseAccumulate() {
  switch (HostSimdLevel()) {
    case SimdLevel::kAvx512: return AccumulateAvx512<Leaf, Accumulator>;
    case SimdLevel::kAvx2: return AccumulateAvx2<Leaf, Accumulator>;
    case SimdLevel::kBaseline: break;
  }
  return AccumulateBaseline<Leaf, Accumulator>;
}

template <typename Leaf, typename Accumulator>
inline void Accumulate(const StageRegressor& stage, const Leaf* leaves, const uint8_t* leaf_of, int count,
                       Accumulator* acc, int acc_stride) {
  static const AccumulateFunction<Leaf, Accumulator> function = ChooseAccumulate<Leaf, Accumulator>();
  function(stage, leaves, leaf_of, count, acc, acc_stride);
}

// Node tests of a batch of samples, 16 at a time: pixels are feature-major (feature_major[m · stride +
// n], stride a multiple of 16, padding zero), so each test compares two contiguous 16-byte runs and the
// compiler vectorises the comparison over the samples. Exactly LeafIndex's tests, in its order.
constexpr int kLeafIndexLanes = 16;

// GCC vector types (lowered to each level's registers): 16 lanes of bytes and of 16-bit values (one
// AVX2 register; wider comparisons are split badly by GCC 12).
typedef uint8_t ByteLanes __attribute__((vector_size(kLeafIndexLanes), aligned(1)));
typedef int16_t WordLanes __attribute__((vector_size(2 * kLeafIndexLanes)));

inline __attribute__((always_inline)) void BatchLeafIndices(const StageRegressor::NodeTest* tests, int ferns, int depth,
                                                            const uint8_t* feature_major, int stride, int count,
                                                            uint8_t* leaf_of) {
  for (int n0 = 0; n0 < count; n0 += kLeafIndexLanes) {
    const int width = std::min(kLeafIndexLanes, count - n0);
    for (int k = 0; k < ferns; ++k) {
      WordLanes leaf = {};
      for (int f = 0; f < depth; ++f) {
        const StageRegressor::NodeTest& test = tests[k * depth + f];
        ByteLanes a, b;
        std::memcpy(&a, feature_major + static_cast<size_t>(test.feature_a) * stride + n0, sizeof(a));
        std::memcpy(&b, feature_major + static_cast<size_t>(test.feature_b) * stride + n0, sizeof(b));
        const WordLanes difference = __builtin_convertvector(a, WordLanes) - __builtin_convertvector(b, WordLanes);
        const WordLanes threshold = WordLanes{} + test.threshold;
        // A named int16_t: with UBSan's shift check GCC sees the cast expression as int and refuses it
        // as a vector operand ("conversion ... involves truncation").
        const int16_t bit = static_cast<int16_t>(1 << f);
        leaf |= (difference > threshold) & bit;  // comparison lanes are 0 or −1
      }
      const ByteLanes leaf_bytes = __builtin_convertvector(leaf, ByteLanes);
      std::memcpy(leaf_of + static_cast<size_t>(k) * count + n0, &leaf_bytes, width);
    }
  }
}

using BatchLeafIndicesFunction = void (*)(const StageRegressor::NodeTest*, int, int, const uint8_t*, int, int,
                                          uint8_t*);

void BatchLeafIndicesBaseline(const StageRegressor::NodeTest* tests, int ferns, int depth, const uint8_t* feature_major,
                              int stride, int count, uint8_t* leaf_of) {
  BatchLeafIndices(tests, ferns, depth, feature_major, stride, count, leaf_of);
}

__attribute__((target("avx2"))) void BatchLeafIndicesAvx2(const StageRegressor::NodeTest* tests, int ferns, int depth,
                                                          const uint8_t* feature_major, int stride, int count,
                                                          uint8_t* leaf_of) {
  BatchLeafIndices(tests, ferns, depth, feature_major, stride, count, leaf_of);
}

__attribute__((target("avx512f,avx512bw,avx512vl"))) void BatchLeafIndicesAvx512(const StageRegressor::NodeTest* tests,
                                                                                 int ferns, int depth,
                                                                                 const uint8_t* feature_major,
                                                                                 int stride, int count,
                                                                                 uint8_t* leaf_of) {
  BatchLeafIndices(tests, ferns, depth, feature_major, stride, count, leaf_of);
}

BatchLeafIndicesFunction ChooseBatchLeafIndices() {
  switch (HostSimdLevel()) {
    case SimdLevel::kAvx512: return BatchLeafIndicesAvx512;
    case SimdLevel::kAvx2: return BatchLeafIndicesAvx2;
    case SimdLevel::kBaseline: break;
  }
  return BatchLeafIndicesBaseline;
}

// Accumulator rows are padded to whole cache lines.
int AccumulatorStride(int outputs) { return (outputs + 15) / 16 * 16; }

// RMSE over the columns [first, first + count) given per-output sums of squares.
double Rmse(const Eigen::VectorXd& sum_squares, int first, int count, int samples) {
  if (count == 0 || samples == 0) return 0.0;
  return std::sqrt(sum_squares.segment(first, count).sum() / (static_cast<double>(count) * samples));
}

void FillRmse(const Eigen::VectorXd& sum_squares, const MotionLayout& layout, int samples, double& total,
              std::array<double, 4>& per_modality) {
  total = Rmse(sum_squares, 0, static_cast<int>(sum_squares.size()), samples);
  for (Modality m : kAllModalities)
    per_modality[static_cast<int>(m)] = Rmse(sum_squares, layout.offset(m), layout.length(m), samples);
}

// Relative error on held-out samples of float leaves (K·2^F × P, fern × leaf × output), given the
// samples' leaf indices (K × N_v): the mean over the modalities present of sqrt(Σ residual² / Σ target²).
// Per-sample sums in a fixed order, reduced in sample order: the same value for any thread count.
double RelativeValidationError(const std::vector<float>& leaves, const std::vector<uint8_t>& leaf_of, int num_ferns,
                               int depth, const Eigen::MatrixXf& targets, const MotionLayout& layout, int threads) {
  const int count = static_cast<int>(targets.rows());
  const int P = static_cast<int>(targets.cols());
  const int L = 1 << depth;
  std::vector<std::array<double, 4>> residual(count), target(count);
#pragma omp parallel num_threads(threads)
  {
    std::vector<float> prediction(P);
#pragma omp for schedule(static)
    for (int n = 0; n < count; ++n) {
      std::fill(prediction.begin(), prediction.end(), 0.f);
      for (int k = 0; k < num_ferns; ++k) {
        const float* row =
            leaves.data() + (static_cast<size_t>(k) * L + leaf_of[static_cast<size_t>(k) * count + n]) * P;
        for (int p = 0; p < P; ++p) prediction[p] += row[p];
      }
      for (Modality m : kAllModalities) {
        double r = 0, t = 0;
        for (int p = layout.offset(m); p < layout.offset(m) + layout.length(m); ++p) {
          const double y = targets(n, p);
          r += (y - prediction[p]) * (y - prediction[p]);
          t += y * y;
        }
        residual[n][static_cast<int>(m)] = r;
        target[n][static_cast<int>(m)] = t;
      }
    }
  }
  double error = 0;
  int modalities = 0;
  for (Modality m : kAllModalities) {
    double r = 0, t = 0;
    for (int n = 0; n < count; ++n) {
      r += residual[n][static_cast<int>(m)];
      t += target[n][static_cast<int>(m)];
    }
    if (layout.length(m) == 0 || t <= 0) continue;
    error += std::sqrt(r / t);
    ++modalities;
  }
  return modalities ? error / modalities : 0.0;
}

}  // namespace

namespace {
constexpr std::array<EnumName<RegressorKind>, 2> kRegressorKindNames{
    {{RegressorKind::kGombf, "gombf"}, {RegressorKind::kEsr, "esr"}}};
constexpr std::array<EnumName<LeafPrecision>, 3> kLeafPrecisionNames{
    {{LeafPrecision::kFloat32, "float32"}, {LeafPrecision::kInt16, "int16"}, {LeafPrecision::kInt8, "int8"}}};
}  // namespace

std::string_view RegressorKindName(RegressorKind kind) { return NameOf(kRegressorKindNames, kind); }
RegressorKind ParseRegressorKind(std::string_view name) {
  return ValueNamed(kRegressorKindNames, name, "regressor kind");
}

std::string_view LeafPrecisionName(LeafPrecision precision) { return NameOf(kLeafPrecisionNames, precision); }
LeafPrecision ParseLeafPrecision(std::string_view name) {
  return ValueNamed(kLeafPrecisionNames, name, "leaf precision");
}

void StageOptions::Validate() const {
  GOMBF_CHECK(kind == RegressorKind::kGombf || kind == RegressorKind::kEsr, "stage options: unknown regressor kind {}",
              static_cast<int>(kind));
  GOMBF_CHECK(ferns_per_modality >= 1 && ferns_per_modality <= 4096,
              "stage options: ferns per modality = {} (expected 1..4096)", ferns_per_modality);
  GOMBF_CHECK(ferns >= 1 && ferns <= kMaxFerns, "stage options: ferns = {} (expected 1..{})", ferns, kMaxFerns);
  GOMBF_CHECK(depth >= 1 && depth <= kMaxFernDepth, "stage options: fern depth = {} (expected 1..{})", depth,
              kMaxFernDepth);
  GOMBF_CHECK(std::isfinite(shrinkage) && shrinkage >= 0,
              "stage options: shrinkage = {} (expected a finite value >= 0)", shrinkage);
  GOMBF_CHECK(std::isfinite(ridge_lambda) && ridge_lambda > 0,
              "stage options: ridge lambda = {} (expected a finite value > 0)", ridge_lambda);
  GOMBF_CHECK(leaf_precision == LeafPrecision::kFloat32 || leaf_precision == LeafPrecision::kInt16 ||
                  leaf_precision == LeafPrecision::kInt8,
              "stage options: unknown leaf precision {}", static_cast<int>(leaf_precision));
  GOMBF_CHECK(threads >= 0 && threads <= 1024, "stage options: threads = {} (0 means all cores)", threads);
  GOMBF_CHECK(ridge_lambda_candidates.size() <= 16, "stage options: {} ridge λ candidates (at most 16)",
              ridge_lambda_candidates.size());
  for (double candidate : ridge_lambda_candidates)
    GOMBF_CHECK(std::isfinite(candidate) && candidate > 0,
                "stage options: ridge λ candidate {} (expected finite values > 0)", candidate);
  GOMBF_CHECK(ridge_lambda_candidates.empty() || (kind == RegressorKind::kGombf && global_refit),
              "stage options: choosing the ridge λ applies to GoMBF with its global optimisation only, not to {}",
              kind == RegressorKind::kEsr ? "ESR" : "GoMBF without the global step");
  GOMBF_CHECK(std::isfinite(displacement_ridge_lambda) && displacement_ridge_lambda >= 0,
              "stage options: displacement ridge lambda = {} (expected a finite value >= 0; 0: the ridge lambda)",
              displacement_ridge_lambda);
  GOMBF_CHECK(displacement_ridge_lambda == 0 || (kind == RegressorKind::kGombf && global_refit),
              "stage options: a ridge λ of its own for D applies to GoMBF with its global optimisation only, not to {}",
              kind == RegressorKind::kEsr ? "ESR" : "GoMBF without the global step");
  GOMBF_CHECK(displacement_ridge_lambda == 0 || ridge_lambda_candidates.empty(),
              "stage options: a ridge λ of its own for D needs one ridge λ, not {} candidates",
              ridge_lambda_candidates.size());
  if (kind == RegressorKind::kGombf && global_refit) {
    const int64_t leaves = static_cast<int64_t>(total_ferns()) << depth;
    GOMBF_CHECK(leaves <= kMaxGlobalLeaves,
                "stage options: GoMBF's global optimisation would solve for {} leaves (4 × {} ferns × 2^{}), at most "
                "{} fit a dense ridge system",
                leaves, ferns_per_modality, depth, kMaxGlobalLeaves);
  }
}

int StageRegressor::LeafIndex(int fern, const uint8_t* pixels) const {
  const NodeTest* test = tests_.data() + static_cast<size_t>(fern) * depth_;
  int leaf = 0;
  for (int f = 0; f < depth_; ++f)
    leaf |= static_cast<int>(int{pixels[test[f].feature_a]} - int{pixels[test[f].feature_b]} > test[f].threshold) << f;
  return leaf;
}

float StageRegressor::LeafValue(int fern, int leaf, int output) const {
  const size_t index = (static_cast<size_t>(fern) * (size_t{1} << depth_) + leaf) * output_size_ + output;
  switch (precision_) {
    case LeafPrecision::kFloat32: return leaves_f32_[index];
    case LeafPrecision::kInt16: return leaf_scale_[output] * static_cast<float>(leaves_i16_[index]);
    case LeafPrecision::kInt8: return leaf_scale_[output] * static_cast<float>(leaves_i8_[index]);
  }
  return 0.f;
}

void StageRegressor::LeafIndices(const uint8_t* pixels, int count, uint8_t* leaf_of) const {
  for (int n = 0; n < count; ++n) {
    const uint8_t* sample = pixels + static_cast<size_t>(n) * num_features_;
    for (int k = 0; k < num_ferns_; ++k)
      leaf_of[static_cast<size_t>(k) * count + n] = static_cast<uint8_t>(LeafIndex(k, sample));
  }
}

template <typename Accumulator>
void StageRegressor::AccumulateAndAdd(const uint8_t* leaf_of, int count, Accumulator* acc, float* delta) const {
  const int P = output_size_;
  const int stride = AccumulatorStride(P);
  if constexpr (std::is_same_v<Accumulator, float>) {
    Accumulate(*this, leaves_f32_.data(), leaf_of, count, acc, stride);
    for (int n = 0; n < count; ++n)
      for (int p = 0; p < P; ++p) delta[static_cast<size_t>(n) * P + p] += acc[static_cast<size_t>(n) * stride + p];
  } else {
    if (precision_ == LeafPrecision::kInt16)
      Accumulate(*this, leaves_i16_.data(), leaf_of, count, acc, stride);
    else
      Accumulate(*this, leaves_i8_.data(), leaf_of, count, acc, stride);
    for (int n = 0; n < count; ++n)
      for (int p = 0; p < P; ++p)
        delta[static_cast<size_t>(n) * P + p] +=
            leaf_scale_[p] * static_cast<float>(acc[static_cast<size_t>(n) * stride + p]);
  }
}

void StageRegressor::PredictAdd(const uint8_t* pixels, float* delta) const {
  uint8_t leaf_of[kMaxFerns];
  LeafIndices(pixels, 1, leaf_of);
  if (precision_ == LeafPrecision::kFloat32) {
    alignas(64) float acc[2 * kMaxStageOutputs];
    AccumulateAndAdd(leaf_of, 1, acc, delta);
  } else {
    alignas(64) int32_t acc[2 * kMaxStageOutputs];
    AccumulateAndAdd(leaf_of, 1, acc, delta);
  }
}

void StageRegressor::PredictAddBatch(const uint8_t* pixels, int count, float* delta, PredictionScratch& scratch) const {
  if (count <= 0) return;
  scratch.leaf_of.resize(static_cast<size_t>(count) * num_ferns_);
  // Few samples: test by test; more: feature-major and vectorised over the samples.
  constexpr int kMinBatchForVectorTests = 4;
  if (count < kMinBatchForVectorTests) {
    LeafIndices(pixels, count, scratch.leaf_of.data());
  } else {
    const int stride = FeatureMajorStride(count);
    scratch.feature_major.assign(static_cast<size_t>(num_features_) * stride, 0);
    for (int n = 0; n < count; ++n) {
      const uint8_t* sample = pixels + static_cast<size_t>(n) * num_features_;
      for (int m = 0; m < num_features_; ++m) scratch.feature_major[static_cast<size_t>(m) * stride + n] = sample[m];
    }
    BatchLeafIndicesOf(scratch.feature_major.data(), stride, count, scratch.leaf_of.data());
  }
  AccumulateBatch(count, delta, scratch);
}

int StageRegressor::FeatureMajorStride(int count) {
  return (count + kLeafIndexLanes - 1) / kLeafIndexLanes * kLeafIndexLanes;
}

void StageRegressor::PredictAddFeatureMajor(const uint8_t* feature_major, int stride, int count, float* delta,
                                            PredictionScratch& scratch) const {
  if (count <= 0) return;
  GOMBF_CHECK(stride >= FeatureMajorStride(count), "stage regressor: feature-major stride {} for {} samples", stride,
              count);
  scratch.leaf_of.resize(static_cast<size_t>(count) * num_ferns_);
  BatchLeafIndicesOf(feature_major, stride, count, scratch.leaf_of.data());
  AccumulateBatch(count, delta, scratch);
}

void StageRegressor::BatchLeafIndicesOf(const uint8_t* feature_major, int stride, int count, uint8_t* leaf_of) const {
  static const BatchLeafIndicesFunction batch_leaf_indices = ChooseBatchLeafIndices();
  batch_leaf_indices(tests_.data(), num_ferns_, depth_, feature_major, stride, count, leaf_of);
}

void StageRegressor::AccumulateBatch(int count, float* delta, PredictionScratch& scratch) const {
  const size_t acc_size = static_cast<size_t>(count + 1) * AccumulatorStride(output_size_);
  if (precision_ == LeafPrecision::kFloat32) {
    scratch.float_sums.resize(acc_size);
    AccumulateAndAdd(scratch.leaf_of.data(), count, scratch.float_sums.data(), delta);
  } else {
    scratch.integer_sums.resize(acc_size);
    AccumulateAndAdd(scratch.leaf_of.data(), count, scratch.integer_sums.data(), delta);
  }
}

Eigen::VectorXf StageRegressor::Predict(const uint8_t* pixels) const {
  Eigen::VectorXf delta = Eigen::VectorXf::Zero(output_size_);
  PredictAdd(pixels, delta.data());
  return delta;
}

Eigen::MatrixXf StageRegressor::PredictAll(const FeatureMatrix& pixels, int threads) const {
  GOMBF_CHECK(pixels.num_features == num_features_, "stage regressor: {} pixels per sample, the stage uses {}",
              pixels.num_features, num_features_);
  const int N = pixels.num_samples;
  const int P = output_size_;
  Eigen::MatrixXf predictions(N, P);
#pragma omp parallel for schedule(static) num_threads(ResolveThreadCount(threads))
  for (int n = 0; n < N; ++n) {
    float delta[kMaxStageOutputs];
    std::fill_n(delta, P, 0.f);
    PredictAdd(pixels.row(n), delta);
    for (int p = 0; p < P; ++p) predictions(n, p) = delta[p];
  }
  return predictions;
}

StageRegressor StageRegressor::WithLeafPrecision(LeafPrecision precision) const {
  GOMBF_CHECK(CanRequantize(precision_, precision),
              "stage regressor: {} leaves cannot be stored as {} (re-quantising cannot restore what the rounding to "
              "{} took)",
              LeafPrecisionName(precision_), LeafPrecisionName(precision), LeafPrecisionName(precision_));
  StageRegressor copy = *this;
  if (precision == precision_) return copy;
  // The leaves' values in the table's own order (float32 leaves are their own values).
  std::vector<float> dequantized(static_cast<size_t>(num_ferns_) * (size_t{1} << depth_) * output_size_);
  size_t index = 0;
  for (int fern = 0; fern < num_ferns_; ++fern)
    for (int leaf = 0; leaf < (1 << depth_); ++leaf)
      for (int output = 0; output < output_size_; ++output) dequantized[index++] = LeafValue(fern, leaf, output);
  copy.Quantize(dequantized, precision);
  return copy;
}

void StageRegressor::Quantize(std::span<const float> leaves, LeafPrecision precision) {
  precision_ = precision;
  leaves_f32_.clear();
  leaves_i16_.clear();
  leaves_i8_.clear();
  leaf_scale_.clear();
  if (precision == LeafPrecision::kFloat32) {
    leaves_f32_.assign(leaves.begin(), leaves.end());
    return;
  }
  const int P = output_size_;
  const size_t rows = leaves.size() / P;
  const int q_max = precision == LeafPrecision::kInt16 ? 32767 : 127;
  // One scale per output: outputs differ by orders of magnitude (radians vs pixels), leaves of one
  // output do not.
  leaf_scale_.assign(P, 0.f);
  for (size_t r = 0; r < rows; ++r)
    for (int p = 0; p < P; ++p) leaf_scale_[p] = std::max(leaf_scale_[p], std::abs(leaves[r * P + p]));
  for (int p = 0; p < P; ++p) leaf_scale_[p] /= static_cast<float>(q_max);
  auto quantize = [&](size_t i) {
    const float scale = leaf_scale_[i % P];
    if (scale <= 0) return 0l;
    return std::clamp(std::lround(leaves[i] / scale), -static_cast<long>(q_max), static_cast<long>(q_max));
  };
  if (precision == LeafPrecision::kInt16) {
    leaves_i16_.resize(leaves.size());
    for (size_t i = 0; i < leaves.size(); ++i) leaves_i16_[i] = static_cast<int16_t>(quantize(i));
  } else {
    leaves_i8_.resize(leaves.size());
    for (size_t i = 0; i < leaves.size(); ++i) leaves_i8_[i] = static_cast<int8_t>(quantize(i));
  }
}

StageRegressor StageRegressor::Train(const FeatureMatrix& pixels, const Eigen::MatrixXf& targets,
                                     const MotionLayout& layout, const StageOptions& options, uint64_t seed,
                                     StageTrainingReport* report, const StageValidation* validation) {
  options.Validate();
  const int N = pixels.num_samples;
  const int M = pixels.num_features;
  const int P = layout.size();
  GOMBF_CHECK(layout.num_expressions >= 0, "stage training: {} expressions in the motion layout",
              layout.num_expressions);
  GOMBF_CHECK(N >= 2, "stage training: {} samples (need at least 2)", N);
  GOMBF_CHECK(M >= 2 && M <= 65535, "stage training: {} pixels per sample (expected 2..65535)", M);
  GOMBF_CHECK(pixels.values.size() == static_cast<size_t>(N) * M,
              "stage training: the feature matrix holds {} values, expected {} × {}", pixels.values.size(), N, M);
  GOMBF_CHECK(targets.rows() == N && targets.cols() == P, "stage training: targets are {}×{}, expected {}×{} (N × P)",
              targets.rows(), targets.cols(), N, P);
  GOMBF_CHECK(P <= kMaxStageOutputs, "stage training: {} outputs (at most {})", P, kMaxStageOutputs);
  GOMBF_CHECK(targets.allFinite(), "stage training: the targets contain NaN or infinite values");
  if (validation) {
    GOMBF_CHECK(validation->pixels && validation->targets, "stage training: validation without pixels or targets");
    const FeatureMatrix& v = *validation->pixels;
    GOMBF_CHECK(v.num_samples >= 1 && v.num_features == M && v.values.size() == static_cast<size_t>(v.num_samples) * M,
                "stage training: the validation features are {} × {}, expected N_v × {}", v.num_samples, v.num_features,
                M);
    GOMBF_CHECK(validation->targets->rows() == v.num_samples && validation->targets->cols() == P,
                "stage training: validation targets are {}×{}, expected {}×{}", validation->targets->rows(),
                validation->targets->cols(), v.num_samples, P);
    GOMBF_CHECK(validation->targets->allFinite(),
                "stage training: the validation targets contain NaN or infinite values");
  }
  GOMBF_CHECK(options.ridge_lambda_candidates.empty() || validation,
              "stage training: choosing the ridge λ among {} candidates needs validation samples",
              options.ridge_lambda_candidates.size());

  const int threads = ResolveThreadCount(options.threads);
  std::vector<fern_detail::FernModule> modules;
  if (options.kind == RegressorKind::kEsr) {
    modules.push_back({0, P, options.ferns, kEsrStream});
  } else {
    for (Modality m : kAllModalities)
      if (layout.length(m) > 0)
        modules.push_back(
            {layout.offset(m), layout.length(m), options.ferns_per_modality, 1 + static_cast<uint64_t>(m)});
  }
  fern_detail::FernTrainingOptions fern_options;
  fern_options.depth = options.depth;
  fern_options.shrinkage = options.shrinkage;

  StageTrainingReport local_report;
  fern_detail::ModularBoostedFerns trained;
  {
    fern_detail::PixelStatistics stats;
    // Process CPU time for the debug log: wall time on a shared machine says little.
    Stopwatch clock;
    TimeSpan statistics_time;
    fern_detail::ParallelTasks(threads, [&] {
      stats = fern_detail::ComputePixelStatistics(pixels);
      statistics_time = clock.Lap();
      trained = fern_detail::TrainModularBoostedFerns(pixels, stats, targets, modules, fern_options, seed);
    });
    const TimeSpan ferns_time = clock.Elapsed();
    local_report.seconds_statistics = statistics_time.wall_seconds;
    local_report.seconds_ferns = ferns_time.wall_seconds;
    spdlog::debug("stage {}: statistics {:.2f} s CPU, ferns {:.2f} s CPU", RegressorKindName(options.kind),
                  statistics_time.cpu_seconds, ferns_time.cpu_seconds);
  }

  StageRegressor stage;
  stage.kind_ = options.kind;
  stage.output_size_ = P;
  stage.num_features_ = M;
  stage.depth_ = options.depth;
  const int L = 1 << options.depth;
  for (const auto& module : trained.modules) stage.num_ferns_ += module.num_ferns();
  const int K = stage.num_ferns_;
  // The modules side by side: each fern's leaves hold its own modality and zeros elsewhere (Eq. 6).
  std::vector<float> leaves(static_cast<size_t>(K) * L * P, 0.f);
  Eigen::VectorXd sum_squares(P);
  {
    int fern = 0;
    for (size_t i = 0; i < modules.size(); ++i) {
      const auto& module = trained.modules[i];
      stage.tests_.insert(stage.tests_.end(), module.tests.begin(), module.tests.end());
      const int Q = module.num_outputs;
      for (int k = 0; k < module.num_ferns(); ++k, ++fern)
        for (int l = 0; l < L; ++l)
          std::copy_n(module.leaves.data() + (static_cast<size_t>(k) * L + l) * Q, Q,
                      leaves.data() + (static_cast<size_t>(fern) * L + l) * P + modules[i].first_output);
      sum_squares.segment(modules[i].first_output, Q) = module.residual_sum_squares;
    }
  }
  FillRmse(sum_squares, layout, N, local_report.training_rmse_before_global, local_report.modality_rmse_before_global);

  std::vector<uint8_t> validation_leaf;
  const auto validation_error = [&](const std::vector<float>& candidate) {
    return RelativeValidationError(candidate, validation_leaf, K, options.depth, *validation->targets, layout, threads);
  };
  if (validation) {
    validation_leaf.resize(static_cast<size_t>(K) * validation->pixels->num_samples);
    stage.LeafIndices(validation->pixels->values.data(), validation->pixels->num_samples, validation_leaf.data());
    local_report.validation_error_before_global = validation_error(leaves);
  }

  Eigen::VectorXd sum_squares_after = sum_squares;  // ESR and unrefined GoMBF: the ferns' own residual
  if (options.kind == RegressorKind::kGombf && options.global_refit) {
    const Stopwatch clock;
    fern_detail::RidgeSystem system;
    fern_detail::ParallelTasks(
        threads, [&] { system = fern_detail::BuildRidgeSystem(trained.training_leaf, K, options.depth, targets); });
    trained = {};
    const std::vector<double>& candidates = options.ridge_lambda_candidates;
    if (candidates.empty()) {
      // D with a λ of its own: its columns from a second factorisation (first, on a copy of the system).
      const double lambda_d = options.displacement_ridge_lambda;
      const int d_first = layout.offset(Modality::kDisplacement), d_count = layout.length(Modality::kDisplacement);
      const bool own_d_lambda = lambda_d > 0 && lambda_d != options.ridge_lambda && d_count > 0;
      std::vector<float> d_leaves;
      Eigen::VectorXd d_sum_squares;
      if (own_d_lambda)
        fern_detail::ParallelTasks(
            threads, [&] { d_leaves = fern_detail::SolveRidgeSystem(system, lambda_d, true, &d_sum_squares); });
      fern_detail::ParallelTasks(threads, [&] {
        leaves = fern_detail::SolveRidgeSystem(system, options.ridge_lambda, false, &sum_squares_after);
      });
      if (own_d_lambda) {
        const size_t P = static_cast<size_t>(layout.size());
        for (size_t row = 0; row < leaves.size() / P; ++row)
          std::copy_n(d_leaves.begin() + row * P + d_first, d_count, leaves.begin() + row * P + d_first);
        sum_squares_after.segment(d_first, d_count) = d_sum_squares.segment(d_first, d_count);
      }
      local_report.ridge_lambda = options.ridge_lambda;
    } else {
      // The system is built once; each λ costs one factorisation. Ties keep the earlier candidate.
      double best = std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < candidates.size(); ++i) {
        const bool last = i + 1 == candidates.size();
        std::vector<float> candidate_leaves;
        Eigen::VectorXd candidate_sum_squares;
        fern_detail::ParallelTasks(threads, [&] {
          candidate_leaves = fern_detail::SolveRidgeSystem(system, candidates[i], !last, &candidate_sum_squares);
        });
        const double error = validation_error(candidate_leaves);
        local_report.validation_error_per_lambda.push_back(error);
        double score = error;
        if (validation->score) {
          StageRegressor candidate = stage;
          candidate.Quantize(candidate_leaves, options.leaf_precision);
          score = validation->score(candidate);
        }
        GOMBF_CHECK(std::isfinite(score), "stage training: the validation score of ridge λ = {} is {} (not finite)",
                    candidates[i], score);
        local_report.validation_score_per_lambda.push_back(score);
        if (score < best) {
          best = score;
          leaves = std::move(candidate_leaves);
          sum_squares_after = std::move(candidate_sum_squares);
          local_report.ridge_lambda = candidates[i];
        }
      }
      spdlog::debug("stage: validation score per ridge λ {}: {} → λ = {}", fmt::join(candidates, ", "),
                    fmt::join(local_report.validation_score_per_lambda, ", "), local_report.ridge_lambda);
    }
    local_report.seconds_global = clock.WallSeconds();
  }
  local_report.validation_error = validation ? validation_error(leaves) : 0.0;
  trained = {};
  stage.Quantize(leaves, options.leaf_precision);

  if (report) {
    FillRmse(sum_squares_after, layout, N, local_report.training_rmse, local_report.modality_rmse);
    Eigen::VectorXd target_squares = targets.cast<double>().colwise().squaredNorm().transpose();
    double ignored = 0;
    FillRmse(target_squares, layout, N, ignored, local_report.modality_target_rms);
    *report = local_report;
    spdlog::debug(
        "stage {} (K = {}, F = {}, N = {}, M = {}): statistics {:.2f} s, ferns {:.2f} s, global {:.2f} s, "
        "training RMSE {:.5g} → {:.5g}",
        RegressorKindName(options.kind), K, options.depth, N, M, local_report.seconds_statistics,
        local_report.seconds_ferns, local_report.seconds_global, local_report.training_rmse_before_global,
        local_report.training_rmse);
  }
  return stage;
}

void StageRegressor::Serialize(ByteWriter& writer) const {
  ByteWriter payload;
  payload.Put<uint32_t>(kStageTag);
  payload.Put<uint32_t>(kStageVersion);
  payload.Put<uint8_t>(static_cast<uint8_t>(kind_));
  payload.Put<uint8_t>(static_cast<uint8_t>(precision_));
  payload.Put<int32_t>(output_size_);
  payload.Put<int32_t>(num_features_);
  payload.Put<int32_t>(depth_);
  payload.Put<int32_t>(num_ferns_);
  std::vector<uint16_t> feature_a, feature_b;
  std::vector<int16_t> thresholds;
  for (const NodeTest& t : tests_) {
    feature_a.push_back(t.feature_a);
    feature_b.push_back(t.feature_b);
    thresholds.push_back(t.threshold);
  }
  payload.PutVector(feature_a);
  payload.PutVector(feature_b);
  payload.PutVector(thresholds);
  payload.PutVector(leaf_scale_);
  switch (precision_) {
    case LeafPrecision::kFloat32: payload.PutVector(leaves_f32_); break;
    case LeafPrecision::kInt16: payload.PutVector(leaves_i16_); break;
    case LeafPrecision::kInt8: payload.PutVector(leaves_i8_); break;
  }
  writer.PutVector(payload.bytes());
  writer.Put<uint32_t>(Crc32(payload.bytes()));
}

StageRegressor StageRegressor::Deserialize(ByteReader& reader) {
  const std::vector<uint8_t> bytes = reader.GetVector<uint8_t>();
  const uint32_t crc = reader.Get<uint32_t>();
  GOMBF_CHECK(Crc32(bytes) == crc, "{}: stage regressor: checksum mismatch ({} bytes; corrupted data)",
              reader.context(), bytes.size());
  ByteReader r(bytes, reader.context() + ": stage regressor");
  const std::string& where = r.context();
  const uint32_t tag = r.Get<uint32_t>();
  GOMBF_CHECK(tag == kStageTag, "{}: not a stage regressor (tag {:#010x})", where, tag);
  const uint32_t version = r.Get<uint32_t>();
  GOMBF_CHECK(version == kStageVersion, "{}: version {} (this build reads version {})", where, version, kStageVersion);
  StageRegressor stage;
  const uint8_t kind = r.Get<uint8_t>();
  GOMBF_CHECK(kind <= static_cast<uint8_t>(RegressorKind::kEsr), "{}: unknown regressor kind {}", where, kind);
  stage.kind_ = static_cast<RegressorKind>(kind);
  const uint8_t precision = r.Get<uint8_t>();
  GOMBF_CHECK(precision <= static_cast<uint8_t>(LeafPrecision::kInt8), "{}: unknown leaf precision {}", where,
              precision);
  stage.precision_ = static_cast<LeafPrecision>(precision);
  stage.output_size_ = r.Get<int32_t>();
  stage.num_features_ = r.Get<int32_t>();
  stage.depth_ = r.Get<int32_t>();
  stage.num_ferns_ = r.Get<int32_t>();
  const int P = stage.output_size_, M = stage.num_features_, F = stage.depth_, K = stage.num_ferns_;
  GOMBF_CHECK(P >= 1 && P <= kMaxStageOutputs, "{}: {} outputs (expected 1..{})", where, P, kMaxStageOutputs);
  GOMBF_CHECK(M >= 2 && M <= 65535, "{}: {} features (expected 2..65535)", where, M);
  GOMBF_CHECK(F >= 1 && F <= kMaxFernDepth, "{}: fern depth {} (expected 1..{})", where, F, kMaxFernDepth);
  GOMBF_CHECK(K >= 1 && K <= kMaxFerns, "{}: {} ferns (expected 1..{})", where, K, kMaxFerns);
  const size_t num_tests = static_cast<size_t>(K) * F;
  const size_t num_leaves = (static_cast<size_t>(K) << F) * P;
  const auto feature_a = r.GetVector<uint16_t>();
  const auto feature_b = r.GetVector<uint16_t>();
  const auto thresholds = r.GetVector<int16_t>();
  GOMBF_CHECK(feature_a.size() == num_tests && feature_b.size() == num_tests && thresholds.size() == num_tests,
              "{}: {}/{}/{} node tests, expected {} ferns × depth {}", where, feature_a.size(), feature_b.size(),
              thresholds.size(), K, F);
  stage.tests_.resize(num_tests);
  for (size_t i = 0; i < num_tests; ++i) {
    GOMBF_CHECK(feature_a[i] < M && feature_b[i] < M, "{}: node test {} reads features {} and {} of {}", where, i,
                feature_a[i], feature_b[i], M);
    GOMBF_CHECK(thresholds[i] >= -256 && thresholds[i] <= 255,
                "{}: node test {} has threshold {} outside the 8-bit difference range", where, i, thresholds[i]);
    stage.tests_[i] = {feature_a[i], feature_b[i], thresholds[i]};
  }
  stage.leaf_scale_ = r.GetVector<float>();
  const size_t expected_scales = stage.precision_ == LeafPrecision::kFloat32 ? 0 : P;
  GOMBF_CHECK(stage.leaf_scale_.size() == expected_scales, "{}: {} leaf scales, expected {}", where,
              stage.leaf_scale_.size(), expected_scales);
  for (float s : stage.leaf_scale_)
    GOMBF_CHECK(std::isfinite(s) && s >= 0, "{}: leaf scale {} is not a finite value >= 0", where, s);
  size_t stored = 0;
  switch (stage.precision_) {
    case LeafPrecision::kFloat32:
      stage.leaves_f32_ = r.GetVector<float, HugePageAllocator<float>>();
      stored = stage.leaves_f32_.size();
      for (float v : stage.leaves_f32_) GOMBF_CHECK(std::isfinite(v), "{}: a leaf value is not finite", where);
      break;
    case LeafPrecision::kInt16:
      stage.leaves_i16_ = r.GetVector<int16_t, HugePageAllocator<int16_t>>();
      stored = stage.leaves_i16_.size();
      for (int16_t v : stage.leaves_i16_) GOMBF_CHECK(v >= -32767, "{}: int16 leaf value {} outside ±32767", where, v);
      break;
    case LeafPrecision::kInt8:
      stage.leaves_i8_ = r.GetVector<int8_t, HugePageAllocator<int8_t>>();
      stored = stage.leaves_i8_.size();
      for (int8_t v : stage.leaves_i8_) GOMBF_CHECK(v >= -127, "{}: int8 leaf value {} outside ±127", where, v);
      break;
  }
  GOMBF_CHECK(stored == num_leaves, "{}: {} leaf values, expected {} ferns × 2^{} leaves × {} outputs", where, stored,
              K, F, P);
  r.ExpectEnd();
  return stage;
}

}  // namespace gombf
