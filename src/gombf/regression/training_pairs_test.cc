#include "gombf/regression/training_pairs.h"

#include <gtest/gtest.h>

#include <cmath>

#include "gombf/core/random.h"
#include "testing/procedural_faces.h"

namespace gombf {
namespace {

// The training starts of `images` procedural faces with σ 6° and 1.5 cm, random-expression starts carrying
// `pose_fraction` of that pose noise.
struct StartsOfProceduralFaces {
  FaceModel model = testing::ProceduralFaceModel();
  testing::ProceduralSet data;
  CascadeOptions options;
  TrainingStarts starts;
  StartsOfProceduralFaces(int images, double pose_fraction)
      : data(testing::MakeProceduralSet(model, images, 3, 96, 96)) {
    options.rotation_sigma_deg = 6;
    options.translation_sigma_cm = 1.5;
    options.expression_start_pose_fraction = pose_fraction;
    starts = MakeTrainingStarts(data.set, ExpressionPool(data.set), true, options, 1);
  }
};

TEST(TrainingPairs, StartsPerturbOnePartEachAndAreSeeded) {
  // The paper's starts: one part perturbed each.
  const StartsOfProceduralFaces faces(20, 0);
  const auto& [model, data, options, starts] = faces;
  const Eigen::MatrixXd pool = ExpressionPool(data.set);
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
  CascadeOptions other_seed = options;
  other_seed.seed = 2;
  EXPECT_NE(MakeTrainingStarts(data.set, pool, true, other_seed, 1).motion, starts.motion);
}

// With expression_start_pose_fraction the random-expression starts carry pose noise at that share of the σs.
TEST(TrainingPairs, ExpressionStartsCarryScaledPoseNoise) {
  const StartsOfProceduralFaces faces(40, 0.5);
  const auto& [model, data, options, starts] = faces;
  double rotation_sq = 0, translation_sq = 0;
  int count = 0;
  for (int n = 0; n < starts.size(); ++n) {
    if (starts.kind[n] != StartKind::kRandomExpression) continue;
    const MotionVector truth = TruthMotion(data.set.samples[starts.image[n]]);
    const MotionVector start(model.num_expressions(), starts.motion.col(n));
    rotation_sq += (start.rotation() - truth.rotation()).squaredNorm();
    translation_sq += (start.translation_cm() - truth.translation_cm()).head<2>().squaredNorm();
    ++count;
  }
  ASSERT_EQ(count, 40 * 30);
  EXPECT_NEAR(Degrees(std::sqrt(rotation_sq / (3 * count))), 3.0, 0.3);
  EXPECT_NEAR(std::sqrt(translation_sq / (2 * count)), 0.75, 0.08);
}

// The target a stage learns, added back as a stage output, lands exactly on the truth, in both encodings.
TEST(TrainingPairs, TargetIsTheRemainingIncrement) {
  const int m = 3;
  const MotionLayout layout{m};
  Rng rng(5);
  Eigen::VectorXd truth(layout.size()), current(layout.size());
  for (int k = 0; k < layout.size(); ++k) {
    truth[k] = StandardNormal(rng);
    current[k] = StandardNormal(rng);
  }
  const int depth = layout.offset(Modality::kTranslation) + 2;
  truth[depth] = 60;
  current[depth] = 55;
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  for (bool scale_free : {false, true}) {
    CascadeOptions options;
    options.scale_free_targets = scale_free;
    const CascadeRegressor cascade(options, FeatureReference{}, m);
    std::vector<float> target(layout.size());
    cascade.StageTarget(truth, current, camera, target.data());
    if (!scale_free) {
      for (int k = 0; k < layout.size(); ++k) EXPECT_FLOAT_EQ(target[k], static_cast<float>(truth[k] - current[k]));
    } else {
      EXPECT_NEAR(target[depth], 5.0 / 55.0, 1e-6);  // relative depth change
      const int d = layout.offset(Modality::kDisplacement);
      EXPECT_NEAR(target[d], (truth[d] - current[d]) * 55.0 / camera.focal_length_px, 1e-6);  // px → cm at the face
    }
    Eigen::VectorXd moved = current;
    cascade.AddStageOutput(target.data(), camera, moved);
    EXPECT_LT((moved - truth).cwiseAbs().maxCoeff(), 1e-5) << "scale_free " << scale_free;
  }
}

// Scale-free targets do not depend on the face's image size: the same face twice as far away (half the
// pixels) with D halved in pixels has the same D and relative-depth targets.
TEST(TrainingPairs, ScaleFreeTargetsIgnoreTheFaceSize) {
  const int m = 2;
  const MotionLayout layout{m};
  CascadeOptions options;
  const CascadeRegressor cascade(options, FeatureReference{}, m);
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  const int depth = layout.offset(Modality::kTranslation) + 2, d = layout.offset(Modality::kDisplacement);
  Eigen::VectorXd truth = Eigen::VectorXd::Zero(layout.size()), current = truth;
  truth[depth] = 52;
  current[depth] = 50;
  truth[d] = 4;  // px
  Eigen::VectorXd far_truth = truth, far_current = current;
  far_truth[depth] *= 2;
  far_current[depth] *= 2;
  far_truth[d] /= 2;
  std::vector<float> near_target(layout.size()), far_target(layout.size());
  cascade.StageTarget(truth, current, camera, near_target.data());
  cascade.StageTarget(far_truth, far_current, camera, far_target.data());
  EXPECT_FLOAT_EQ(near_target[depth], far_target[depth]);
  EXPECT_FLOAT_EQ(near_target[d], far_target[d]);
}

}  // namespace
}  // namespace gombf
