// Contour (jaw-line) landmark re-selection as the pose changes (paper IV.C.2, after Zhu et al. [34]):
// for each jaw landmark, the candidate on its contour line that lies outermost in the image, across
// the face's own horizontal axis, is the silhouette point that annotators mark.
#pragma once

#include <Eigen/Core>

#include <array>

#include "gombf/core/landmarks.h"
#include "gombf/geometry/camera.h"
#include "gombf/model/landmark_basis.h"

namespace gombf {

// Given the sub-basis points already in the camera frame (3×S, cm), returns for each of the 68
// landmarks the sub-basis point to use: jaw landmarks re-selected, the others fixed.
std::array<int, kNumLandmarks> SelectLandmarkPoints(const LandmarkBasis& basis, const Eigen::Matrix3Xd& points_in_cam,
                                                    const Eigen::Matrix3d& R_cam_from_model,
                                                    const PinholeCamera& camera);

// The same choice from the points' image positions and depths already computed (point i at
// (x_px[i], y_px[i]), depth z_cm[i]; z ≤ 0 is behind the camera and never chosen): the per-frame path
// projects every sub-basis point once in single precision and selects from those.
std::array<int, kNumLandmarks> SelectLandmarkPointsInImage(const LandmarkBasis& basis, const float* x_px,
                                                           const float* y_px, const float* z_cm,
                                                           const Eigen::Matrix3d& R_cam_from_model);

}  // namespace gombf
