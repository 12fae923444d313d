#include "gombf/regression/training_pairs.h"

#include "gombf/core/error.h"
#include "gombf/core/random.h"

namespace gombf {

MotionVector TruthMotion(const TrainingSample& sample) {
  MotionVector truth(static_cast<int>(sample.expression.size()));
  truth.expression() = sample.expression;
  truth.rotation() = sample.rotation.AsVector();
  truth.translation_cm() = sample.translation_cm;
  truth.displacement_px() = sample.displacement_px;
  return truth;
}

Eigen::MatrixXd ExpressionPool(const TrainingSet& set) {
  GOMBF_CHECK(!set.samples.empty(), "training set: no samples");
  const int m = static_cast<int>(set.samples.front().expression.size());
  Eigen::MatrixXd pool(m, set.samples.size());
  for (size_t i = 0; i < set.samples.size(); ++i) {
    GOMBF_CHECK(set.samples[i].expression.size() == m, "training set: sample {} ({}) has {} expression weights, not {}",
                i, set.samples[i].image.string(), set.samples[i].expression.size(), m);
    pool.col(i) = set.samples[i].expression;
  }
  return pool;
}

TrainingStarts MakeTrainingStarts(const TrainingSet& set, const Eigen::MatrixXd& expression_pool, bool pool_is_set,
                                  const CascadeOptions& options, uint64_t stream) {
  options.Validate();
  GOMBF_CHECK(!set.samples.empty(), "training pairs: the training set is empty");
  const int m = static_cast<int>(expression_pool.rows());
  const int per_image = options.starts_per_image();
  const int images = static_cast<int>(set.samples.size());
  const int pool_size = static_cast<int>(expression_pool.cols());
  GOMBF_CHECK(options.random_expression_starts == 0 || pool_size >= (pool_is_set ? 2 : 1),
              "training pairs: random-expression starts need at least two training images");
  TrainingStarts starts;
  const int64_t total = static_cast<int64_t>(images) * per_image;
  GOMBF_CHECK(total < (1ll << 31), "training pairs: {} pairs are too many", total);
  starts.image.resize(total);
  starts.kind.resize(total);
  const MotionLayout layout{m};
  starts.motion.resize(layout.size(), total);
  const double sigma_theta = Radians(options.rotation_sigma_deg);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < images; ++i) {
    const TrainingSample& sample = set.samples[i];
    const MotionVector truth = TruthMotion(sample);
    for (int j = 0; j < per_image; ++j) {
      const int64_t n = static_cast<int64_t>(i) * per_image + j;
      Rng rng(SeedForItem(options.seed, stream, static_cast<uint64_t>(n)));
      MotionVector start = truth;
      start.displacement_px().setZero();
      StartKind kind;
      if (j < options.random_expression_starts) {
        kind = StartKind::kRandomExpression;
        int other = UniformInt(rng, 0, pool_size - (pool_is_set ? 2 : 1));
        if (pool_is_set && other >= i) ++other;  // never the image's own δ
        start.expression() = expression_pool.col(other);
        if (options.expression_start_pose_fraction > 0) {
          const double share = options.expression_start_pose_fraction;
          for (int k = 0; k < 3; ++k) start.rotation()[k] += share * sigma_theta * StandardNormal(rng);
          for (int k = 0; k < 2; ++k)
            start.translation_cm()[k] += share * options.translation_sigma_cm * StandardNormal(rng);
          start.translation_cm()[2] +=
              share * options.translation_depth_sigma_fraction * truth.translation_cm()[2] * StandardNormal(rng);
        }
      } else if (j < options.random_expression_starts + options.random_rotation_starts) {
        kind = StartKind::kRandomRotation;
        for (int k = 0; k < 3; ++k) start.rotation()[k] += sigma_theta * StandardNormal(rng);
      } else {
        kind = StartKind::kRandomTranslation;
        start.translation_cm()[0] += options.translation_sigma_cm * StandardNormal(rng);
        start.translation_cm()[1] += options.translation_sigma_cm * StandardNormal(rng);
        start.translation_cm()[2] +=
            options.translation_depth_sigma_fraction * truth.translation_cm()[2] * StandardNormal(rng);
      }
      starts.image[n] = i;
      starts.kind[n] = kind;
      starts.motion.col(n) = start.flat();
    }
  }
  return starts;
}

}  // namespace gombf
