// One stage of the cascade as the cascade sees it: given the shape-indexed pixels of N samples and
// their regression targets (the motion increments ΔP̂), learn a regressor; then predict ΔP for new pixels.
// Two kinds (paper IV.A–B): ESR (one boosted ferns over the whole P) and GoMBF (one boosted ferns per
// modality, all leaves re-fitted together by ridge regression, Eq. 8).
//
// Algorithm choices (details and measurements in docs/stage-regressor.md):
//  - node test: x[a] − x[b] > threshold on 8-bit pixels; (a, b) maximises |Pearson correlation| of
//    x_a − x_b with a Gaussian random projection of the residual, from the stage's pixel covariance and
//    cov(x_i, residual) kept up to date analytically (no per-level pass over the samples);
//  - threshold uniform in ±kThresholdFraction · max_n |x_a − x_b| (ESR's reference implementation);
//  - leaf = Σ residual / (count + shrinkage);
//  - GoMBF global step: ridge regression of all leaves on the whole target with
//    λ = ridge_lambda · (mean diagonal of ΦᵀΦ) = ridge_lambda · N / 2^F;
//  - quantised leaves keep one scale per output: value = scale[p] · q, |q| ≤ 32767 (int16) or 127 (int8).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/core/huge_page_allocator.h"
#include "gombf/geometry/motion_vector.h"

namespace gombf {

// Grey-level pixels at the M feature points of N samples: row i is sample i (row-major, 8-bit).
struct FeatureMatrix {
  int num_samples = 0;
  int num_features = 0;
  std::vector<uint8_t> values;  // num_samples × num_features

  FeatureMatrix() = default;
  FeatureMatrix(int samples, int features)
      : num_samples(samples), num_features(features), values(static_cast<size_t>(samples) * features) {}
  uint8_t* row(int sample) { return values.data() + static_cast<size_t>(sample) * num_features; }
  const uint8_t* row(int sample) const { return values.data() + static_cast<size_t>(sample) * num_features; }
};

enum class RegressorKind { kGombf, kEsr };
std::string_view RegressorKindName(RegressorKind kind);
RegressorKind ParseRegressorKind(std::string_view name);  // "gombf" or "esr"; fails otherwise

enum class LeafPrecision { kFloat32, kInt16, kInt8 };         // finest to coarsest
std::string_view LeafPrecisionName(LeafPrecision precision);  // "float32", "int16", "int8"
LeafPrecision ParseLeafPrecision(std::string_view name);      // fails naming the accepted values
// Whether leaves stored at `stored` can be re-quantised to `target`: the same or a coarser precision
// only, since rounding cannot be undone.
inline bool CanRequantize(LeafPrecision stored, LeafPrecision target) {
  return static_cast<int>(target) >= static_cast<int>(stored);
}

// ESR's threshold range: uniform in [−0.2, 0.2] · max over the training samples of |x_a − x_b|.
inline constexpr double kThresholdFraction = 0.2;
inline constexpr int kMaxFernDepth = 8;         // leaf indices are stored in 8 bits while training
inline constexpr int kMaxStageOutputs = 4096;   // P; PredictAdd accumulates on the stack
inline constexpr int kMaxFerns = 16384;         // K (GoMBF: 4 × 4096 per modality); leaf indices on the stack
inline constexpr int kMaxGlobalLeaves = 20480;  // K · 2^F of the GoMBF ridge system (dense, 8 bytes each)

struct StageOptions {
  RegressorKind kind = RegressorKind::kGombf;
  int ferns_per_modality = 80;  // GoMBF: K_δ = K_θ = K_t = K_D
  int ferns = 320;              // ESR: K
  int depth = 5;                // F: node tests per fern, 2^F leaves
  double shrinkage = 1000.0;    // β in leaf = Σ residual / (|leaf| + β)   (ESR [15])
  // λ of the global optimisation (GoMBF only), relative to the mean diagonal of ΦᵀΦ (= N / 2^F, the
  // mean leaf population): λ_abs = ridge_lambda · N / 2^F. 0.1 matches ESR's β = 1000 at the paper's N.
  double ridge_lambda = 0.1;
  // GoMBF only: when not empty, the stage solves the ridge system (built once) for each of these relative
  // λ and keeps the one with the lowest validation error (StageValidation, required then); ridge_lambda is
  // not used. Costs one Cholesky of the K·2^F system per candidate.
  std::vector<double> ridge_lambda_candidates;
  // GoMBF only: the relative λ of the 2D displacements' outputs (D) alone; 0: ridge_lambda, as for every
  // output. The ridge solution of each output column depends only on its own λ, so D's columns come from a
  // second factorisation at this λ and the others are unchanged. On faces not in training D generalises
  // least (its validation error stops falling after a few stages), so it may take a stronger prior.
  // Not combined with ridge_lambda_candidates.
  double displacement_ridge_lambda = 0;
  LeafPrecision leaf_precision = LeafPrecision::kInt16;
  // GoMBF only: false keeps the modular ferns' own leaves (Eq. 7 without the Eq. 8 re-fit), for
  // ablations and the tests that show what the global step adds.
  bool global_refit = true;
  int threads = 0;        // 0: all cores; results do not depend on it
  void Validate() const;  // fails naming the bad option

