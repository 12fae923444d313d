#include "gombf/geometry/camera.h"

#include <cmath>

#include "gombf/core/error.h"

namespace gombf {

PinholeCamera PinholeCamera::Default(int width, int height) {
  PinholeCamera camera;
  camera.width = width;
  camera.height = height;
  camera.focal_length_px = 1000.0 * width / 640.0;
  camera.cx = width / 2.0;
  camera.cy = height / 2.0;
  return camera;
}

Eigen::Matrix2Xd PinholeCamera::Project(const Eigen::Matrix3Xd& points_in_cam) const {
  Eigen::Matrix2Xd pixels(2, points_in_cam.cols());
  for (Eigen::Index i = 0; i < points_in_cam.cols(); ++i) pixels.col(i) = Project(Eigen::Vector3d(points_in_cam.col(i)));
  return pixels;
}

Eigen::Matrix3d PinholeCamera::IntrinsicMatrix() const {
  Eigen::Matrix3d K;
  K << focal_length_px, 0, cx, 0, focal_length_px, cy, 0, 0, 1;
  return K;
}

void PinholeCamera::Validate() const {
  GOMBF_CHECK(std::isfinite(focal_length_px) && focal_length_px > 0, "camera: focal length {} must be positive",
              focal_length_px);
  GOMBF_CHECK(std::isfinite(cx) && std::isfinite(cy), "camera: principal point ({}, {}) must be finite", cx, cy);
  GOMBF_CHECK(width > 0 && height > 0, "camera: image size {}x{} must be positive", width, height);
}

}  // namespace gombf
