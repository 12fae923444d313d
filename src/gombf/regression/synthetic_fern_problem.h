// A controlled stage-regression problem for tests and benchmarks of StageRegressor: random 8-bit
// pixels and motion-vector targets that are a known nonlinear function of a few hidden pixel
// differences, with modalities of very different scales (θ in radians, D in pixels), as in the tracker.
//
// Hidden structure (fixed by `seed`, independent of N): 12 latent variables
// z_j = tanh((x[a_j] − x[b_j]) / 40), each output a random mix of its modality's latents plus the
// products of some latent pairs (interactions a single fern level cannot represent):
//   δ ← z_0..z_3 (z_2, z_3 shared with D), θ ← z_4..z_6, t ← z_7, z_8, D ← z_2, z_3, z_9..z_11;
// scales: δ 0.3, θ 0.05 rad, t 1 cm, D 4 px; plus Gaussian noise of `noise` × the scale.
#pragma once

#include <Eigen/Core>

#include <cstdint>

#include "gombf/geometry/motion_vector.h"
#include "gombf/regression/stage_regressor.h"

namespace gombf {

struct SyntheticFernProblemOptions {
  int samples = 2000;
  int features = 64;        // M ≥ 24 (the latents use 24 distinct feature indices)
  int num_expressions = 8;  // P = num_expressions + 3 + 3 + 136
  double noise = 0.05;
  uint64_t seed = 1;         // the hidden function
  uint64_t sample_seed = 2;  // the samples (draw held-out sets with another value)
  int threads = 0;
};

struct SyntheticFernProblem {
  MotionLayout layout;
  FeatureMatrix pixels;
  Eigen::MatrixXf targets;  // N × P
};

SyntheticFernProblem MakeSyntheticFernProblem(const SyntheticFernProblemOptions& options);

}  // namespace gombf
