#include "gombf/core/landmarks.h"

#include <gtest/gtest.h>

namespace gombf {
namespace {

TEST(Landmarks, MirrorIsAnInvolution) {
  const auto& mirror = MirroredLandmarkIndex();
  for (int i = 0; i < kNumLandmarks; ++i) EXPECT_EQ(mirror[mirror[i]], i);
  EXPECT_EQ(mirror[kLeftOuterEyeCorner], kRightOuterEyeCorner);
  EXPECT_EQ(mirror[0], 16);
  EXPECT_EQ(mirror[kChin], kChin);
}

TEST(Landmarks, SubsetsLeaveOutInnerMouthCorners) {
  EXPECT_EQ(LandmarkIndices(LandmarkSubset::k68).size(), 68u);
  const auto subset = LandmarkIndices(LandmarkSubset::k66);
  EXPECT_EQ(subset.size(), 66u);
  for (int i : subset) EXPECT_TRUE(i != 60 && i != 64);
}

TEST(Landmarks, ErrorKnownAnswer) {
  Landmarks2D truth = Landmarks2D::Zero();
  truth.col(kLeftOuterEyeCorner) << 0, 0;
  truth.col(kRightOuterEyeCorner) << 100, 0;
  Landmarks2D prediction = truth;
  prediction.row(0).array() += 3.0;  // every point moved 3 px
  EXPECT_NEAR(NormalizedLandmarkError(prediction, truth, LandmarkSubset::k68), 0.03, 1e-12);
  prediction = truth;
  prediction(0, kInnerMouthCornerLeft) += 66.0;  // ignored by the 66-point metric
  EXPECT_NEAR(NormalizedLandmarkError(prediction, truth, LandmarkSubset::k66), 0.0, 1e-12);
  EXPECT_NEAR(NormalizedLandmarkError(prediction, truth, LandmarkSubset::k68), 66.0 / 68.0 / 100.0, 1e-12);
}

}  // namespace
}  // namespace gombf
