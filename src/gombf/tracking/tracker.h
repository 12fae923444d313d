// The per-frame tracker (paper IV.C.2) with failure detection and re-initialization.
//
// State machine, one call per frame:
//   LOST ──(initializer finds a face)──▶ TRACKING ──(confidence < threshold)──▶ LOST
//   * TRACKING: start from the previous frame's state — θ and t carried over, D = 0, δ from each of the
//     L training expressions nearest to the previous δ (expression_neighbours.h) — run the cascade from
//     every start, take the mean, re-select the contour landmarks; then score the result
//     (failure_detection.h). Below the threshold the frame is reported failed (success = 0, no values)
//     and the tracker is LOST.
//   * LOST: the initializer (face detection + landmarks + Eq. 10 fit; ~40 ms) runs on the frame where
//     the face was lost and then every `redetect_interval` frames, the wait doubling after each failed
//     attempt up to `redetect_max_interval`, until it finds a face; frames
//     in between are reported failed without any work. A face it finds is checked like a tracked one
//     (sanity; appearance once the video's mean face patch exists) before it is accepted.
// The first frame is LOST: the first initialization fixes α (identity) for the video, optionally
// refined over the first `identity_frames` tracked frames by a joint fit; every re-initialization
// keeps α and fits δ, θ, t, D only.
// False starts: a track lost before the video's mean face patch is complete (within 2 × its learning
// frames of the initialization) may have started on something that was not the face (a Haar false
// positive, a reflection). Its mean patch is discarded, and so is α if that track produced it, so
// the next detection starts afresh instead of being judged against a wrong face.
//
// Named FaceTracker because gombf::TrainedTracker is the trained model in regression/tracker_file.h.
#pragma once

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "gombf/fitting/face_search.h"
#include "gombf/fitting/landmark_fit.h"
#include "gombf/geometry/camera.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/tracking/expression_neighbours.h"
#include "gombf/tracking/failure_detection.h"
#include "gombf/tracking/frame_result.h"
#include "gombf/tracking/landmark_calibration.h"

