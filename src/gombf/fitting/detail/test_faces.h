// Annotated faces turned in-plane or re-framed small, for the face-search tests and `gombf bench detect`.
#pragma once

#include <opencv2/core.hpp>

#include "gombf/core/landmarks.h"

namespace gombf::detail {

struct AnnotatedImage {
  cv::Mat image;
  Landmarks2D landmarks_px;  // .pts convention (top-left pixel centre (1, 1))
};

// The image turned by `angle_deg` counter-clockwise on the screen (cv::getRotationMatrix2D's sense)
// about its centre ((w − 1) / 2, (h − 1) / 2), same size, borders replicated; the landmarks turned
// with it (on 0-based pixel centres, then back to the .pts origin). The face's roll (eye-line angle,
// y down) changes by −angle.
AnnotatedImage RotateAnnotated(const cv::Mat& image, const Landmarks2D& landmarks_px, double angle_deg);

// The face scaled so its outer-eye distance is `eye_distance_px` and pasted with its top-left corner at
// `top_left` into a `canvas` image whose background is the same photo upside down, enlarged and blurred
// (which holds no upright face). The pasted crop is clipped to the canvas.
AnnotatedImage EmbedAnnotated(const cv::Mat& image, const Landmarks2D& landmarks_px, double eye_distance_px,
                              cv::Size canvas, cv::Point top_left);

}  // namespace gombf::detail
