// Head rotation as Euler angles, with one convention used everywhere.
//
// Model frame (the ICT face model's): x toward the subject's left (the viewer's right in a frontal
// view), y up, z out of the face toward the viewer; centimetres.
// Camera frame (OpenCV's): x right, y down, z forward along the optical axis; centimetres.
//
// EulerAngles are radians. R_cam_from_model = F · Rz(roll) · Rx(pitch) · Ry(yaw), with
// F = diag(1, −1, −1) turning a face that looks along +z(model) into one that looks at the camera.
// So θ = 0 is a frontal, upright face; positive yaw turns the nose toward the image's right,
// positive pitch tilts the nose down, positive roll turns the face counter-clockwise in the image.
#pragma once

#include <Eigen/Core>

namespace gombf {

struct EulerAngles {
  double yaw = 0.0;
  double pitch = 0.0;
  double roll = 0.0;

  Eigen::Vector3d AsVector() const { return {yaw, pitch, roll}; }
  static EulerAngles FromVector(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }
  bool operator==(const EulerAngles&) const = default;  // exact, per angle
};

// Rz(roll) · Rx(pitch) · Ry(yaw): the rotation in the model's own axes.
Eigen::Matrix3d RotationFromEuler(const EulerAngles& angles);
// Inverse of RotationFromEuler for pitch in (−90°, 90°).
EulerAngles EulerFromRotation(const Eigen::Matrix3d& rotation);

// F · RotationFromEuler(angles): the model-to-camera rotation of a head pose.
Eigen::Matrix3d CameraFromModelRotation(const EulerAngles& angles);
EulerAngles EulerFromCameraFromModelRotation(const Eigen::Matrix3d& R_cam_from_model);

// F = diag(1, −1, −1).
Eigen::Matrix3d FrontalCameraFromModel();

inline constexpr double kRadiansPerDegree = 0.017453292519943295;
inline double Degrees(double radians) { return radians / kRadiansPerDegree; }
inline double Radians(double degrees) { return degrees * kRadiansPerDegree; }

// Angle of the rotation R_a⁻¹·R_b, in radians: the geodesic distance between two rotations.
double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

}  // namespace gombf