namespace gombf {

struct TrackerOptions {
  int starts = 20;                    // L (paper: 20)
  double confidence_threshold = 0.3;  // below: the frame fails and the tracker re-detects
  int redetect_interval = 5;          // K: while lost, run the initializer at most every K frames
  // While the face stays lost, each failed detection doubles the wait, up to this many frames (≤ K: no
  // back-off). A full-frame search that finds nothing costs ~20–40 webcam frames' tracking, so a camera
  // without a face should not pay it five times a second; a face that comes back is found within this.
  int redetect_max_interval = 20;
  int identity_frames = 1;  // 1: α from the first frame; N > 1: joint fit over N tracked frames
  // OpenMP threads for the L starts; 0: all cores. 1 by default: on 2 cores the decoder thread takes the
  // other core, and a per-frame barrier across threads measured 2× slower on this (shared) machine.
  int threads = 1;
  // Motion between frames (MotionPrediction in tracker.cc): the starts' θ and t continue the last two
  // tracked frames' velocity, damped by this factor (0: start at the previous pose, the paper).
  double velocity_damping = 0.8;
  // Every other start begins at the previous pose instead of the predicted one, so a sudden stop or
  // turn is covered too (off by default: see docs/tracking.md for what it measured).
  bool spread_starts_over_pose = false;
  // The frame's result is the mean of the starts that agree: a start whose landmarks lie further than
  // this many outer-eye distances (and 3× the median spread) from the starts' median shape is left out.
  double outlier_start_distance = 0.05;
  // Merged starts: the L starts run the first `merge_starts_after` stages, then the mean of those that
  // agree (the outlier rule above; their spread feeds failure detection) runs the remaining stages
  // once; a tracker of at most this many stages runs whole. 0 runs every start through the whole cascade
  // (the paper). The late stages make small local corrections that L starts barely improve on: with the
  // 15-stage default tracker, 8 cost 17% less than the 10-stage cascade of L starts and tracked better
  // than all 15 stages of L starts on failures; on a 10-stage tracker it costs ≤ 0.003 AUC (README
  // "Tracking benchmark").
  int merge_starts_after = 8;
  // How many starts go on after the merge stage: 1 continues the agreeing mean alone; more continue the
  // starts nearest the starts' median shape and average them (the late stages' noise averages out:
  // less frame-to-frame shake).
  int starts_after_merge = 1;
  // Track verification (needs a FaceVerifier): every `verify_every` tracked frames (0: never) the face
  // detector looks for a face where the track is; after `verify_misses` checks in a row without one the
  // track is dropped as lost and the face re-detected. A track that settled on a false detection (a box on
  // a cheek, on the background) keeps a high confidence, because its appearance model learnt that patch.
  int verify_every = 0;
  int verify_misses = 2;
  // Per-person landmark calibration (tracking/landmark_calibration.h; needs a LandmarkObserver): the
  // landmark detector also runs on the first `frames` tracked frames, and the mean difference from the
  // tracker's landmarks corrects every later tracked frame.
  LandmarkCalibrationOptions calibration;
  // Mirrored second track: a second tracker follows the frames flipped left-right (its own face search,
  // α, calibration and state), and on frames where both track and their landmarks (the mirrored track's
  // flipped back, each point in its partner's place) differ by at most `mirror_max_disagreement` outer-eye
  // distances on average, the reported landmarks are their mean. The two see different pixels through the
  // same cascade, so much of their error is independent; the reported pose, expression and mesh, and the
  // state the next frame starts from, stay the direct track's. Costs a second cascade per frame.
  // The mirrored track calls the tracker's own initializer on the flipped grey frames, so that initializer
  // must find faces in the image it is given (the face search does; one that looks the frame up by number,
  // like `--init-from-annotations`'s, would return the unflipped landmarks, and the CLI refuses that pair).
  // The mirrored track searches for a face only on frames the direct track reports, near it; its starts
  // (`mirror_starts`; 0: `starts`) cost less than the direct track's for nearly the same gain.
  bool mirror_track = false;
  double mirror_max_disagreement = 0.06;
  int mirror_starts = 0;
  FailureDetectionOptions failure;
  CameraSpec camera;      // intrinsics; default: PinholeCamera::Default for the frame size
  void Validate() const;  // fails naming the bad option
};

// What an initializer returns for a face it found and fitted.
struct Initialization {
  LandmarkFit fit;          // α, P = [δ; θ; t; D], camera, selection (fitting/landmark_fit.h)
  Landmarks2D detected_px;  // the detector's 68 landmarks the fit was made to
  cv::Rect face_box;        // the face detector's box
};

// Finds the largest face in a frame and fits the model to it; nullopt when there is none. With
// `identity` non-null α is known (a re-initialization) and must be kept. Throws only on real errors.
// The CLI passes the fitting layer's initializer (Haar + dlib + Eq. 10); tests may pass a known-
// landmarks fit for synthetic videos that no face detector would find.
using FrameInitializer = std::function<std::optional<Initialization>(
    const cv::Mat& bgr, const cv::Mat& grey, const PinholeCamera& camera, const Eigen::VectorXd* identity)>;
// The same, also told the 1-based number of the frame (FrameResult::frame_number): for initializers that
// look the frame up, e.g. in a video folder's annotations (`gombf track --init-from-annotations`).
using NumberedFrameInitializer =
    std::function<std::optional<Initialization>(const cv::Mat& bgr, const cv::Mat& grey, const PinholeCamera& camera,
                                                const Eigen::VectorXd* identity, int64_t frame_number)>;
// The same, also given where the face was when the track was lost (the last accepted frame's
// landmarks; null on the first detection and after a false start): the fitting layer's FaceInitializer
// searches there first and prefers the face that continues the track (fitting/face_search.h).
using HintedFrameInitializer = std::function<std::optional<Initialization>(
    const cv::Mat& bgr, const cv::Mat& grey, const PinholeCamera& camera, const Eigen::VectorXd* identity,
    int64_t frame_number, const FaceSearchHint* hint)>;

// The mean of the starts' results, leaving out starts whose landmarks lie further than
// max(outlier_distance, 3 × the median distance) outer-eye distances from the starts' coordinate-wise
// median shape (the median start always stays). Summed in start order.
MotionVector MeanOfAgreeingStarts(const std::vector<MotionVector>& results, const std::vector<Landmarks2D>& landmarks,
                                  double outlier_distance);
// The stage after which the starts merge (TrackerOptions::merge_starts_after) in a cascade of
// `num_stages`, or −1 when every start runs the whole cascade (0, or a cascade of at most that many stages).
int MergedStage(int merge_starts_after, int num_stages);
// Each start's mean landmark distance from the starts' coordinate-wise median shape, in outer-eye
// distances of that shape; and the `count` starts nearest it (ties: the lower index), nearest first.
std::vector<double> DistancesFromMedianShape(const std::vector<Landmarks2D>& landmarks);
std::vector<int> StartsNearestTheMedianShape(const std::vector<Landmarks2D>& landmarks, int count);

// Whether a face is where the hint says (the CLI passes FaceInitializer::FaceNearHint).
using FaceVerifier = std::function<bool(const cv::Mat& grey, const FaceSearchHint& hint)>;
// The landmark detector's 68 points for the face whose tracked landmarks are `near_px` (the CLI passes
// dlib's shape predictor on DlibBoxFromLandmarks(near_px)); nullopt when it has none.
using LandmarkObserver = std::function<std::optional<Landmarks2D>(const cv::Mat& image, const Landmarks2D& near_px)>;

class FaceTracker {
 public:
  // `model`, `basis` and `trained` must outlive the tracker. `fitter` (optional, may be null) is used
  // for the multi-frame identity fit when identity_frames > 1.
  FaceTracker(const FaceModel& model, const LandmarkBasis& basis, const TrainedTracker& trained,
              HintedFrameInitializer initializer, TrackerOptions options = {}, const LandmarkFitter* fitter = nullptr);
  FaceTracker(const FaceModel& model, const LandmarkBasis& basis, const TrainedTracker& trained,
              NumberedFrameInitializer initializer, TrackerOptions options = {},
              const LandmarkFitter* fitter = nullptr);
  FaceTracker(const FaceModel& model, const LandmarkBasis& basis, const TrainedTracker& trained,
              FrameInitializer initializer, TrackerOptions options = {}, const LandmarkFitter* fitter = nullptr);
  ~FaceTracker();