  int total_ferns() const { return kind == RegressorKind::kGombf ? 4 * ferns_per_modality : ferns; }
};

struct StageTrainingReport {
  double seconds_statistics = 0;  // pixel covariance and feature-major copy (shared by all modules)
  double seconds_ferns = 0;       // learning the (modular) boosted ferns
  double seconds_global = 0;      // the ridge re-fit (GoMBF only)
  // RMSE of the training targets over all P outputs, from the training residuals (float leaves; the
  // stored int16/int8 rounding is not included, see LeafPrecision): after the ferns alone, and after
  // the whole stage (= the former for ESR; for GoMBF exact from the ridge system, no extra pass).
  double training_rmse_before_global = 0;
  double training_rmse = 0;
  // The same per modality (δ, θ, t, D in kAllModalities order), in the modality's own units.
  std::array<double, 4> modality_rmse_before_global{};
  std::array<double, 4> modality_rmse{};
  std::array<double, 4> modality_target_rms{};  // RMS of the targets themselves, for scale
  // The relative λ the global step used (GoMBF with the global step; 0 otherwise).
  double ridge_lambda = 0;
  // With validation samples, their relative error: the mean over the modalities present of
  // RMSE / RMS of the targets (scale-free, so δ, θ, t and D weigh the same; 1 = predicting zero). After
  // the ferns alone, after the whole stage, and per λ candidate (in ridge_lambda_candidates order).
  double validation_error_before_global = 0;
  double validation_error = 0;
  std::vector<double> validation_error_per_lambda;
  // What chose λ, per candidate: StageValidation::score when given, else validation_error_per_lambda.
  std::vector<double> validation_score_per_lambda;
};

class StageRegressor;

// Held-out samples for a stage: their pixels (N_v × M) and targets (N_v × P).
struct StageValidation {
  const FeatureMatrix* pixels = nullptr;
  const Eigen::MatrixXf* targets = nullptr;
  // Optional: scores a candidate stage, exactly as it would be stored, on these samples (lower is
  // better); then it, not the relative target error, chooses λ. The cascade passes the validation
  // pairs' mean landmark error after the stage.
  std::function<double(const StageRegressor& candidate)> score;
};

class StageRegressor {
 public:
  // x[feature_a] − x[feature_b] > threshold sends a sample to the bit-1 side of that fern level.
  struct NodeTest {
    uint16_t feature_a = 0;
    uint16_t feature_b = 0;
    int16_t threshold = 0;
  };

  StageRegressor() = default;
  // pixels: N × M; targets: N × P (P = layout.size()). Deterministic in (inputs, options except
  // threads, seed): the serialised bytes do not depend on options.threads. `validation` (optional
  // unless options.ridge_lambda_candidates is set) is scored into the report and chooses λ.
  static StageRegressor Train(const FeatureMatrix& pixels, const Eigen::MatrixXf& targets /* N × P */,
                              const MotionLayout& layout, const StageOptions& options, uint64_t seed,
                              StageTrainingReport* report = nullptr, const StageValidation* validation = nullptr);

  int output_size() const { return output_size_; }
  int num_features() const { return num_features_; }  // M the node tests index into
  int num_ferns() const { return num_ferns_; }
  int depth() const { return depth_; }
  RegressorKind kind() const { return kind_; }
  LeafPrecision leaf_precision() const { return precision_; }

