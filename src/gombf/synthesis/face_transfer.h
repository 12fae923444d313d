// SynData3-style synthesis (after Guo et al.'s CoarseData): take a labelled real photo (α, δ, θ, t and
// camera fitted to it), sample the photo's colours onto the fitted mesh where it is visible, fill the
// hidden vertices (mirror through the face's symmetry plane, else the nearest visible vertex along the
// mesh), re-render the face area with a new expression and pose, and composite it into the photo whose
// background is warped to follow the face (piecewise-affine warp driven by the old → new projected
// landmarks and forehead points, with the image border fixed). The labels of the result are exact.
//
// The sampled colours contain the photo's lighting, so the face is re-rendered unlit: a small pose
// change keeps that lighting plausible, which is why the changes are kept small.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <vector>

#include "gombf/geometry/camera.h"
#include "gombf/geometry/rotation.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/render/face_renderer.h"

namespace gombf {

struct FaceState {
  Eigen::VectorXf identity;
  Eigen::VectorXf expression;
  EulerAngles rotation;
  Eigen::Vector3d translation_cm = Eigen::Vector3d::Zero();
};

// The render request for a face state (shape and pose; albedo and triangle mask left to the caller).
inline FaceRenderRequest RenderRequestFor(const FaceState& state) {
  FaceRenderRequest request;
  request.identity = state.identity;
  request.expression = state.expression;
  request.R_cam_from_model = CameraFromModelRotation(state.rotation);
  request.translation_cm = state.translation_cm;
  return request;
}

// Warps `image` so that the points `from` (pixels) move to `to`, affinely inside each triangle of a
// Delaunay triangulation of `to` plus fixed image-border points. Outside every triangle: identity.
cv::Mat PiecewiseAffineWarp(const cv::Mat& image, const std::vector<cv::Point2f>& from,
                            const std::vector<cv::Point2f>& to);

class FaceTransfer {
 public:
  FaceTransfer(const FaceModel& model, const LandmarkBasis& basis);

  // Per-vertex linear-RGB colours from `photo` for the face posed as `state`; visible[v] says which came
  // from the photo directly. Uses (and overwrites) `renderer`'s buffers.
  Eigen::Matrix3Xf SampleColours(FaceRenderer& renderer, const cv::Mat& photo, const FaceState& state,
                                 const PinholeCamera& camera, std::vector<uint8_t>* visible = nullptr) const;

  // The photo with the face moved from `source` to `target`.
  cv::Mat Transfer(FaceRenderer& renderer, const cv::Mat& photo, const FaceState& source, const FaceState& target,
                   const PinholeCamera& camera) const;

  const std::vector<uint8_t>& face_area_triangles() const { return area_triangles_; }
  // Mirror partner of each vertex in the face area (−1 where none).
  const std::vector<int>& mirror() const { return mirror_; }

 private:
  std::vector<cv::Point2f> DriverPoints(FaceRenderer& renderer, const FaceState& state,
                                        const PinholeCamera& camera) const;

  const FaceModel& model_;
  const LandmarkBasis& basis_;
  std::vector<uint8_t> area_vertices_;
  std::vector<uint8_t> area_triangles_;
  std::vector<int> mirror_;
  std::vector<std::vector<int>> neighbours_;
  std::vector<int> forehead_vertices_;
};

}  // namespace gombf