  // The check for TrackerOptions::verify_every (the tracker does not verify without one).
  // (Both are also given to the mirrored track, TrackerOptions::mirror_track.)
  void SetVerifier(FaceVerifier verifier);
  // The detector for TrackerOptions::calibration (the tracker does not calibrate without one).
  void SetLandmarkObserver(LandmarkObserver observer);

  // Tracks one frame (BGR, or grey). Frames must come in order; their size must not change.
  // `frame_number` is the frame's own number (FrameNumber: from its file name in a 300VW folder), which
  // the result, the initializer and identity_frames() use; 0: the previous number + 1.
  FrameResult Track(const cv::Mat& image, double timestamp_ms, int64_t frame_number = 0);

  const TrackerOptions& options() const { return options_; }
  const TrackingSummary& summary() const { return summary_; }
  TrackingSummary& summary() { return summary_; }  // the caller adds decode/writing/overlay timings

  bool has_identity() const { return has_identity_; }
  // True once α will not change any more (after the first frame, or after the joint fit).
  bool identity_final() const { return identity_final_; }
  const Eigen::VectorXd& identity() const { return identity_; }
  // Frames (1-based numbers) whose landmarks determined α.
  const std::vector<int64_t>& identity_frames() const { return identity_frame_numbers_; }
  // The per-person landmark correction (ready() once its frames are observed).
  const LandmarkCalibration& calibration() const { return calibration_; }
  const PinholeCamera& camera() const { return camera_; }
  // The tracker of the flipped frames (TrackerOptions::mirror_track), or null.
  const FaceTracker* mirrored_track() const { return mirror_.get(); }

 private:
  struct Scratch;
  void SetIdentity(const Eigen::VectorXd& identity);
  // One frame from the previous state: fills motion, landmarks, selection and the confidence parts.
  void Regress(const cv::Mat& grey, FrameResult& result);
  // Runs the initializer; true when a face was found and accepted.
  bool Initialize(const cv::Mat& image, const cv::Mat& grey, FrameResult& result);
  void ScoreAppearance(const cv::Mat& grey, FrameResult& result);
  // The periodic face check (TrackerOptions::verify_every): false once verify_misses checks in a row found
  // no face at the track.
  bool Verify(const cv::Mat& grey, const FrameResult& result);
  void Accept(const cv::Mat& grey, FrameResult& result);
  void RefineIdentityIfDue();
  // Observes a tracked frame for the calibration while it collects. Given the grey frame: dlib's predictor
  // reads grey pixels directly, while on BGR it converts every pixel it reads.
  void ObserveForCalibration(const cv::Mat& grey, const FrameResult& result);
  // Tracks the flipped frame with the mirrored track and averages the two tracks' landmarks into `result`
  // where both tracked and agree (TrackerOptions::mirror_track).
  void AverageWithMirroredTrack(const cv::Mat& grey, double timestamp_ms, FrameResult& result);

  const FaceModel& model_;
  const LandmarkBasis& basis_;
  const TrainedTracker& trained_;
  HintedFrameInitializer initializer_;
  TrackerOptions options_;
  const LandmarkFitter* fitter_;

  PinholeCamera camera_;
  bool has_camera_ = false;
  int64_t frame_number_ = 0;

  bool has_identity_ = false;
  bool identity_final_ = false;
  Eigen::VectorXd identity_;
  std::vector<int64_t> identity_frame_numbers_;
  std::vector<Landmarks2D> identity_landmarks_;  // tracked landmarks collected for the joint fit
  std::unique_ptr<PersonalizedLandmarkBasis> person_;
  std::unique_ptr<ExpressionNeighbourIndex> neighbours_;

  bool tracking_ = false;
  int64_t track_length_ = 0;  // frames accepted since the current track's initialization
  bool identity_from_current_track_ = false;
  FaceVerifier verifier_;
  LandmarkObserver observer_;
  LandmarkCalibration calibration_;
  bool calibration_from_current_track_ = false;  // observations were made on the current track
  int64_t frames_since_verification_ = 0;
  int verification_misses_ = 0;
  MotionVector previous_;
  std::optional<Landmarks2D> last_landmarks_;  // of the last accepted frame: the re-detection hint
  // θ and t of the frame before previous_ when both were tracked in a row (the velocity's other end).
  bool has_velocity_ = false;
  Eigen::Vector3d before_previous_rotation_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d before_previous_translation_ = Eigen::Vector3d::Zero();
  int64_t frames_since_attempt_ = 0;
  bool attempted_ = false;
  int redetect_wait_ = 0;  // frames until the next detection while lost (back-off)
  AppearanceModel appearance_;
  std::unique_ptr<Scratch> scratch_;
  std::unique_ptr<FaceTracker> mirror_;  // TrackerOptions::mirror_track
  TrackingSummary summary_;
};

}  // namespace gombf
