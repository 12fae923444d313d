#include "gombf/geometry/undistortion.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <vector>

#include "error_message.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;

CameraSpec BarrelLens() {
  CameraSpec spec;
  spec.source = "lens.yml";
  spec.focal_length_px = 300.0;
  spec.principal_point_px = Eigen::Vector2d(162, 118);
  spec.distortion_coefficients = {-0.30, 0.09, 0.001, -0.002, 0.0};
  return spec;
}

// The intensity-weighted centre of a window around `around`.
cv::Point2d Centroid(const cv::Mat& grey, cv::Point2d around, int radius) {
  double sum = 0, x = 0, y = 0;
  for (int v = static_cast<int>(around.y) - radius; v <= static_cast<int>(around.y) + radius; ++v)
    for (int u = static_cast<int>(around.x) - radius; u <= static_cast<int>(around.x) + radius; ++u) {
      const double w = grey.at<float>(v, u);
      sum += w;
      x += w * u;
      y += w * v;
    }
  return {x / sum, y / sum};
}

TEST(FrameUndistorter, MovesWhatTheLensBentBackToThePinholeProjection) {
  const int width = 320, height = 240;
  const CameraSpec spec = BarrelLens();
  const PinholeCamera pinhole = spec.ForImage(width, height);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << pinhole.focal_length_px, 0, pinhole.cx, 0, pinhole.focal_length_px,
                     pinhole.cy, 0, 0, 1);
  // A grid of rays out to the image corners, where barrel distortion moves points by several pixels.
  std::vector<cv::Point3d> rays;
  for (int j = -2; j <= 2; ++j)
    for (int i = -2; i <= 2; ++i) rays.emplace_back(0.22 * i, 0.16 * j, 1.0);
  std::vector<cv::Point2d> distorted, straight;
  cv::projectPoints(rays, cv::Vec3d(), cv::Vec3d(), K, spec.distortion_coefficients, distorted);
  cv::projectPoints(rays, cv::Vec3d(), cv::Vec3d(), K, std::vector<double>(), straight);
  double largest_shift = 0;
  for (size_t i = 0; i < rays.size(); ++i)
    largest_shift = std::max(largest_shift, cv::norm(distorted[i] - straight[i]));
  ASSERT_GT(largest_shift, 5.0);  // the lens matters here

  // A frame with a small Gaussian spot wherever the lens imaged each ray.
  cv::Mat frame(height, width, CV_32F, cv::Scalar(0));
  for (const cv::Point2d& p : distorted)
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u) {
        const double d2 = (u - p.x) * (u - p.x) + (v - p.y) * (v - p.y);
        if (d2 < 36) frame.at<float>(v, u) += static_cast<float>(200 * std::exp(-d2 / 3.0));
      }
  cv::Mat frame_bgr;
  cv::cvtColor(frame, frame_bgr, cv::COLOR_GRAY2BGR);
  frame_bgr.convertTo(frame_bgr, CV_8UC3);

  const FrameUndistorter undistorter(spec, width, height);
  EXPECT_DOUBLE_EQ(undistorter.camera().focal_length_px, pinhole.focal_length_px);
  cv::Mat undistorted;
  undistorter.Apply(frame_bgr, undistorted);
  ASSERT_EQ(undistorted.size(), frame_bgr.size());
  cv::Mat grey;
  cv::cvtColor(undistorted, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  for (size_t i = 0; i < rays.size(); ++i) {
    SCOPED_TRACE(i);
    const cv::Point2d found = Centroid(grey, straight[i], 4);
    EXPECT_LT(cv::norm(found - straight[i]), 0.35) << "pinhole " << straight[i] << ", lens " << distorted[i];
  }
}

TEST(FrameUndistorter, RejectsASpecWithoutDistortionAndFramesOfAnotherSize) {
  CameraSpec straight = BarrelLens();
  straight.distortion_coefficients.clear();
  EXPECT_NE(ErrorMessageOf([&] { FrameUndistorter(straight, 320, 240); }).find("lens.yml"), std::string::npos);
  const FrameUndistorter undistorter(BarrelLens(), 320, 240);
  cv::Mat out;
  EXPECT_NE(ErrorMessageOf([&] { undistorter.Apply(cv::Mat(120, 160, CV_8UC3, cv::Scalar(0)), out); }).find("160x120"),
            std::string::npos);
}

}  // namespace
}  // namespace gombf
