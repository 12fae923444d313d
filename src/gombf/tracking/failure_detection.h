// Failure detection for the tracker (the paper has none): a per-frame confidence in [0, 1] from three
// independent pieces of evidence, so a lost face is reported as lost instead of as a wild guess.
//
//  (a) Spread of the L results. Every start converges to the same face when the face is there; on
//      background or a half-visible face the starts scatter. spread = RMS over the 68 points of the
//      per-point standard deviation across starts, divided by the mean shape's outer-eye distance.
//  (b) Appearance. The grey image is warped (similarity, from the tracked 68 landmarks) into a small
//      canonical patch, masked to the inner face, normalised to zero mean and unit variance, and
//      correlated with a mean patch learned from the first well-tracked frames of this video (this
//      face, this light). A tracker that slides off onto the background or a hand keeps a tidy spread
//      but loses the correlation.
//  (c) Sanity: non-finite values, the face behind the camera, the landmarks mostly outside the image,
//      an eye distance too small to track or larger than the image, a head turned beyond ±90°.
//
// confidence = 0 if (c) fails, else min(score_a, score_b), each score a linear ramp between a "bad"
// and a "good" value (options below, calibrated on the shared clips; see docs/tracking.md).
#pragma once

#include <opencv2/core.hpp>

#include <span>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/geometry/motion_vector.h"

namespace gombf {

struct FailureDetectionOptions {
  double spread_good = 0.02;  // spread (eye distances) at or below which score_a = 1
  double spread_bad = 0.15;   // at or above which score_a = 0
  // NCC at or above which score_b = 1, and at or below which it is 0. A steeper 0.65–0.85 ramp was measured
  // in session 9 (docs/tracking.md, "Tuning the appearance ramp"): its gain came from one afw video, and it
  // dropped a correct track on the demo's rendered video (NCC 0.68), so these stay.
  double appearance_good = 0.70;
  double appearance_bad = 0.30;
  int appearance_learning_frames = 12;         // frames averaged into the mean patch
  double appearance_learning_min_score = 0.5;  // only frames whose spread score is at least this teach it
  int patch_size = 40;                         // canonical patch side, pixels
  double min_eye_distance_px = 8.0;
  double max_eye_distance_fraction = 0.9;  // of the image's larger side
  double min_inside_fraction = 0.7;        // of the 68 landmarks inside the image
  double max_abs_yaw_deg = 90.0;
  double max_abs_pitch_deg = 75.0;
  void Validate() const;  // fails naming the bad option
};

// Every piece of evidence, kept for the CSV's diagnostics and the tests.
struct ConfidenceParts {
  double spread = 0;  // (a), eye distances; 0 with a single start
  double spread_score = 1;
  double appearance_ncc = 1;  // (b), 1 while no mean patch exists yet
  double appearance_score = 1;
  bool appearance_known = false;  // false until the mean patch has at least one frame
  bool sane = true;               // (c)
  std::string insane_reason;      // why (c) failed, for logs
  double confidence = 0;
};

// (a) for the L results' landmarks (pixels).
double StartSpread(std::span<const Landmarks2D> results);

// (c): empty string when sane, otherwise the reason.
std::string SanityProblem(const MotionVector& motion, const Landmarks2D& landmarks_px, int image_width,
                          int image_height, const FailureDetectionOptions& options);

// (b): the mean canonical patch of one video.
class AppearanceModel {
 public:
  explicit AppearanceModel(const FailureDetectionOptions& options = {});

  // Normalised canonical patch (CV_32F, patch_size², zero outside the mask) of a grey image at the
  // landmarks. The canonical layout is fixed by the first call (the first face seen), scaled into the
  // patch; later calls warp their landmarks onto it with a least-squares similarity.
  cv::Mat CanonicalPatch(const cv::Mat& grey, const Landmarks2D& landmarks_px);
  // Normalised cross-correlation in [−1, 1] of a patch with the mean patch; 1 if none has been learnt.
  double Correlation(const cv::Mat& patch) const;
  // Adds a patch to the mean until appearance_learning_frames have been added.
  void Learn(const cv::Mat& patch);
  bool learning() const { return learned_ < options_.appearance_learning_frames; }
  // Forgets the layout and the mean (after a false start: the face it learnt may not have been one).
  void Reset();
  bool has_mean() const { return learned_ > 0; }
  int frames_learned() const { return learned_; }

 private:
  FailureDetectionOptions options_;
  bool has_layout_ = false;
  Landmarks2D canonical_layout_;  // reference landmarks in patch pixels
  cv::Mat mask_;                  // CV_8U, inner face region of the layout
  cv::Mat sum_;                   // CV_32F running sum of normalised patches
  cv::Mat mean_;                  // CV_32F normalised mean
  int learned_ = 0;
};

// Linear ramp: 1 at `good`, 0 at `bad` (either order), clamped.
double RampScore(double value, double bad, double good);

// Combines the parts into ConfidenceParts::confidence (see the header comment).
void CombineConfidence(ConfidenceParts& parts, const FailureDetectionOptions& options);

}  // namespace gombf
