// AFLW2000-3D / 300W-3D annotation files (MATLAB v5 .mat, the 3DDFA fitting results), read with matio.
//
// Variables (the 3DDFA conventions, kept as stored):
//   pt3d_68     3×68   landmark x, y (image pixels, as the 2D points; origin as in the source data) and z
//   pt2d        2×N    the original 2D annotation (AFLW: 21 points, -1 where not visible; 300W-3D: 68)
//   Pose_Para   1×7    pitch, yaw, roll (radians), tx, ty, tz, scale of the 3DDFA weak perspective
//   Shape_Para  199×1  BFM identity coefficients
//   Exp_Para    29×1   FaceWarehouse expression coefficients
// Single or double storage is accepted; values are returned as double.
#pragma once

#include <Eigen/Core>

#include <filesystem>

#include "gombf/core/landmarks.h"

namespace gombf {

inline constexpr int kAflwShapeParameters = 199;
inline constexpr int kAflwExpressionParameters = 29;

struct AflwAnnotation {
  std::filesystem::path file;
  std::filesystem::path image;  // the .jpg (or .png) beside the .mat with the same stem; empty if none
  Landmarks3D pt3d_68;
  Eigen::Matrix2Xd pt2d;
  Eigen::Matrix<double, 1, 7> pose_para;
  Eigen::VectorXd shape_para;  // 199
  Eigen::VectorXd exp_para;    // 29

  double pitch() const { return pose_para(0); }
  double yaw() const { return pose_para(1); }
  double roll() const { return pose_para(2); }
  // The first two rows of pt3d_68: the 68 landmarks in image pixels.
  Landmarks2D Landmarks2DPx() const { return pt3d_68.topRows<2>(); }
};

// Fails naming the file and the variable when one is missing, not numeric, mis-shaped or not finite.
AflwAnnotation ReadAflwMat(const std::filesystem::path& path);

}  // namespace gombf
