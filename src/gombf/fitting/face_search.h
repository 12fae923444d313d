// Face search for (re-)initialization: finds faces the upright Viola–Jones pass misses (rolled in-plane,
// small), and among several faces the one that continues a track. dlib's 68 points are predicted in a
// crop where the face is upright and rotated back.
//
// Search order (each pass runs only when the ones before it found nothing; fitting notes, "Face search"):
//   (a) hint:     with a FaceSearchHint (the last tracked face), a square region of interest around the
//                 face's expected position, rotated by the face's last roll so it is upright and scaled
//                 so the face is `hint_face_px` wide (cv::warpAffine of the region only), searched for
//                 boxes within a factor `hint_size_range` of the expected size.
//   (b) upright:  the full frame, upright (the FaceDetector as configured): the paper's detector; by
//                 option (`coarse_scale` < 1) first on the frame down-scaled (large faces, cheaply), then,
//                 after the HOG pass of (c), at full resolution for faces too small for both.
//   (c) extras:   optionally dlib's HOG frontal detector (after the coarse pass, or after the single
//                 full-resolution pass without one) and/or the profile cascade (and its mirror).
//   (d) rotated:  the full frame rotated by each of `fallback_angles_deg` (nearest the hint's roll first),
//                 down-scaled so faces of `fallback_min_face_px` meet the cascade's minimum size; the
//                 first angle that finds a face ends the search.
//   (v) verify:   every Haar box of passes (a), (b) and (d) is confirmed by dlib's HOG detector in the box's
//                 own upright crop (`verify`); unconfirmed boxes are dropped before a pass counts as a find.
// Every box found in a rotated or scaled frame is mapped back to the original frame as a rotated
// square (centre, side, roll). A face whose dlib landmarks are still rolled beyond `refine_roll_deg`
// is predicted once more in a crop rotated by that roll.
// Selection: with a hint, the face nearest the hint's expected box centre among those within
// `continue_size_ratio` of its size; otherwise (or when none is) the largest.
//
// Conventions: box centres are in 0-based pixel-centre coordinates (what cv::warpAffine maps);
// landmarks are in the .pts convention (top-left pixel centre (1, 1)), like LandmarkDetector's output.
// Roll is the angle of the outer-eye line (point 37 → 46) in the image, x right, y down: positive
// when the face's right-hand (image) eye is lower, i.e. the face is turned clockwise on the screen.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/fitting/face_detector.h"
#include "gombf/fitting/landmark_detector.h"

namespace gombf {

// What the last tracked frame says about where the face is.
struct FaceSearchHint {
  Eigen::Vector2d centre_px =
      Eigen::Vector2d::Zero();  // landmark box centre in the face's upright frame, .pts convention
  double landmark_side_px = 0;  // larger side of the landmark box, measured in the face's upright frame
  double eye_distance_px = 0;   // outer-eye-corner distance (points 37–46)
  double roll_rad = 0;          // angle of the eye line (see the top of this file)

