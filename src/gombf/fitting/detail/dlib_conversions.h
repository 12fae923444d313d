// The one place gombf's pixel conventions meet dlib's (used by landmark_detector.cc and
// shape_predictor_training.cc, so training and prediction cannot drift apart):
//   * boxes: a cv::Rect2d in image pixels → dlib::rectangle with inclusive integer corners
//     (left = round(x), right = round(x + width) − 1);
//   * points: gombf's landmarks follow the .pts convention (top-left pixel centre (1, 1),
//     kPtsPixelOrigin), dlib's parts are 0-based integer pixel centres.
#pragma once

#include <dlib/geometry/rectangle.h>
#include <dlib/geometry/vector.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cmath>

#include "gombf/fitting/landmark_detector.h"

namespace gombf::detail {

inline dlib::rectangle DlibRectangle(const cv::Rect2d& box) {
  return dlib::rectangle(std::lround(box.x), std::lround(box.y), std::lround(box.x + box.width) - 1,
                         std::lround(box.y + box.height) - 1);
}

// A .pts point as dlib's part (0-based, rounded to the nearest pixel) and a part back in .pts terms.
inline dlib::point DlibPartFromPts(const Eigen::Vector2d& pts_point) {
  return dlib::point(std::lround(pts_point.x() - kPtsPixelOrigin), std::lround(pts_point.y() - kPtsPixelOrigin));
}
inline Eigen::Vector2d PtsFromDlibPart(const dlib::point& part) {
  return Eigen::Vector2d(part.x() + kPtsPixelOrigin, part.y() + kPtsPixelOrigin);
}

}  // namespace gombf::detail
