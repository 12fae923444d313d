#include "gombf/fitting/detail/test_faces.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "gombf/core/error.h"

namespace gombf::detail {

namespace {
constexpr double kOrigin = 1.0;  // .pts: top-left pixel centre at (1, 1)
}

AnnotatedImage RotateAnnotated(const cv::Mat& image, const Landmarks2D& landmarks_px, double angle_deg) {
  GOMBF_CHECK(!image.empty(), "rotate annotated: empty image");
  const cv::Point2f centre(0.5f * (image.cols - 1), 0.5f * (image.rows - 1));
  const cv::Mat m = cv::getRotationMatrix2D(centre, angle_deg, 1.0);
  AnnotatedImage out;
  cv::warpAffine(image, out.image, m, image.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  for (int i = 0; i < kNumLandmarks; ++i) {
    const double x = landmarks_px(0, i) - kOrigin, y = landmarks_px(1, i) - kOrigin;
    out.landmarks_px(0, i) = m.at<double>(0, 0) * x + m.at<double>(0, 1) * y + m.at<double>(0, 2) + kOrigin;
    out.landmarks_px(1, i) = m.at<double>(1, 0) * x + m.at<double>(1, 1) * y + m.at<double>(1, 2) + kOrigin;
  }
  return out;
}

AnnotatedImage EmbedAnnotated(const cv::Mat& image, const Landmarks2D& landmarks_px, double eye_distance_px,
                              cv::Size canvas, cv::Point top_left) {
  GOMBF_CHECK(!image.empty() && canvas.width > 0 && canvas.height > 0, "embed annotated: empty image or canvas");
  const double eye = OuterEyeCornerDistance(landmarks_px);
  GOMBF_CHECK(eye > 0 && eye_distance_px > 0, "embed annotated: eye distance {} → {} px", eye, eye_distance_px);
  const double f = eye_distance_px / eye;
  cv::Mat small;
  const cv::Size size(std::max(1, static_cast<int>(std::lround(image.cols * f))),
                      std::max(1, static_cast<int>(std::lround(image.rows * f))));
  cv::resize(image, small, size, 0, 0, f < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  const double fx = static_cast<double>(size.width) / image.cols, fy = static_cast<double>(size.height) / image.rows;

  AnnotatedImage out;
  cv::Mat flipped;
  cv::flip(image, flipped, 0);
  cv::resize(flipped, out.image, canvas, 0, 0, cv::INTER_LINEAR);
  cv::GaussianBlur(out.image, out.image, cv::Size(0, 0), 0.02 * std::max(canvas.width, canvas.height));
  const cv::Rect target = cv::Rect(top_left, size) & cv::Rect(cv::Point(0, 0), canvas);
  GOMBF_CHECK(!target.empty(), "embed annotated: the face lies outside the canvas");
  small(cv::Rect(target.tl() - top_left, target.size())).copyTo(out.image(target));
  for (int i = 0; i < kNumLandmarks; ++i) {
    out.landmarks_px(0, i) = (landmarks_px(0, i) - kOrigin + 0.5) * fx - 0.5 + top_left.x + kOrigin;
    out.landmarks_px(1, i) = (landmarks_px(1, i) - kOrigin + 0.5) * fy - 0.5 + top_left.y + kOrigin;
  }
  return out;
}

}  // namespace gombf::detail