  // From a face's 68 landmarks (.pts convention).
  static FaceSearchHint FromLandmarks(const Landmarks2D& landmarks_px);
  void Validate() const;  // fails naming the bad field
};

struct FaceSearchOptions {
  // The frontal cascade, used by every Haar pass, on CLAHE-equalised frames: on the afw tracking benchmark
  // failures 14.3 → 11.8% (gentle), 13.6 → 13.0% (fast) and frames tracked off the face 75 → 0 against
  // whole-frame equalisation (docs/fitting.md).
  FaceDetectorOptions detector = [] {
    FaceDetectorOptions options;
    options.contrast = HaarContrast::kClahe;
    return options;
  }();
  // (a) the hint's region of interest
  double hint_roi_scale = 2.4;   // ROI side / the expected Haar box side
  double hint_face_px = 64;      // the expected Haar box side after scaling the ROI
  double hint_size_range = 1.6;  // boxes from 1/range to range times the expected side
  // (b) the upright full frame: first down-scaled by this (faces from min_size_px / coarse_scale original
  // pixels up: 100 px, a webcam face's size, for 0.4), then, when that finds no confirmed face, at full
  // resolution for the smaller faces only (1: one full-resolution pass, the paper's). 0.5 measured 2.3×
  // faster than 1 (29 vs 66 ms per 640×480 frame) with the same found/correct shares on stills, and on
  // the tracking benchmark with fewer failures once its boxes need coarse_verify_threshold; 0.4 (session
  // 12, one core) 0.75× the time of 0.5 for an upright webcam face with as many found and correct on
  // stills and frames, and as few failures on both tracking benchmarks (docs/fitting.md).
  double coarse_scale = 0.4;
  // (c) extra detectors in the upright full-frame pass, after the frontal cascade found nothing. HOG runs
  // right after the coarse pass, before the full-resolution one for small faces: its rolled filters find
  // a webcam face rolled by 30° there (session 12: such a frame's search 151 → 57 ms median on one core,
  // found and correct shares unchanged on stills, frames and both tracking benchmarks).
  bool hog = true;  // dlib's HOG frontal_face_detector (frontal, half-profile, rolled)
  // Smallest HOG box found: the frame is scaled by 80 / this for the HOG pass (HOG's window is 80 px), enlarged
  // below 80 and down-scaled above. 110 makes a rolled webcam face's first search 34 → 25 ms on one core, but
  // on the afw tracking benchmark 100 and 125 each started a track off the face (a false HOG box on a hard
  // face the full-resolution pass boxes better; docs/fitting.md session 16), so 80 stays the default.
  double hog_min_face_px = 80;
  double hog_threshold = 0;  // HOG detection score above which the whole-frame pass keeps a face (dlib's own: 0)
  bool profile = false;      // haarcascade_profileface.xml on the frame and its mirror
  std::filesystem::path profile_cascade = "haarcascade_profileface.xml";
  // (d) rotated full-frame fallbacks (empty: none)
  std::vector<double> fallback_angles_deg = {20, -20, 40, -40};
  double fallback_min_face_px = 80;  // smallest face side (original pixels) the rotated passes find
  // (v) verification: every Haar box (every pass) is kept only when dlib's HOG detector, run in the box's
  // own upright crop scaled so the face is `verify_face_px` wide, finds a face of about the same place and
  // size there. Haar boxes on a cheek, a chin or a textured background pass the cascade but not HOG's five
  // frontal and half-profile filters; a pass whose boxes all fail counts as finding nothing.
  bool verify = true;
  double verify_face_px = 100;     // the HOG box side in the verification crop (HOG's window is 80 px)
  double verify_threshold = -0.3;  // HOG detection score above which a box is confirmed (dlib's own: 0)
  // "About the same place and size": HOG's box centre within this fraction of verify_face_px of where the
  // Haar box puts it, and its side within this factor of verify_face_px.
  double verify_centre_fraction = 0.35;
  double verify_size_ratio = 1.5;
  // The coarse pass's boxes need a HOG score above this instead (when higher than verify_threshold): at a
  // fraction of the resolution Haar fires on larger face-like regions (a face with its hat and hair) that
  // HOG scores just below its own threshold, and the full-resolution pass after it finds the real face.
  double coarse_verify_threshold = 0;
  // landmarks and selection
  double refine_roll_deg = 10;       // landmarks rolled beyond this are re-predicted upright (0: never)
  double continue_size_ratio = 1.6;  // a face continues the track when its size is within this factor

  void Validate() const;  // fails naming the bad option
  // The paper's detector alone: the upright full-frame Haar pass, no fallbacks, no refinement, no verification.
  static FaceSearchOptions UprightOnly(FaceDetectorOptions detector = {});
};

enum class FaceSearchPass { kHint, kUpright, kHog, kProfile, kRotated };
const char* FaceSearchPassName(FaceSearchPass pass);

// A face box in the original frame: a square of `side` (the Haar convention, landmark_detector.h)
// turned by `roll_rad` about `centre` (0-based pixel centres).
struct FaceCandidate {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double side = 0;
  double roll_rad = 0;
  FaceSearchPass pass = FaceSearchPass::kUpright;
  // The axis-aligned box around the turned square (integer pixels, clipped to nothing).
  cv::Rect BoundingBox() const;
};

struct FoundFace {
  FaceCandidate box;    // the chosen face
  cv::Rect2d dlib_box;  // the predictor's box in the upright crop, mapped to the frame (axis-aligned, centre exact)
  Landmarks2D landmarks_px;      // dlib's 68 points in the original frame, .pts convention
  int faces_found = 0;           // candidates the successful pass returned
  double landmark_roll_rad = 0;  // roll of the crop the final landmarks were predicted in
};

// A similarity frame: search pixel q = scale · R(−roll) · (p − centre) + origin, p in the original
// frame (0-based pixel centres), R(a) the rotation by a in x-right, y-down axes.
struct SearchFrame {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double roll_rad = 0;
  double scale = 1;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  cv::Size size;

