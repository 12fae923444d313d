#include "gombf/geometry/contour.h"

#include <limits>

namespace gombf {

std::array<int, kNumLandmarks> SelectLandmarkPoints(const LandmarkBasis& basis, const Eigen::Matrix3Xd& points_in_cam,
                                                    const Eigen::Matrix3d& R_cam_from_model,
                                                    const PinholeCamera& camera) {
  std::array<int, kNumLandmarks> selected = basis.landmark_points();
  // The face's horizontal axis (model +x) as seen in the image; with roll the "outermost" direction
  // turns with the face.
  const Eigen::Vector3d x_axis_in_cam = R_cam_from_model.col(0);
  Eigen::Vector2d image_axis(x_axis_in_cam.x(), x_axis_in_cam.y());
  if (image_axis.squaredNorm() < 1e-12) return selected;
  image_axis.normalize();
  const auto& sides = basis.landmark_side();
  for (int j = 0; j < kNumJawLandmarks; ++j) {
    const int side = sides[j];
    if (side == 0) continue;  // the chin stays
    const auto& candidates = basis.contour_points()[j];
    double best_score = -std::numeric_limits<double>::infinity();
    for (int point : candidates) {
      const Eigen::Vector3d p = points_in_cam.col(point);
      if (p.z() <= 0) continue;
      const Eigen::Vector2d pixel = camera.Project(p);
      const double score = side * image_axis.dot(pixel);
      if (score > best_score) {
        best_score = score;
        selected[j] = point;
      }
    }
  }
  return selected;
}

}  // namespace gombf
