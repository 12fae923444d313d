#include "gombf/geometry/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "gombf/geometry/camera.h"

namespace gombf {
namespace {

TEST(Rotation, EulerRoundTrip) {
  for (double yaw : {-1.2, -0.3, 0.0, 0.7, 1.4})
    for (double pitch : {-1.0, -0.2, 0.0, 0.5, 1.2})
      for (double roll : {-2.5, -0.4, 0.0, 0.9, 3.0}) {
        const EulerAngles back = EulerFromRotation(RotationFromEuler({yaw, pitch, roll}));
        EXPECT_NEAR(back.yaw, yaw, 1e-12);
        EXPECT_NEAR(back.pitch, pitch, 1e-12);
        EXPECT_NEAR(back.roll, roll, 1e-12);
        const EulerAngles cam = EulerFromCameraFromModelRotation(CameraFromModelRotation({yaw, pitch, roll}));
        EXPECT_NEAR(cam.yaw, yaw, 1e-12);
      }
}

TEST(Rotation, KnownAnswersOfTheConvention) {
  // Frontal: the face's +z (out of the nose) looks at the camera (−z in camera).
  const Eigen::Matrix3d frontal = CameraFromModelRotation({});
  EXPECT_TRUE((frontal * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE((frontal * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitY()));  // up is image-up
  // Positive yaw moves the nose toward the image's right (+x in camera).
  const Eigen::Vector3d nose = CameraFromModelRotation({Radians(30), 0, 0}) * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(nose.x(), std::sin(Radians(30)), 1e-12);
  // Positive pitch moves the nose down in the image (+y in camera).
  EXPECT_GT((CameraFromModelRotation({0, Radians(20), 0}) * Eigen::Vector3d::UnitZ()).y(), 0.3);
  // Rotation matrices are orthonormal with determinant 1.
  const Eigen::Matrix3d R = CameraFromModelRotation({0.3, -0.2, 0.1});
  EXPECT_TRUE((R * R.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(Degrees(RotationAngleBetween(RotationFromEuler({}), RotationFromEuler({Radians(10), 0, 0}))), 10.0, 1e-9);
}

TEST(Camera, DefaultAndProjectionKnownAnswers) {
  const PinholeCamera camera = PinholeCamera::Default(1280, 960);
  EXPECT_DOUBLE_EQ(camera.focal_length_px, 2000.0);
  EXPECT_DOUBLE_EQ(camera.cx, 640.0);
  EXPECT_DOUBLE_EQ(camera.cy, 480.0);
  const Eigen::Vector2d p = camera.Project(Eigen::Vector3d(10, -5, 100));
  EXPECT_DOUBLE_EQ(p.x(), 640.0 + 200.0);
  EXPECT_DOUBLE_EQ(p.y(), 480.0 - 100.0);
  PinholeCamera bad = camera;
  bad.focal_length_px = std::nan("");
  EXPECT_THROW(bad.Validate(), std::exception);
}

}  // namespace
}  // namespace gombf