  // A square search image of ceil(side_px) pixels whose centre shows `centre` (original frame), turned
  // upright by `roll_rad` and scaled by `scale`: the hint ROI, the verification crop, dlib's crop.
  static SearchFrame Square(const Eigen::Vector2d& centre, double roll_rad, double scale, double side_px);
  // The whole image turned by `roll_rad` about its centre and scaled, in the smallest upright frame that
  // holds it: the coarse and the rotated full-frame passes.
  static SearchFrame WholeImage(cv::Size image, double roll_rad, double scale);

  Eigen::Vector2d ToSearch(const Eigen::Vector2d& p) const;
  Eigen::Vector2d ToOriginal(const Eigen::Vector2d& q) const;
  // A box found in the search image, as a candidate in the original frame.
  FaceCandidate CandidateFromBox(const cv::Rect& box, FaceSearchPass pass) const;
  // The search image: the region of `image` this frame covers, down-scaled with area averaging when
  // scale < 0.8, rotated and placed with cv::warpAffine (borders replicated).
  cv::Mat Warp(const cv::Mat& image) const;
};

// Not thread-safe (the cascades keep scratch state): one FaceSearch per thread. The LandmarkDetector
// is shared and must outlive it.
class FaceSearch {
 public:
  FaceSearch(const LandmarkDetector& landmark_detector, FaceSearchOptions options = {});
  ~FaceSearch();
  FaceSearch(FaceSearch&&) noexcept;
  FaceSearch& operator=(FaceSearch&&) noexcept;
  const FaceSearchOptions& options() const { return options_; }

  // HOG's best score for a face at `candidate` (its upright crop; −∞: none of about its place and size).
  double VerificationScore(const cv::Mat& grey, const FaceCandidate& candidate);
  // Whether the hint's pass alone finds a face where the hint expects it (its region turned upright, faces
  // of the expected size): the tracker's check that a track still holds a face (≈ a fifth of a full-frame
  // search).
  bool FaceNearHint(const cv::Mat& image, const FaceSearchHint& hint);
  // Candidates of the first pass that finds any (empty: none); each names its pass.
  std::vector<FaceCandidate> Candidates(const cv::Mat& image, const FaceSearchHint* hint = nullptr);
  // The face that continues the hint's track (nearest the expected centre among those within
  // `continue_size_ratio` of the expected size), else the largest; candidates must not be empty.
  static const FaceCandidate& Choose(const std::vector<FaceCandidate>& candidates, const FaceSearchHint* hint,
                                     double continue_size_ratio);
  // dlib's landmarks for a candidate, predicted in its upright crop.
  FoundFace Landmarks(const cv::Mat& image, const FaceCandidate& candidate) const;
  // Candidates → Choose → Landmarks; nullopt when no pass finds a face. `image` is 8-bit BGR or grey.
  std::optional<FoundFace> Find(const cv::Mat& image, const FaceSearchHint* hint = nullptr);

 private:
  std::vector<FaceCandidate> HintCandidates(const cv::Mat& grey, const FaceSearchHint& hint);
  // The candidates HOG confirms (all of them when verification is off), with a score above
  // `min_score` (−∞: above verify_threshold, which the HOG detections already are).
  std::vector<FaceCandidate> Verified(const cv::Mat& grey, std::vector<FaceCandidate> candidates,
                                      double min_score = -std::numeric_limits<double>::infinity());
  struct Impl;
  FaceSearchOptions options_;
  const LandmarkDetector* landmark_detector_;
  std::unique_ptr<Impl> impl_;
};

// The Haar box a hint expects (centre and side, Haar convention, 0-based pixel centres, turned by its roll).
FaceCandidate ExpectedBoxFromHint(const FaceSearchHint& hint);

}  // namespace gombf
