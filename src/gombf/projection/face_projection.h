// From (identity, motion vector, camera) to the 68 image landmarks: paper Eq. 2 plus D, with the jaw
// landmarks re-selected for the pose.
#pragma once

#include <Eigen/Core>

#include <array>

#include "gombf/core/landmarks.h"
#include "gombf/geometry/camera.h"
#include "gombf/geometry/motion_vector.h"
#include "gombf/model/landmark_basis.h"

namespace gombf {

// Which sub-basis point stands for each landmark; re-selected when the pose changes.
using LandmarkSelection = std::array<int, kNumLandmarks>;

// Reusable buffers for the per-frame path.
struct ProjectionWorkspace {
  Eigen::Matrix3Xd points_in_model;
  Eigen::Matrix3Xd points_in_cam;
};

// Projected model landmarks without D. If `selection` is non-null and `reselect_contour` is true the
// contour is re-selected for this pose and written back; if `reselect_contour` is false the given
// selection is used as is (nullptr means the frontal landmark vertices).
Landmarks2D ProjectModelLandmarks(const PersonalizedLandmarkBasis& basis, const MotionVector& motion,
                                  const PinholeCamera& camera, LandmarkSelection* selection = nullptr,
                                  bool reselect_contour = true, ProjectionWorkspace* workspace = nullptr);

// ProjectModelLandmarks + D: the tracker's 2D output.
Landmarks2D ProjectLandmarks(const PersonalizedLandmarkBasis& basis, const MotionVector& motion,
                             const PinholeCamera& camera, LandmarkSelection* selection = nullptr,
                             bool reselect_contour = true, ProjectionWorkspace* workspace = nullptr);

// The 3D landmarks (68 points, model frame, cm) for an expression, using a given selection.
Landmarks3D ModelLandmarks3D(const PersonalizedLandmarkBasis& basis, const Eigen::VectorXd& expression,
                             const LandmarkSelection& selection);

}  // namespace gombf
