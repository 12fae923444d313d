// Guess-truth training pairs (paper IV.C.1): for every labelled image, starts that simulate the motion
// between two video frames. Each start perturbs one part of the truth P̂ and sets D = 0:
//   random expression   δ⁰ = δ̂ of another, randomly chosen training image    (30 per image), with
//                       pose noise at CascadeOptions::expression_start_pose_fraction of the σs below
//   random rotation     θ⁰ = θ̂ + N(0, σ_θ) per Euler angle                    (8 per image)
//   random translation  t⁰ = t̂ + (N(0, σ_t), N(0, σ_t), N(0, f_z·t̂_z))        (8 per image)
// Every start has its own random stream (SeedForItem(seed, stream, image·starts + j)), so the pairs do
// not depend on the thread count or on which other images are in the set.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "gombf/geometry/camera.h"
#include "gombf/geometry/motion_vector.h"
#include "gombf/io/training_set.h"
#include "gombf/regression/cascade.h"

namespace gombf {

enum class StartKind : uint8_t { kRandomExpression = 0, kRandomRotation = 1, kRandomTranslation = 2 };

struct TrainingStarts {
  std::vector<int> image;  // training image of each pair
  std::vector<StartKind> kind;
  Eigen::MatrixXd motion;  // P × N: the start P⁰ of each pair (the cascade updates it in place)
  int size() const { return static_cast<int>(image.size()); }
};

// The truth P̂ = [δ̂; θ̂; t̂; D̂] of a labelled sample (its camera: sample.camera).
MotionVector TruthMotion(const TrainingSample& sample);

// Starts for every sample of `set`. Random expressions are drawn from the columns of
// `expression_pool` (m_exp × K); `pool_is_set` says the pool's column i is sample i's own δ, which is
// then never drawn for sample i (training); validation passes the training pool with false.
TrainingStarts MakeTrainingStarts(const TrainingSet& set, const Eigen::MatrixXd& expression_pool, bool pool_is_set,
                                  const CascadeOptions& options, uint64_t stream);

// Every training δ as one column (the tracker file's training expression set).
Eigen::MatrixXd ExpressionPool(const TrainingSet& set);

}  // namespace gombf
