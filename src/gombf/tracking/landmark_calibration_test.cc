#include "gombf/tracking/landmark_calibration.h"

#include <gtest/gtest.h>

#include <cmath>

#include "error_message.h"
#include "gombf/geometry/rotation.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;

constexpr double kFocalPx = 1000.0;

// A frontal-ish face: 68 points on a 90 px wide grid around (320, 240).
Landmarks2D Face(double x0 = 320, double y0 = 240) {
  Landmarks2D points;
  for (int i = 0; i < kNumLandmarks; ++i) points.col(i) = Eigen::Vector2d(x0 - 45 + (i % 10) * 10.0, y0 - 40 + i);
  points.col(kRightEyeOuterCorner) = Eigen::Vector2d(x0 - 35, y0 - 20);
  points.col(kLeftEyeOuterCorner) = Eigen::Vector2d(x0 + 35, y0 - 20);
  return points;
}

// Offsets of a few pixels that differ per landmark (a person's own shape).
Landmarks2D PersonOffsets() {
  Landmarks2D offsets;
  for (int i = 0; i < kNumLandmarks; ++i) offsets.col(i) = Eigen::Vector2d(std::sin(i) * 3.0, std::cos(1.7 * i) * 2.0);
  return offsets;
}

TEST(LandmarkCalibration, IsZeroUntilItsFramesAreObservedThenTheMeanDifference) {
  LandmarkCalibration calibration({.frames = 3, .weight = 1.0, .max_disagreement = 0.15});
  const Eigen::Matrix3d R = CameraFromModelRotation({});
  const Landmarks2D tracked = Face();
  EXPECT_TRUE(calibration.collecting());
  EXPECT_FALSE(calibration.ready());
  // Three observations whose differences average to PersonOffsets().
  const double scales[3] = {0.5, 1.0, 1.5};
  for (double scale : scales) {
    EXPECT_TRUE((calibration.Correction(R, 60, kFocalPx).array() == 0).all());
    EXPECT_TRUE(calibration.Observe(tracked + scale * PersonOffsets(), tracked, R, 60, kFocalPx));
  }
  EXPECT_TRUE(calibration.ready());
  EXPECT_FALSE(calibration.collecting());
  EXPECT_EQ(calibration.observations(), 3);
  EXPECT_LT((calibration.Correction(R, 60, kFocalPx) - PersonOffsets()).cwiseAbs().maxCoeff(), 1e-9);
  // No further observation is taken once complete.
  EXPECT_FALSE(calibration.Observe(tracked + 10 * PersonOffsets(), tracked, R, 60, kFocalPx));
  EXPECT_LT((calibration.Correction(R, 60, kFocalPx) - PersonOffsets()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LandmarkCalibration, TheCorrectionTurnsAndScalesWithTheHead) {
  LandmarkCalibration calibration({.frames = 1, .weight = 1.0});
  const Eigen::Matrix3d R_observed = CameraFromModelRotation({.yaw = 0.1, .pitch = -0.05, .roll = 0.2});
  ASSERT_TRUE(calibration.Observe(Face() + PersonOffsets(), Face(), R_observed, 60, kFocalPx));
  // The same pose at twice the depth: half the pixels.
  EXPECT_LT((calibration.Correction(R_observed, 120, kFocalPx) - 0.5 * PersonOffsets()).cwiseAbs().maxCoeff(), 1e-9);
  // A further in-plane roll of 30° turns every offset in the image, keeping (nearly) its length.
  const Eigen::Matrix3d R_rolled = CameraFromModelRotation({.yaw = 0.1, .pitch = -0.05, .roll = 0.2 + Radians(30)});
  const Landmarks2D turned = calibration.Correction(R_rolled, 60, kFocalPx);
  for (int i = 0; i < kNumLandmarks; ++i) {
    EXPECT_NEAR(turned.col(i).norm(), PersonOffsets().col(i).norm(), 0.35)
        << i;  // yaw/pitch change the length a little
  }
  // Exactly: R_rolled · R_observedᵀ applied to the camera-plane offsets.
  Landmarks3D offsets_cm = Landmarks3D::Zero();
  offsets_cm.topRows<2>() = PersonOffsets() * (60 / kFocalPx);
  const Landmarks3D expected_cm = R_rolled * R_observed.transpose() * offsets_cm;
  EXPECT_LT((turned - expected_cm.topRows<2>() * (kFocalPx / 60)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LandmarkCalibration, WeightScalesTheCorrection) {
  LandmarkCalibration calibration({.frames = 1, .weight = 0.25});
  const Eigen::Matrix3d R = CameraFromModelRotation({});
  ASSERT_TRUE(calibration.Observe(Face() + PersonOffsets(), Face(), R, 60, kFocalPx));
  EXPECT_LT((calibration.Correction(R, 60, kFocalPx) - 0.25 * PersonOffsets()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LandmarkCalibration, LeavesOutDisagreeingOrBrokenObservationsAndResets) {
  LandmarkCalibration calibration({.frames = 2, .weight = 1.0, .max_disagreement = 0.15});
  const Eigen::Matrix3d R = CameraFromModelRotation({});
  // 20 px everywhere on a 70 px eye distance: 0.29, one of the two is off the face.
  EXPECT_FALSE(calibration.Observe(Face(340), Face(320), R, 60, kFocalPx));
  Landmarks2D broken = Face();
  broken(0, 5) = std::nan("");
  EXPECT_FALSE(calibration.Observe(broken, Face(), R, 60, kFocalPx));
  EXPECT_FALSE(calibration.Observe(Face(), Face(), R, 0, kFocalPx));
  EXPECT_EQ(calibration.observations(), 0);
  EXPECT_EQ(calibration.attempts(), 3);
  EXPECT_TRUE(calibration.Observe(Face() + PersonOffsets(), Face(), R, 60, kFocalPx));
  EXPECT_EQ(calibration.observations(), 1);
  EXPECT_EQ(calibration.attempts(), 4);
  // 4 = 2 × frames offered: observing ends, and one accepted of two is enough for a correction.
  EXPECT_FALSE(calibration.collecting());
  EXPECT_TRUE(calibration.ready());
  EXPECT_FALSE(calibration.Observe(Face() + PersonOffsets(), Face(), R, 60, kFocalPx));
  EXPECT_EQ(calibration.attempts(), 4);
  calibration.Reset();
  EXPECT_EQ(calibration.observations(), 0);
  EXPECT_EQ(calibration.attempts(), 0);
  EXPECT_TRUE(calibration.collecting());
}

TEST(LandmarkCalibration, GivesUpAfterTwiceItsFramesWithTooFewAccepted) {
  LandmarkCalibration calibration({.frames = 3, .weight = 1.0, .max_disagreement = 0.15});
  const Eigen::Matrix3d R = CameraFromModelRotation({});
  EXPECT_TRUE(calibration.Observe(Face() + PersonOffsets(), Face(), R, 60, kFocalPx));
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(calibration.Observe(Face(400), Face(320), R, 60, kFocalPx));
  // Six offered, one accepted (< half of 3): no correction, and no further detector runs are wanted.
  EXPECT_FALSE(calibration.collecting());
  EXPECT_FALSE(calibration.ready());
  EXPECT_TRUE((calibration.Correction(R, 60, kFocalPx).array() == 0).all());
}

TEST(LandmarkCalibration, OffWithoutFramesAndBadOptionsAreRefusedByName) {
  const LandmarkCalibration off({.frames = 0});
  EXPECT_FALSE(off.collecting());
  EXPECT_FALSE(off.ready());
  EXPECT_TRUE((off.Correction(CameraFromModelRotation({}), 60, kFocalPx).array() == 0).all());
  EXPECT_NE(ErrorMessageOf([] { LandmarkCalibration({.frames = -1}); }).find("--calibration-frames"),
            std::string::npos);
  EXPECT_NE(ErrorMessageOf([] { LandmarkCalibration({.frames = 5, .weight = 1.5}); }).find("--calibration-weight"),
            std::string::npos);
  EXPECT_NE(ErrorMessageOf([] { LandmarkCalibration({.frames = 5, .max_disagreement = 0}); }).find("disagreement"),
            std::string::npos);
}

}  // namespace
}  // namespace gombf
