// First-frame initialization (paper IV.C.2): Viola–Jones face box → dlib's 68 landmarks → the Eq. 10
// fit, giving α, P = [δ; θ; t; D], the camera and the landmarks. Also the detector-only step for
// labelling unannotated images. The box comes from a FaceSearch (face_search.h): the upright Haar
// pass first, then rotated fallbacks; a re-detection given the last tracked face (FaceSearchHint)
// searches near it first and prefers the face that continues the track.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <optional>
#include <string>

#include "gombf/fitting/face_detector.h"
#include "gombf/fitting/face_search.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/fitting/landmark_fit.h"

namespace gombf {

struct DetectedFace {
  cv::Rect haar_box;    // the Viola–Jones box (for a rotated face: the axis-aligned box around it)
  cv::Rect2d dlib_box;  // the box given to the shape predictor (DlibBoxFromHaarBox; in the upright crop, centred here)
  Landmarks2D landmarks_px;  // dlib's 68 points, .pts pixel convention
  int faces_found = 0;       // detections of the pass that found the face
  FaceCandidate box;         // the face's box as found: centre, side, roll, which search pass
};

struct FaceInitialization {
  DetectedFace detection;
  LandmarkFit fit;  // α, motion, camera (PinholeCamera::Default for the image unless given)
};

// Holds a FaceDetector (not thread-safe): one initializer per thread. The LandmarkDetector and the
// fitter are shared and must outlive it.
class FaceInitializer {
 public:
  // The default FaceSearchOptions with these detector options (by default the search's own: CLAHE).
  FaceInitializer(const LandmarkFitter& fitter, const LandmarkDetector& landmark_detector,
                  FaceDetectorOptions detector_options = FaceSearchOptions{}.detector);
  FaceInitializer(const LandmarkFitter& fitter, const LandmarkDetector& landmark_detector,
                  FaceSearchOptions search_options);

  // The face (largest, or with `hint` the one continuing that track) and its dlib landmarks; nullopt
  // when no face is found.
  std::optional<DetectedFace> Detect(const cv::Mat& image, const FaceSearchHint* hint = nullptr);
  // Detect + fit. `camera` defaults to PinholeCamera::Default(image size); `identity` (a known
  // person) fixes α; `hint` (the last tracked face) is searched near first. nullopt when no face is found.
  std::optional<FaceInitialization> TryInitialize(const cv::Mat& image, const PinholeCamera* camera = nullptr,
                                                  const Eigen::VectorXd* identity = nullptr,
                                                  const FaceSearchHint* hint = nullptr);
  // Whether the face search's hint pass finds a face where `hint` expects one (FaceSearch::FaceNearHint).
  bool FaceNearHint(const cv::Mat& image, const FaceSearchHint& hint) { return search_.FaceNearHint(image, hint); }
  // Same, failing with "no face found in <name>" instead of nullopt.
  FaceInitialization Initialize(const cv::Mat& image, const std::string& name_for_errors,
                                const PinholeCamera* camera = nullptr, const Eigen::VectorXd* identity = nullptr);

 private:
  const LandmarkFitter* fitter_;
  const LandmarkDetector* landmark_detector_;
  FaceSearch search_;
};

}  // namespace gombf
