#include "gombf/geometry/rotation.h"

#include <algorithm>
#include <cmath>

namespace gombf {

Eigen::Matrix3d RotationFromEuler(const EulerAngles& angles) {
  const double cy = std::cos(angles.yaw), sy = std::sin(angles.yaw);
  const double cp = std::cos(angles.pitch), sp = std::sin(angles.pitch);
  const double cr = std::cos(angles.roll), sr = std::sin(angles.roll);
  Eigen::Matrix3d Ry, Rx, Rz;
  Ry << cy, 0, sy, 0, 1, 0, -sy, 0, cy;
  Rx << 1, 0, 0, 0, cp, -sp, 0, sp, cp;
  Rz << cr, -sr, 0, sr, cr, 0, 0, 0, 1;
  return Rz * Rx * Ry;
}

EulerAngles EulerFromRotation(const Eigen::Matrix3d& R) {
  // R(2,:) = [−cp·sy, sp, cp·cy]; R(:,1) = [−sr·cp, cr·cp, sp].
  EulerAngles angles;
  angles.pitch = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
  angles.yaw = std::atan2(-R(2, 0), R(2, 2));
  angles.roll = std::atan2(-R(0, 1), R(1, 1));
  return angles;
}

Eigen::Matrix3d FrontalCameraFromModel() { return Eigen::Vector3d(1, -1, -1).asDiagonal(); }

Eigen::Matrix3d CameraFromModelRotation(const EulerAngles& angles) {
  return FrontalCameraFromModel() * RotationFromEuler(angles);
}

EulerAngles EulerFromCameraFromModelRotation(const Eigen::Matrix3d& R_cam_from_model) {
  return EulerFromRotation(FrontalCameraFromModel() * R_cam_from_model);  // F is its own inverse
}

double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double cosine = ((R_a.transpose() * R_b).trace() - 1.0) / 2.0;
  return std::acos(std::clamp(cosine, -1.0, 1.0));
}

}  // namespace gombf
