// The pinhole camera: focal length in pixels, principal point, image size.
#pragma once

#include <Eigen/Core>

namespace gombf {

struct PinholeCamera {
  double focal_length_px = 1000.0;
  double cx = 320.0;  // principal point, pixels
  double cy = 240.0;
  int width = 640;
  int height = 480;

  // The developers' default: f = 1000 px at 640 px width, scaled with the width; principal point at
  // the image centre.
  static PinholeCamera Default(int width, int height);

  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const {
    return {focal_length_px * point_in_cam.x() / point_in_cam.z() + cx,
            focal_length_px * point_in_cam.y() / point_in_cam.z() + cy};
  }
  // Projects every column (3×N camera-frame points → 2×N pixels).
  Eigen::Matrix2Xd Project(const Eigen::Matrix3Xd& points_in_cam) const;
  // The 3×3 intrinsic matrix K.
  Eigen::Matrix3d IntrinsicMatrix() const;
  // Fails with a message if a field is not finite or not positive where it must be.
  void Validate() const;
};

}  // namespace gombf
