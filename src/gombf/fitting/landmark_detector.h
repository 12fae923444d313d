// 68-point landmark detection with dlib's shape predictor (Debian libdlib-data, trained on iBUG 300-W
// with dlib's own HOG face detector boxes), and the box conventions that connect it to the Haar detector.
//
// Box conventions, measured on the shared HELEN crops (see the fitting notes for the numbers):
//   Haar box (haarcascade_frontalface_alt2, 1.1, 3, 40 px): a square of side ≈ 1.14 × the larger side of
//     the landmark bounding box, its centre ≈ 0.17 × that side above the landmark box centre.
//   dlib box (what the predictor was trained on): the Haar box scaled by kDlibFromHaarScale about its
//     centre and shifted down by kDlibFromHaarShiftY × its side.
// A box made from landmarks (re-initialisation from a previous shape) goes through the same Haar
// convention first, so it matches what the predictor saw in training.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>

#include "gombf/core/landmarks.h"

namespace gombf {

std::filesystem::path DefaultShapePredictorPath();  // /usr/share/dlib/shape_predictor_68_face_landmarks.dat

// The Haar-to-dlib mapping (measured: see landmark_detector.h's header comment).
inline constexpr double kDlibFromHaarScale = 1.0;
inline constexpr double kDlibFromHaarShiftY = 0.0;
// The Haar convention relative to the landmark bounding box.
inline constexpr double kHaarFromLandmarkBoxScale = 1.14;
inline constexpr double kHaarAboveLandmarkBoxCentre = 0.17;

cv::Rect2d DlibBoxFromHaarBox(const cv::Rect2d& haar_box);
// The box the Haar detector would return for a face with these landmarks.
cv::Rect2d HaarBoxFromLandmarks(const Landmarks2D& landmarks_px);
cv::Rect2d DlibBoxFromLandmarks(const Landmarks2D& landmarks_px);

// The shape predictor. Prediction is const and thread-safe: one instance serves all threads.
class LandmarkDetector {
 public:
  explicit LandmarkDetector(const std::filesystem::path& model = DefaultShapePredictorPath());
  ~LandmarkDetector();
  LandmarkDetector(LandmarkDetector&&) noexcept;
  LandmarkDetector& operator=(LandmarkDetector&&) noexcept;

  // The 68 landmarks for the face in `dlib_box`, in the iBUG .pts pixel convention (top-left pixel
  // centre at (1, 1), like every annotation gombf reads; dlib's own output is 0-based). `image` is
  // 8-bit BGR or grey and is read in place (no copy).
  Landmarks2D Detect(const cv::Mat& image, const cv::Rect2d& dlib_box) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// dlib's 0-based pixel centres to the .pts convention and back.
inline constexpr double kPtsPixelOrigin = 1.0;

}  // namespace gombf
