// Internals of StageRegressor training: the per-stage pixel statistics, one boosted ferns over a block
// of target columns, and the GoMBF ridge re-fit of all leaves (paper IV.A–B).
//
// Parallelism: these functions spawn OpenMP tasks (taskloop). Call them inside ParallelTasks(...) to
// use several threads; called elsewhere they run on the calling thread. Every floating-point
// reduction runs over a fixed partition of the samples (independent of the thread count) and is
// combined in a fixed order, and integer sums are exact, so results are bit-identical for any number
// of threads.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "gombf/core/huge_page_allocator.h"
#include "gombf/regression/stage_regressor.h"

namespace gombf::fern_detail {

using NodeTest = StageRegressor::NodeTest;

// Runs `work` on one thread of a team of `threads` (OpenMP parallel + single) so the tasks it spawns
// spread over the team. Eigen's own multi-threading is switched off meanwhile: its blocking depends on
// the thread count, and our tasks already keep the cores busy.
void ParallelTasks(int threads, const std::function<void()>& work);

// body(i) for every i in [0, items), as OpenMP tasks of the calling team (inside ParallelTasks; elsewhere on
// the calling thread), at most 32 per thread: libgomp runs a whole taskloop of more than 64 tasks per
// thread serially on the thread that meets it (GOMP_taskloop's throttle), which once put ΦᵀΦ's 320 fern
// rows, the Cholesky's 780 tiles and the statistics' chunks on one core. Half the throttle keeps four
// modules' loops at once below it too. The work of each item, and so every result, does not depend on how
// items are grouped into tasks. Returns when every item is done.
void TaskLoop(int items, const std::function<void(int)>& body);

// Statistics of one stage's pixels shared by every boosted ferns of the stage.
struct PixelStatistics {
  int num_samples = 0;
  int num_features = 0;
  Eigen::VectorXd sum;                                                 // Σ_n x_n (exact)
  Eigen::MatrixXd covariance;                                          // M × M population covariance of the pixels
  std::vector<uint8_t, HugePageScratchAllocator<uint8_t>> by_feature;  // M × N feature-major copy, for scans
                                                                       // over one feature
  const uint8_t* column(int feature) const { return by_feature.data() + static_cast<size_t>(feature) * num_samples; }
};
PixelStatistics ComputePixelStatistics(const FeatureMatrix& pixels);

// The pair (a, b), a < b, maximising corr(y, x_a − x_b)² given cov(x_i, y) for all i and the pixel
// covariance; ties go to the first pair in (a, b) order. Pairs whose difference has (near) zero
// variance over the samples are skipped; returns {0, 1} when every pair is degenerate.
std::pair<int, int> SelectPixelPair(const Eigen::VectorXd& cov_with_target, const Eigen::MatrixXd& pixel_covariance,
                                    int num_samples);

struct BoostedFerns {
  int depth = 0;
  int num_outputs = 0;                   // Q: the width of the target block
  std::vector<NodeTest> tests;           // K × F
  std::vector<float> leaves;             // K × 2^F × Q
  Eigen::VectorXd residual_sum_squares;  // Q: Σ_n residual² after all K ferns
  int num_ferns() const { return depth ? static_cast<int>(tests.size()) / depth : 0; }
};

struct FernTrainingOptions {
  int depth = 5;
  double shrinkage = 1000.0;
  double threshold_fraction = kThresholdFraction;
};

// One module of a modular boosted ferns: columns [first_output, first_output + num_outputs) of the
// targets, fitted by `ferns` ferns; fern k draws its randomness from SeedForItem(seed, stream, k).
struct FernModule {
  int first_output = 0;
  int num_outputs = 0;
  int ferns = 0;
  uint64_t stream = 0;
};

// Boosted ferns (ESR's second level) for every module (ESR: one module of all P columns; GoMBF: one per
// modality): each fern fits the residual its module's earlier ferns left. The modules are independent
// and each result equals training that module alone, but their k-th ferns are trained together: one
// pass over the samples applies and sums the k-th fern of every module, so the N × M pixels stream from
// memory once per fern index instead of once per fern (the pass is bound by memory), and the modules'
// feature selections run side by side.
struct ModularBoostedFerns {
  std::vector<BoostedFerns> modules;
  // (Σ K) × N: the leaf of every training sample in every fern, the modules' ferns in module order.
  std::vector<uint8_t, HugePageScratchAllocator<uint8_t>> training_leaf;
};
ModularBoostedFerns TrainModularBoostedFerns(const FeatureMatrix& pixels, const PixelStatistics& stats,
                                             const Eigen::MatrixXf& targets, const std::vector<FernModule>& modules,
                                             const FernTrainingOptions& options, uint64_t seed);

// Eq. 8: re-fits every leaf of the concatenated ferns to all P targets by ridge regression,
// (ΦᵀΦ + λI) W = ΦᵀY with λ = ridge_lambda · N / 2^F (the mean diagonal of ΦᵀΦ). `training_leaf` is
// K × N (ModularBoostedFerns::training_leaf). The normal equations are built once
// (BuildRidgeSystem) and can be solved for several λ (SolveRidgeSystem), which is how a stage chooses λ
// on validation data.
struct RidgeSystem {
  int num_samples = 0;
  int depth = 0;
  Eigen::MatrixXf gram;            // ΦᵀΦ, lower triangle (D × D, D = K · 2^F); counts, exact below 2^24 samples
  Eigen::MatrixXd rhs;             // ΦᵀY (D × P)
  Eigen::VectorXd target_squares;  // ‖Y‖² per output
};
RidgeSystem BuildRidgeSystem(std::span<const uint8_t> training_leaf, int num_ferns, int depth,
                             const Eigen::MatrixXf& targets);
// Returns W row-major: (K·2^F) × P, i.e. the fern × leaf × output leaf layout. `keep_system` false
// factorises the Gram matrix in place (the system is spent); true works on a copy (one more D × D).
// `residual_sum_squares` (P) receives Σ_n (y − Φw)² per output, exactly from the ridge system: with
// (ΦᵀΦ + λI)W = B, ‖Y − ΦW‖² = ‖Y‖² − ⟨W, B⟩ − λ‖W‖² per column (no pass over the samples).
std::vector<float> SolveRidgeSystem(RidgeSystem& system, double ridge_lambda, bool keep_system,
                                    Eigen::VectorXd* residual_sum_squares = nullptr);
// Build + solve for one λ.
std::vector<float> GlobalLeafRefit(std::span<const uint8_t> training_leaf, int num_ferns, int depth,
                                   const Eigen::MatrixXf& targets, double ridge_lambda,
                                   Eigen::VectorXd* residual_sum_squares = nullptr);

// In-place lower Cholesky factorisation A = L Lᵀ of a symmetric positive-definite matrix (only the
// lower triangle is read), right-looking by blocks with the tile updates spread over tasks. Fails
// naming `what` when A is not positive definite.
void BlockedCholesky(Eigen::MatrixXd& matrix, const char* what);
void BlockedCholesky(Eigen::MatrixXf& matrix, const char* what);
// Solves L Lᵀ X = B in place for the factor of BlockedCholesky; columns in a fixed number of blocks.
void CholeskySolveInPlace(const Eigen::MatrixXd& factor, Eigen::MatrixXd& rhs);
void CholeskySolveInPlace(const Eigen::MatrixXf& factor, Eigen::MatrixXf& rhs);

}  // namespace gombf::fern_detail
