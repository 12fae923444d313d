#include "gombf/regression/synthetic_fern_problem.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/core/random.h"
#include "gombf/core/thread_count.h"

namespace gombf {

namespace {

constexpr int kLatents = 12;

struct ModalityRecipe {
  Modality modality;
  double scale;
  std::vector<int> latents;
};

}  // namespace

SyntheticFernProblem MakeSyntheticFernProblem(const SyntheticFernProblemOptions& options) {
  GOMBF_CHECK(options.samples >= 1, "synthetic fern problem: {} samples", options.samples);
  GOMBF_CHECK(options.features >= 2 * kLatents && options.features <= 65535,
              "synthetic fern problem: {} features (expected {}..65535)", options.features, 2 * kLatents);
  GOMBF_CHECK(options.num_expressions >= 1, "synthetic fern problem: {} expressions", options.num_expressions);
  GOMBF_CHECK(std::isfinite(options.noise) && options.noise >= 0, "synthetic fern problem: noise {}", options.noise);
  SyntheticFernProblem problem;
  problem.layout = MotionLayout{options.num_expressions};
  const int N = options.samples;
  const int M = options.features;
  const int P = problem.layout.size();

  // The hidden function: latent pixel pairs (24 distinct features) and per-output mixing weights.
  Rng rng(SeedForItem(options.seed, 0x46524e, 0));
  std::vector<int> order(M);
  std::iota(order.begin(), order.end(), 0);
  for (int i = 0; i < 2 * kLatents; ++i) std::swap(order[i], order[UniformInt(rng, i, M - 1)]);
  const std::vector<ModalityRecipe> recipes = {
      {Modality::kExpression, 0.3, {0, 1, 2, 3}},
      {Modality::kRotation, 0.05, {4, 5, 6}},
      {Modality::kTranslation, 1.0, {7, 8}},
      {Modality::kDisplacement, 4.0, {2, 3, 9, 10, 11}},
  };
  // weights(p, j) for the latents, interaction(p) for the product of the modality's first two latents.
  Eigen::MatrixXd weights = Eigen::MatrixXd::Zero(P, kLatents);
  Eigen::VectorXd interaction = Eigen::VectorXd::Zero(P);
  std::vector<std::array<int, 2>> interaction_pair(P);
  Eigen::VectorXd scale(P);
  for (const ModalityRecipe& recipe : recipes) {
    const int first = problem.layout.offset(recipe.modality);
    for (int p = first; p < first + problem.layout.length(recipe.modality); ++p) {
      for (int j : recipe.latents) weights(p, j) = StandardNormal(rng);
      interaction[p] = StandardNormal(rng);
      interaction_pair[p] = {recipe.latents[0], recipe.latents[1]};
      // Unit variance of the noiseless part before scaling (latents have variance ≲ 1).
      const double norm = std::sqrt(weights.row(p).squaredNorm() + interaction[p] * interaction[p]);
      weights.row(p) /= norm;
      interaction[p] /= norm;
      scale[p] = recipe.scale;
    }
  }

  problem.pixels = FeatureMatrix(N, M);
  problem.targets.resize(N, P);
  const int threads = ResolveThreadCount(options.threads);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int n = 0; n < N; ++n) {
    Rng sample_rng(SeedForItem(options.sample_seed, 0x5049, static_cast<uint64_t>(n)));
    uint8_t* x = problem.pixels.row(n);
    for (int m = 0; m < M; m += 8) {
      uint64_t bits = sample_rng();
      for (int b = 0; b < 8 && m + b < M; ++b, bits >>= 8) x[m + b] = static_cast<uint8_t>(bits);
    }
    std::array<double, kLatents> z;
    for (int j = 0; j < kLatents; ++j) z[j] = std::tanh((int{x[order[2 * j]]} - int{x[order[2 * j + 1]]}) / 40.0);
    for (int p = 0; p < P; ++p) {
      double value = interaction[p] * z[interaction_pair[p][0]] * z[interaction_pair[p][1]];
      for (int j = 0; j < kLatents; ++j) value += weights(p, j) * z[j];
      value += options.noise * StandardNormal(sample_rng);
      problem.targets(n, p) = static_cast<float>(scale[p] * value);
    }
  }
  return problem;
}

}  // namespace gombf
