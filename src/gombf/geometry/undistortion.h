// Lens distortion removed from frames, so that the pinhole camera describes them: each output pixel is
// sampled (bilinearly) from where the calibrated lens imaged that ray. The output keeps the frame's size
// and camera matrix (CameraSpec::ForImage), so landmarks, poses and meshes found on it use that camera.
#pragma once

#include <opencv2/core.hpp>

#include "gombf/geometry/camera.h"

namespace gombf {

class FrameUndistorter {
 public:
  // Fails naming the spec's source when it has no distortion coefficients, or when ForImage does.
  FrameUndistorter(const CameraSpec& spec, int width, int height);

  // `distorted` must have the size given at construction; `undistorted` may not alias it.
  void Apply(const cv::Mat& distorted, cv::Mat& undistorted) const;
  const PinholeCamera& camera() const { return camera_; }

 private:
  PinholeCamera camera_;
  cv::Mat map_xy_, map_interpolation_;  // cv::initUndistortRectifyMap, fixed point
};

}  // namespace gombf