  // Adds this stage's prediction for one sample's M pixels to `delta` (P values). Allocates nothing;
  // safe to call from many threads at once.
  void PredictAdd(const uint8_t* pixels, float* delta) const;
  // Buffers of PredictAddBatch, reused between calls (one per thread).
  struct PredictionScratch {
    std::vector<uint8_t> feature_major;  // the batch's pixels transposed
    std::vector<uint8_t> leaf_of;
    std::vector<int32_t> integer_sums;
    std::vector<float> float_sums;
  };
  // PredictAdd for `count` samples at once: pixels holds count rows of M, delta count rows of P. Each
  // row's result is bit-identical to PredictAdd's; ferns are the outer loop, so a leaf row that several
  // samples reach (the tracker's L starts of one frame) is read from memory once.
  void PredictAddBatch(const uint8_t* pixels, int count, float* delta, PredictionScratch& scratch) const;
  // The same for pixels already feature-major, feature_major[m · stride + n] for sample n (what
  // ShapeIndexedFeatures::ExtractBatch writes), with stride ≥ FeatureMajorStride(count).
  void PredictAddFeatureMajor(const uint8_t* feature_major, int stride, int count, float* delta,
                              PredictionScratch& scratch) const;
  // The least stride of a feature-major batch: the node tests read 16 samples at a time.
  static int FeatureMajorStride(int count);
  Eigen::VectorXf Predict(const uint8_t* pixels) const;
  // Predictions for every row of `pixels` (N × P), in parallel over samples (threads: 0 = all cores).
  Eigen::MatrixXf PredictAll(const FeatureMatrix& pixels, int threads = 0) const;
  // The same ferns with the leaves stored at the same or a coarser precision (float32 → int16 → int8),
  // re-quantised from the leaves' values: from float32 the exact leaves, so benchmarks measure what
  // quantisation alone costs; int16 → int8 makes a smaller tracker from a trained one. A finer precision
  // than the stage's is refused: rounding cannot be undone.
  StageRegressor WithLeafPrecision(LeafPrecision precision) const;

  // Layout (inside the caller's container section; little-endian):
  //   u64 payload size, payload bytes, u32 CRC-32 of the payload; the payload is
  //   u32 'GSTG' tag, u32 version (1), u8 kind, u8 leaf precision, i32 P, i32 M, i32 F, i32 K,
  //   K·F × u16 feature_a, K·F × u16 feature_b, K·F × i16 threshold (each as a u64-counted array),
  //   scales: P × f32 (empty for float32), leaves: K·2^F·P values of the precision (fern, leaf, output).
  void Serialize(ByteWriter& writer) const;
  static StageRegressor Deserialize(ByteReader& reader);

  // Implementation detail exposed for tests/benchmarks.
  std::span<const NodeTest> node_tests() const { return tests_; }  // fern-major, K × F
  int LeafIndex(int fern, const uint8_t* pixels) const;
  // LeafIndex of every fern for `count` samples (rows of M pixels), fern-major: leaf_of[k · count + n].
  void LeafIndices(const uint8_t* pixels, int count, uint8_t* leaf_of) const;
  // Leaf value of (fern, leaf, output) as prediction uses it (de-quantised).
  float LeafValue(int fern, int leaf, int output) const;

 private:
  friend struct StageRegressorBuilder;
  void Quantize(std::span<const float> leaves, LeafPrecision precision);
  // Leaf sums for leaf_of (see LeafIndices) into acc (count rows, padded), then delta += scaled sums.
  template <typename Accumulator>
  void AccumulateAndAdd(const uint8_t* leaf_of, int count, Accumulator* acc, float* delta) const;
  // The batch paths' parts: every fern's leaf for feature-major pixels, then delta += the leaf sums of
  // scratch.leaf_of.
  void BatchLeafIndicesOf(const uint8_t* feature_major, int stride, int count, uint8_t* leaf_of) const;
  void AccumulateBatch(int count, float* delta, PredictionScratch& scratch) const;

  RegressorKind kind_ = RegressorKind::kGombf;
  int output_size_ = 0;
  int num_features_ = 0;
  int num_ferns_ = 0;
  int depth_ = 0;
  LeafPrecision precision_ = LeafPrecision::kFloat32;
  std::vector<NodeTest> tests_;
  // Leaves, fern-major, leaf, then output: ferns × 2^depth × P. Quantised forms keep one scale per output.
  // Megabytes per stage, read a few rows at a time: on huge pages (core/huge_page_allocator.h).
  template <typename T>
  using LeafTable = std::vector<T, HugePageAllocator<T>>;
  LeafTable<float> leaves_f32_;
  LeafTable<int16_t> leaves_i16_;
  LeafTable<int8_t> leaves_i8_;
  std::vector<float> leaf_scale_;
};

}  // namespace gombf
