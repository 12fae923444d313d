#include "gombf/projection/contour.h"

#include <limits>

namespace gombf {

namespace {

// For each jaw landmark with a side, the candidate whose image position lies furthest out along the
// face's horizontal axis (model +x as seen in the image; with roll the "outermost" direction turns
// with the face). pixel_of(point, pixel) returns false for points behind the camera.
template <typename PixelOf>
std::array<int, kNumLandmarks> SelectOutermost(const LandmarkBasis& basis, const Eigen::Matrix3d& R_cam_from_model,
                                               PixelOf pixel_of) {
  std::array<int, kNumLandmarks> selected = basis.landmark_points();
  const Eigen::Vector3d x_axis_in_cam = R_cam_from_model.col(0);
  Eigen::Vector2d image_axis(x_axis_in_cam.x(), x_axis_in_cam.y());
  if (image_axis.squaredNorm() < 1e-12) return selected;
  image_axis.normalize();
  const auto& sides = basis.landmark_side();
  for (int j = 0; j < kNumJawLandmarks; ++j) {
    const int side = sides[j];
    if (side == 0) continue;  // the chin stays
    double best_score = -std::numeric_limits<double>::infinity();
    for (int point : basis.contour_points()[j]) {
      Eigen::Vector2d pixel;
      if (!pixel_of(point, pixel)) continue;
      const double score = side * image_axis.dot(pixel);
      if (score > best_score) {
        best_score = score;
        selected[j] = point;
      }
    }
  }
  return selected;
}

}  // namespace

std::array<int, kNumLandmarks> SelectLandmarkPoints(const LandmarkBasis& basis, const Eigen::Matrix3Xd& points_in_cam,
                                                    const Eigen::Matrix3d& R_cam_from_model,
                                                    const PinholeCamera& camera) {
  return SelectOutermost(basis, R_cam_from_model, [&](int point, Eigen::Vector2d& pixel) {
    const Eigen::Vector3d p = points_in_cam.col(point);
    if (p.z() <= 0) return false;
    pixel = camera.Project(p);
    return true;
  });
}

std::array<int, kNumLandmarks> SelectLandmarkPointsInImage(const LandmarkBasis& basis, const float* x_px,
                                                           const float* y_px, const float* z_cm,
                                                           const Eigen::Matrix3d& R_cam_from_model) {
  return SelectOutermost(basis, R_cam_from_model, [&](int point, Eigen::Vector2d& pixel) {
    if (!(z_cm[point] > 0)) return false;
    pixel = {x_px[point], y_px[point]};
    return true;
  });
}

}  // namespace gombf
