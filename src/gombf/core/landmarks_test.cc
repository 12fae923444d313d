#include "gombf/core/landmarks.h"

#include <gtest/gtest.h>

namespace gombf {
namespace {

TEST(Landmarks, MirrorIsAnInvolution) {
  const auto& mirror = MirroredLandmarkIndex();
  for (int i = 0; i < kNumLandmarks; ++i) EXPECT_EQ(mirror[mirror[i]], i);
  EXPECT_EQ(mirror[kRightEyeOuterCorner], kLeftEyeOuterCorner);
  EXPECT_EQ(mirror[0], 16);
  EXPECT_EQ(mirror[kChin], kChin);
}

// Flipping an image of width W moves a pixel centre x to W − 1 − x (0-based) or W + 1 − x (1-based),
// and each point takes its partner's place; flipping twice restores the landmarks.
TEST(Landmarks, MirrorLandmarksKnownAnswer) {
  Landmarks2D points;
  for (int i = 0; i < kNumLandmarks; ++i) points.col(i) << 10 + i, 100 + 2 * i;
  const Landmarks2D zero_based = MirrorLandmarks(points, 200, 0);
  EXPECT_DOUBLE_EQ(zero_based(0, 0), 199 - points(0, 16));
  EXPECT_DOUBLE_EQ(zero_based(1, 0), points(1, 16));
  EXPECT_DOUBLE_EQ(zero_based(0, kChin), 199 - points(0, kChin));
  const Landmarks2D one_based = MirrorLandmarks(points, 200, 1);
  EXPECT_DOUBLE_EQ(one_based(0, kRightEyeOuterCorner), 201 - points(0, kLeftEyeOuterCorner));
  EXPECT_EQ(MirrorLandmarks(one_based, 200, 1), points);
}

TEST(Landmarks, SubsetsLeaveOutInnerMouthCorners) {
  EXPECT_EQ(LandmarkIndices(LandmarkSubset::k68).size(), 68u);
  const auto subset = LandmarkIndices(LandmarkSubset::k66);
  EXPECT_EQ(subset.size(), 66u);
  for (int i : subset) EXPECT_TRUE(i != 60 && i != 64);
}

TEST(Landmarks, ErrorKnownAnswer) {
  Landmarks2D truth = Landmarks2D::Zero();
  truth.col(kRightEyeOuterCorner) << 0, 0;
  truth.col(kLeftEyeOuterCorner) << 100, 0;
  Landmarks2D prediction = truth;
  prediction.row(0).array() += 3.0;  // every point moved 3 px
  EXPECT_NEAR(NormalizedLandmarkError(prediction, truth, LandmarkSubset::k68), 0.03, 1e-12);
  prediction = truth;
  prediction(0, kRightInnerMouthCorner) += 66.0;  // ignored by the 66-point metric
  EXPECT_NEAR(NormalizedLandmarkError(prediction, truth, LandmarkSubset::k66), 0.0, 1e-12);
  EXPECT_NEAR(NormalizedLandmarkError(prediction, truth, LandmarkSubset::k68), 66.0 / 68.0 / 100.0, 1e-12);
}

}  // namespace
}  // namespace gombf
