#include "gombf/regression/training_pairs.h"

#include <gtest/gtest.h>

#include <cmath>

#include "gombf/regression/procedural_faces.h"

namespace gombf {
namespace {

TEST(TrainingPairs, StartsPerturbOnePartEachAndAreSeeded) {
  const FaceModel model = ProceduralFaceModel();
  const ProceduralSet data = MakeProceduralSet(model, 20, 3, 96, 96);
  CascadeOptions options;
  options.rotation_sigma_deg = 6;
  options.translation_sigma_cm = 1.5;
  const Eigen::MatrixXd pool = ExpressionPool(data.set);
  const TrainingStarts starts = MakeTrainingStarts(data.set, pool, true, options, 1);
  ASSERT_EQ(starts.size(), 20 * 46);
  const MotionLayout layout{model.num_expressions()};
  double rotation_sq = 0, translation_xy_sq = 0, depth_rel_sq = 0;
  int rotation_count = 0, translation_count = 0;
  for (int n = 0; n < starts.size(); ++n) {
    const int image = starts.image[n];
    const int j = n % 46;
    EXPECT_EQ(image, n / 46);
    const MotionVector truth = TruthMotion(data.set.samples[image]);
    const MotionVector start(model.num_expressions(), starts.motion.col(n));
    EXPECT_EQ(start.displacement_px().norm(), 0.0);  // D = 0 for every start
    if (j < 30) {
      EXPECT_EQ(starts.kind[n], StartKind::kRandomExpression);
      EXPECT_EQ(start.rotation(), truth.rotation());
      EXPECT_EQ(start.translation_cm(), truth.translation_cm());
      // Another image's δ, never its own.
      bool found_other = false;
      for (int i = 0; i < 20; ++i)
        if (i != image && pool.col(i) == start.expression()) found_other = true;
      EXPECT_TRUE(found_other);
    } else if (j < 38) {
      EXPECT_EQ(starts.kind[n], StartKind::kRandomRotation);
      EXPECT_EQ(start.expression(), truth.expression());
      EXPECT_EQ(start.translation_cm(), truth.translation_cm());
      rotation_sq += (start.rotation() - truth.rotation()).squaredNorm();
      rotation_count += 3;
    } else {
      EXPECT_EQ(starts.kind[n], StartKind::kRandomTranslation);
      EXPECT_EQ(start.expression(), truth.expression());
      EXPECT_EQ(start.rotation(), truth.rotation());
      const Eigen::Vector3d d = start.translation_cm() - truth.translation_cm();
      translation_xy_sq += d.head<2>().squaredNorm();
      depth_rel_sq += std::pow(d.z() / truth.translation_cm().z(), 2);
      translation_count += 1;
    }
  }
  // Sample σ within ~25% of the asked σ (160 angle draws, 160 xy draws, 160 depth draws).
  EXPECT_NEAR(Degrees(std::sqrt(rotation_sq / rotation_count)), 6.0, 1.5);
  EXPECT_NEAR(std::sqrt(translation_xy_sq / (2 * translation_count)), 1.5, 0.4);
  EXPECT_NEAR(std::sqrt(depth_rel_sq / translation_count), 0.05, 0.015);
  // Same seed, same starts; another seed, other starts.
  EXPECT_EQ(MakeTrainingStarts(data.set, pool, true, options, 1).motion, starts.motion);
  options.seed = 2;
  EXPECT_NE(MakeTrainingStarts(data.set, pool, true, options, 1).motion, starts.motion);
}

TEST(TrainingPairs, TargetIsTheRemainingIncrement) {
  Eigen::VectorXd truth(3), current(3);
  truth << 1, 2, 3;
  current << 0.5, 2.5, 3;
  float target[3];
  StageTarget(truth, current, target);
  EXPECT_FLOAT_EQ(target[0], 0.5f);
  EXPECT_FLOAT_EQ(target[1], -0.5f);
  EXPECT_FLOAT_EQ(target[2], 0.f);
}

}  // namespace
}  // namespace gombf
