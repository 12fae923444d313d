#include "gombf/geometry/undistortion.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "gombf/core/error.h"

namespace gombf {

FrameUndistorter::FrameUndistorter(const CameraSpec& spec, int width, int height)
    : camera_(spec.ForImage(width, height)) {
  GOMBF_CHECK(spec.has_distortion(), "camera ({}): no lens distortion coefficients to remove", spec.source);
  cv::Mat K = (cv::Mat_<double>(3, 3) << camera_.focal_length_px, 0, camera_.cx, 0, camera_.focal_length_px, camera_.cy,
               0, 0, 1);
  const cv::Mat coefficients(spec.distortion_coefficients, true);
  cv::initUndistortRectifyMap(K, coefficients, cv::Mat(), K, cv::Size(width, height), CV_16SC2, map_xy_,
                              map_interpolation_);
}

void FrameUndistorter::Apply(const cv::Mat& distorted, cv::Mat& undistorted) const {
  GOMBF_CHECK(distorted.cols == camera_.width && distorted.rows == camera_.height,
              "undistortion: a {}x{} frame, the maps were made for {}x{}", distorted.cols, distorted.rows,
              camera_.width, camera_.height);
  cv::remap(distorted, undistorted, map_xy_, map_interpolation_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

}  // namespace gombf
