#include "gombf/projection/face_projection.h"

#include "gombf/projection/contour.h"

namespace gombf {

Landmarks2D ProjectModelLandmarks(const PersonalizedLandmarkBasis& basis, const MotionVector& motion,
                                  const PinholeCamera& camera, LandmarkSelection* selection, bool reselect_contour,
                                  ProjectionWorkspace* workspace) {
  ProjectionWorkspace local;
  ProjectionWorkspace& work = workspace ? *workspace : local;
  const Eigen::VectorXd expression = motion.expression();
  basis.Points(expression, work.points_in_model);
  const Eigen::Matrix3d R = motion.R_cam_from_model();
  const Eigen::Vector3d t = motion.translation_cm();
  work.points_in_cam.noalias() = R * work.points_in_model;
  work.points_in_cam.colwise() += t;
  LandmarkSelection chosen = selection ? *selection : basis.basis().landmark_points();
  if (selection && reselect_contour) {
    chosen = SelectLandmarkPoints(basis.basis(), work.points_in_cam, R, camera);
    *selection = chosen;
  }
  Landmarks2D landmarks;
  for (int i = 0; i < kNumLandmarks; ++i)
    landmarks.col(i) = camera.Project(Eigen::Vector3d(work.points_in_cam.col(chosen[i])));
  return landmarks;
}

Landmarks2D ProjectLandmarks(const PersonalizedLandmarkBasis& basis, const MotionVector& motion,
                             const PinholeCamera& camera, LandmarkSelection* selection, bool reselect_contour,
                             ProjectionWorkspace* workspace) {
  return ProjectModelLandmarks(basis, motion, camera, selection, reselect_contour, workspace) +
         motion.displacement_px();
}

Landmarks3D ModelLandmarks3D(const PersonalizedLandmarkBasis& basis, const Eigen::VectorXd& expression,
                             const LandmarkSelection& selection) {
  const Eigen::Matrix3Xd points = basis.Points(expression);
  Landmarks3D landmarks;
  for (int i = 0; i < kNumLandmarks; ++i) landmarks.col(i) = points.col(selection[i]);
  return landmarks;
}

}  // namespace gombf
