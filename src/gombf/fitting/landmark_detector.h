// 68-point landmark detection with dlib's shape predictor (Debian libdlib-data, trained on iBUG 300-W
// with dlib's own HOG face detector boxes), and the box conventions that connect it to the Haar detector.
//
// Box conventions, measured on 300 shared HELEN crops (faces with a single detection; the numbers and
// the command are in the fitting notes):
//   Haar box (haarcascade_frontalface_alt2, 1.1, 3, 40 px): a square of side 1.135 × the larger side of
//     the landmark bounding box, its centre 0.172 × that side above the landmark box centre.
//   dlib's own HOG detector box (what the predictor was trained on): side 0.943 × the landmark side,
//     centre 0.094 × above the landmark centre, i.e. 0.83 × the Haar side and 0.07 Haar sides lower.
//   The mapping used, DlibBoxFromHaarBox: the Haar box scaled by 0.90 about its centre and moved down
//     by 0.04 × its side — the best of a 6 × 6 grid of scales and shifts by dlib's mean landmark error
//     (0.0360 against 0.0379 for the raw Haar box; 0.0363 at the HOG geometry itself).
// A box made from landmarks (re-initialization from a previous shape) goes through the same Haar
// convention first, so it matches what the predictor sees after detection.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>

#include "gombf/core/landmarks.h"

namespace gombf {

std::filesystem::path DefaultShapePredictorPath();  // /usr/share/dlib/shape_predictor_68_face_landmarks.dat

// The Haar-to-dlib mapping (measured: see the comment at the top of this file).
inline constexpr double kDlibFromHaarScale = 0.90;
inline constexpr double kDlibFromHaarShiftY = 0.04;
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
  // How the predictor runs: on its cached arrays in place (the default; the same landmarks bit for bit,
  // loaded in milliseconds; dlib's object only when the file cannot be cached), or as dlib's own decoded
  // object always (the reference for timing against dlib; about a second to load Debian's file).
  enum class Implementation { kCachedArrays, kDlibObject };
  explicit LandmarkDetector(const std::filesystem::path& model = DefaultShapePredictorPath(),
                            Implementation implementation = Implementation::kCachedArrays);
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
