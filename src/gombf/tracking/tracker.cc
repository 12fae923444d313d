#include "gombf/tracking/tracker.h"

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "gombf/core/error.h"
#include "gombf/core/landmarks.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"

namespace gombf {

int MergedStage(int merge_starts_after, int num_stages) {
  return merge_starts_after > 0 && merge_starts_after < num_stages ? merge_starts_after : -1;
}

std::vector<double> DistancesFromMedianShape(const std::vector<Landmarks2D>& landmarks) {
  GOMBF_CHECK(!landmarks.empty(), "tracker: no start landmarks");
  const int count = static_cast<int>(landmarks.size());
  // The coordinate-wise median shape: robust to a minority of starts that went astray.
  Landmarks2D median;
  std::vector<double> values(count);
  for (int i = 0; i < kNumLandmarks; ++i)
    for (int c = 0; c < 2; ++c) {
      for (int k = 0; k < count; ++k) values[k] = landmarks[k](c, i);
      std::nth_element(values.begin(), values.begin() + count / 2, values.end());
      median(c, i) = values[count / 2];
    }
  const double eye = std::max(OuterEyeCornerDistance(median), 1e-6);
  std::vector<double> distance(count);
  for (int k = 0; k < count; ++k) distance[k] = (landmarks[k] - median).colwise().norm().mean() / eye;
  return distance;
}

std::vector<int> StartsNearestTheMedianShape(const std::vector<Landmarks2D>& landmarks, int count) {
  const std::vector<double> distance = DistancesFromMedianShape(landmarks);
  std::vector<int> order(distance.size());
  std::iota(order.begin(), order.end(), 0);
  const int kept = std::clamp(count, 1, static_cast<int>(order.size()));
  std::partial_sort(order.begin(), order.begin() + kept, order.end(),
                    [&](int a, int b) { return distance[a] < distance[b] || (distance[a] == distance[b] && a < b); });
  order.resize(kept);
  return order;
}

MotionVector MeanOfAgreeingStarts(const std::vector<MotionVector>& results, const std::vector<Landmarks2D>& landmarks,
                                  double outlier_distance) {
  GOMBF_CHECK(!results.empty() && results.size() == landmarks.size(), "tracker: {} start results for {} landmark sets",
              results.size(), landmarks.size());
  const int count = static_cast<int>(results.size());
  const std::vector<double> distance = DistancesFromMedianShape(landmarks);
  std::vector<double> values = distance;
  std::nth_element(values.begin(), values.begin() + count / 2, values.end());
  const double limit = std::max(outlier_distance, 3.0 * values[count / 2]);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(results.front().flat().size());
  int kept = 0;
  for (int k = 0; k < count; ++k)
    if (distance[k] <= limit) {
      sum += results[k].flat();
      ++kept;
    }
  return MotionVector(results.front().num_expressions(), sum / std::max(kept, 1));
}

void TrackerOptions::Validate() const {
  GOMBF_CHECK(starts >= 1 && starts <= 1000, "tracker: --starts must be in [1, 1000] (got {})", starts);
  GOMBF_CHECK(confidence_threshold >= 0 && confidence_threshold <= 1,
              "tracker: confidence threshold must be in [0, 1] (got {})", confidence_threshold);
  GOMBF_CHECK(redetect_interval >= 1, "tracker: re-detection interval must be >= 1 frame (got {})", redetect_interval);
  GOMBF_CHECK(redetect_max_interval >= 1 && redetect_max_interval <= 100000,
              "tracker: re-detection max interval must be in [1, 100000] frames (got {})", redetect_max_interval);
  GOMBF_CHECK(identity_frames >= 1, "tracker: identity frames must be >= 1 (got {})", identity_frames);
  GOMBF_CHECK(threads >= 0, "tracker: threads must be >= 0 (0: all cores; got {})", threads);
  GOMBF_CHECK(std::isfinite(velocity_damping) && velocity_damping >= 0 && velocity_damping <= 1,
              "tracker: velocity damping must be in [0, 1] (got {})", velocity_damping);
  GOMBF_CHECK(verify_every >= 0 && verify_every <= 100000, "tracker: --verify-every must be in [0, 100000] (got {})",
              verify_every);
  GOMBF_CHECK(verify_misses >= 1 && verify_misses <= 1000, "tracker: --verify-misses must be in [1, 1000] (got {})",
              verify_misses);
  GOMBF_CHECK(starts_after_merge >= 1 && starts_after_merge <= 1000,
              "tracker: --starts-after-merge must be in [1, 1000] (got {})", starts_after_merge);
  GOMBF_CHECK(merge_starts_after >= 0 && merge_starts_after <= 1000,
              "tracker: --merge-starts-after must be in [0, 1000] stages (got {})", merge_starts_after);
  GOMBF_CHECK(std::isfinite(outlier_start_distance) && outlier_start_distance > 0,
              "tracker: outlier start distance must be > 0 outer-eye distances (got {})", outlier_start_distance);
  GOMBF_CHECK(mirror_starts >= 0 && mirror_starts <= 1000,
              "tracker: --mirror-starts must be in [0, 1000] (0: --starts; got {})", mirror_starts);
  GOMBF_CHECK(std::isfinite(mirror_max_disagreement) && mirror_max_disagreement > 0,
              "tracker: mirror max disagreement must be > 0 outer-eye distances (got {})", mirror_max_disagreement);
  calibration.Validate();
  failure.Validate();
  camera.Validate();
}

// Per-thread cascade workspaces and the per-start results, kept across frames (no allocation per frame).
struct FaceTracker::Scratch {
  std::vector<CascadeRegressor::Workspace> workspaces;
  std::vector<MotionVector> starts;
  std::vector<MotionVector> merged_starts;  // the starts kept after the merge stage
  std::vector<MotionVector> results;
  std::vector<Landmarks2D> landmarks;
  std::vector<int> nearest;
  CascadeRegressor::Workspace mean_workspace;
  cv::Mat mirrored_frame;
};

FaceTracker::FaceTracker(const FaceModel& model, const LandmarkBasis& basis, const TrainedTracker& trained,
                         FrameInitializer initializer, TrackerOptions options, const LandmarkFitter* fitter)
    : FaceTracker(model, basis, trained,
                  initializer
                      ? NumberedFrameInitializer([initializer = std::move(initializer)](
                                                     const cv::Mat& bgr, const cv::Mat& grey,
                                                     const PinholeCamera& camera, const Eigen::VectorXd* identity,
                                                     int64_t) { return initializer(bgr, grey, camera, identity); })
                      : NumberedFrameInitializer(),
                  std::move(options), fitter) {}

FaceTracker::FaceTracker(const FaceModel& model, const LandmarkBasis& basis, const TrainedTracker& trained,
                         NumberedFrameInitializer initializer, TrackerOptions options, const LandmarkFitter* fitter)
    : FaceTracker(model, basis, trained,
                  initializer ? HintedFrameInitializer([initializer = std::move(initializer)](
                                                           const cv::Mat& bgr, const cv::Mat& grey,
                                                           const PinholeCamera& camera, const Eigen::VectorXd* identity,
                                                           int64_t frame, const FaceSearchHint*) {
                    return initializer(bgr, grey, camera, identity, frame);
                  })
                              : HintedFrameInitializer(),
                  std::move(options), fitter) {}

FaceTracker::FaceTracker(const FaceModel& model, const LandmarkBasis& basis, const TrainedTracker& trained,
                         HintedFrameInitializer initializer, TrackerOptions options, const LandmarkFitter* fitter)
    : model_(model),
      basis_(basis),
      trained_(trained),
      initializer_(std::move(initializer)),
      options_((options.Validate(), std::move(options))),
      fitter_(fitter),
      calibration_(options_.calibration),
      appearance_(options_.failure),
      scratch_(std::make_unique<Scratch>()) {
  GOMBF_CHECK(initializer_ != nullptr, "tracker: no initializer");
  GOMBF_CHECK(trained_.cascade.num_stages() > 0, "tracker: the tracker file has no trained stage");
  GOMBF_CHECK(trained_.cascade.num_expressions() == basis_.num_expressions(),
              "tracker: the cascade regresses {} expressions, the face model has {}",
              trained_.cascade.num_expressions(), basis_.num_expressions());
  GOMBF_CHECK(
      trained_.training_expressions.rows() == basis_.num_expressions() && trained_.training_expressions.cols() > 0,
      "tracker: the tracker file's training expressions are {}×{}, expected {}×N (N > 0)",
      trained_.training_expressions.rows(), trained_.training_expressions.cols(), basis_.num_expressions());
  GOMBF_CHECK(options_.identity_frames == 1 || fitter_ != nullptr,
              "tracker: identity_frames = {} needs a landmark fitter for the joint identity fit",
              options_.identity_frames);
  const int threads = ResolveThreadCount(options_.threads);
  scratch_->workspaces.resize(std::max(1, threads));
  // The identity-independent part of the start index (merging 3,844 training expressions took 5 ms of
  // the first frame); SetIdentity adds the person.
  neighbours_ = std::make_unique<ExpressionNeighbourIndex>(basis_, trained_.training_expressions);
  if (options_.mirror_track) {
    TrackerOptions mirrored_options = options_;
    mirrored_options.mirror_track = false;
    if (options_.mirror_starts > 0) mirrored_options.starts = options_.mirror_starts;
    mirror_ =
        std::make_unique<FaceTracker>(model_, basis_, trained_, initializer_, std::move(mirrored_options), fitter_);
  }
}

FaceTracker::~FaceTracker() = default;

void FaceTracker::SetVerifier(FaceVerifier verifier) {
  if (mirror_) mirror_->SetVerifier(verifier);
  verifier_ = std::move(verifier);
}

void FaceTracker::SetLandmarkObserver(LandmarkObserver observer) {
  if (mirror_) mirror_->SetLandmarkObserver(observer);
  observer_ = std::move(observer);
}

void FaceTracker::AverageWithMirroredTrack(const cv::Mat& grey, double timestamp_ms, FrameResult& result) {
  // A lost mirrored track would search the whole frame for a face the direct track does not report
  // either: it waits for the direct track, and then searches where that track is.
  if (!mirror_->tracking_ && !result.success) return;
  const Stopwatch clock(CpuClock::kThread);
  if (!mirror_->tracking_)
    mirror_->last_landmarks_ = MirrorLandmarks(result.landmarks_px, grey.cols, trained_.training.pixel_origin);
  // The grey frame, flipped: everything the tracker and its face search read (and no colour conversion).
  cv::flip(grey, scratch_->mirrored_frame, 1);
  const FrameResult mirrored = mirror_->Track(scratch_->mirrored_frame, timestamp_ms, result.frame_number);
  if (result.success && mirrored.success) {
    const Landmarks2D flipped_back = MirrorLandmarks(mirrored.landmarks_px, grey.cols, trained_.training.pixel_origin);
    // The calibration's gate: the mean over the 68 points, in the direct track's outer-eye distances.
    if (NormalizedLandmarkError(flipped_back, result.landmarks_px, LandmarkSubset::k68) <=
        options_.mirror_max_disagreement) {
      result.landmarks_px = 0.5 * (result.landmarks_px + flipped_back);
      ++summary_.mirror_averaged;
    }
  }
  summary_.mirror.Add(clock.WallSeconds(), clock.CpuSeconds());
}

void FaceTracker::SetIdentity(const Eigen::VectorXd& identity) {
  identity_ = identity;
  has_identity_ = true;
  person_ = std::make_unique<PersonalizedLandmarkBasis>(basis_, identity_);
  // Once per identity: the 3D landmarks of every training expression on this person's basis.
  neighbours_->SetPerson(*person_);
}

FrameResult FaceTracker::Track(const cv::Mat& image, double timestamp_ms, int64_t frame_number) {
  GOMBF_CHECK(!image.empty() && image.depth() == CV_8U && (image.channels() == 3 || image.channels() == 1),
              "tracker: frame {} is not an 8-bit BGR or grey image", frame_number_ + 1);
  if (!has_camera_) {
    camera_ = options_.camera.ForImage(image.cols, image.rows);
    has_camera_ = true;
  }
  GOMBF_CHECK(image.cols == camera_.width && image.rows == camera_.height,
              "tracker: frame {} is {}×{}, the video started at {}×{}", frame_number_ + 1, image.cols, image.rows,
              camera_.width, camera_.height);
  FrameResult result;
  frame_number_ = frame_number > 0 ? frame_number : frame_number_ + 1;
  result.frame_number = frame_number_;
  result.timestamp_ms = timestamp_ms;
  ++summary_.frames;

  const Stopwatch clock(CpuClock::kThread);
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;

  if (tracking_) {
    Regress(grey, result);
    const bool confident = result.confidence >= options_.confidence_threshold;
    const bool verified = !confident || Verify(grey, result);
    if (confident && verified) {
      result.success = true;
      result.source = ResultOrigin::kTracked;
      Accept(grey, result);
      ObserveForCalibration(grey, result);
    } else {
      if (!verified)
        result.failure_reason =
            fmt::format("no face found where the track is in {} checks in a row", verification_misses_);
      else
        result.failure_reason = result.parts.sane ? fmt::format("confidence {:.2f} below {:.2f}", result.confidence,
                                                                options_.confidence_threshold)
                                                  : result.parts.insane_reason;
      spdlog::debug("frame {}: lost ({})", result.frame_number, result.failure_reason);
      tracking_ = false;
      ++summary_.losses;
      if (appearance_.learning() && track_length_ <= 2 * options_.failure.appearance_learning_frames) {
        ++summary_.false_starts;
        appearance_.Reset();
        last_landmarks_.reset();  // the track may have followed something else: no hint from it
        if (calibration_from_current_track_) calibration_.Reset();
        if (identity_from_current_track_) {
          has_identity_ = false;
          identity_final_ = false;
          identity_frame_numbers_.clear();
          identity_landmarks_.clear();
        }
        spdlog::debug("frame {}: false start after {} frames; appearance{} discarded", result.frame_number,
                      track_length_, identity_from_current_track_ ? " and identity" : "");
      }
      attempted_ = false;  // re-detect on this very frame
    }
    summary_.regression.Add(clock.WallSeconds(), clock.CpuSeconds());
  }
  if (!tracking_) {
    const bool due = !attempted_ || frames_since_attempt_ >= redetect_wait_;
    if (due) {
      const Stopwatch init_clock(CpuClock::kThread);
      // The first attempt after a loss waits K frames; every further one twice the last, up to the cap.
      redetect_wait_ = attempted_ ? std::min(2 * redetect_wait_,
                                             std::max(options_.redetect_interval, options_.redetect_max_interval))
                                  : options_.redetect_interval;
      attempted_ = true;
      frames_since_attempt_ = 0;
      const bool was_identified = has_identity_;
      FrameResult candidate = result;
      if (Initialize(image, grey, candidate)) {
        track_length_ = 0;
        calibration_from_current_track_ = false;
        identity_from_current_track_ = !was_identified;
        result = candidate;
        result.success = true;
        result.source = ResultOrigin::kInitialized;
        ++summary_.initialized_frames;
        if (was_identified) ++summary_.reinitializations;
        Accept(grey, result);
      } else if (!result.confidence_known) {
        result = candidate;  // keep the initializer's reason (and a rejected candidate's confidence)
      }
      summary_.init.Add(init_clock.WallSeconds(), init_clock.CpuSeconds());
    } else if (result.failure_reason.empty()) {
      result.failure_reason =
          fmt::format("lost (next face detection within {} frames)", redetect_wait_ - frames_since_attempt_);
    }
    ++frames_since_attempt_;
  }
  if (!result.success) {
    // Never a stale or wild guess: a failed frame carries no values.
    result.motion = MotionVector();
    result.landmarks_px.setZero();
    result.source = ResultOrigin::kNone;
  } else {
    ++summary_.tracked;
    // Reported only: the tracker's own state (the next frame's starts, the appearance model, the hints)
    // stays on the uncorrected landmarks the cascade produced. An initialised frame reports the
    // detector's own landmarks, which need no correction.
    if (result.source == ResultOrigin::kTracked && calibration_.ready())
      result.landmarks_px += calibration_.Correction(result.motion.R_cam_from_model(),
                                                     result.motion.translation_cm()[2], camera_.focal_length_px);
  }
  if (mirror_) AverageWithMirroredTrack(grey, timestamp_ms, result);
  return result;
}

void FaceTracker::ObserveForCalibration(const cv::Mat& grey, const FrameResult& result) {
  // After a multi-frame identity fit (identity_frames > 1) only: offsets measured against landmarks of the
  // α before the fit would no longer hold after it.
  if (!observer_ || !calibration_.collecting() || !identity_final_) return;
  const Stopwatch clock(CpuClock::kThread);
  const std::optional<Landmarks2D> detected = observer_(grey, result.landmarks_px);
  // Even a rejected observation spends one of the calibration's offered frames, so a false start that
  // offered any gives them back (the reset on a false start).
  calibration_from_current_track_ = true;
  // No landmarks from the detector counts as an offered frame too (non-finite points are refused).
  const Landmarks2D observed = detected.value_or(Landmarks2D::Constant(std::numeric_limits<double>::quiet_NaN()));
  if (calibration_.Observe(observed, result.landmarks_px, result.motion.R_cam_from_model(),
                           result.motion.translation_cm()[2], camera_.focal_length_px)) {
    if (calibration_.ready())
      spdlog::debug("frame {}: landmark calibration complete over {} frames", result.frame_number,
                    calibration_.observations());
  }
  summary_.calibration.Add(clock.WallSeconds(), clock.CpuSeconds());
}

void FaceTracker::Regress(const cv::Mat& grey, FrameResult& result) {
  Scratch& s = *scratch_;
  const CascadeRegressor& cascade = trained_.cascade;
  neighbours_->Nearest(Eigen::VectorXd(previous_.expression()), options_.starts, s.nearest);
  const int count = static_cast<int>(s.nearest.size());
  s.starts.resize(count);
  s.results.resize(count);
  s.landmarks.resize(count);
  // Constant velocity (damped) from the last two tracked frames: the face keeps moving between frames,
  // and a start where it will be is closer than one where it was.
  Eigen::Vector3d predicted_rotation = previous_.rotation(), predicted_translation = previous_.translation_cm();
  if (has_velocity_ && options_.velocity_damping > 0) {
    predicted_rotation += options_.velocity_damping * (previous_.rotation() - before_previous_rotation_);
    predicted_translation += options_.velocity_damping * (previous_.translation_cm() - before_previous_translation_);
  }
  for (int k = 0; k < count; ++k) {
    MotionVector& start = s.starts[k];
    start = previous_;
    start.expression() = neighbours_->expressions().col(s.nearest[k]);
    start.displacement_px().setZero();
    if (!options_.spread_starts_over_pose || k % 2 == 0) {
      start.rotation() = predicted_rotation;
      start.translation_cm() = predicted_translation;
    }
  }
  const int threads = static_cast<int>(s.workspaces.size());
  // The cascade runs the starts (in parallel when threads > 1); each start's result feeds the spread
  // score, and the starts that agree are averaged in start order (the same for any thread count).
  // With merged starts, the starts stop after merge_starts_after stages and their agreeing mean finishes.
  const int merged_stage = MergedStage(options_.merge_starts_after, cascade.num_stages());
  cascade.PredictMany(grey, *person_, camera_, s.starts, nullptr, &s.workspaces[0], &s.results, threads, &s.landmarks,
                      merged_stage);
  MotionVector mean;
  if (merged_stage > 0 && options_.starts_after_merge > 1) {
    // The starts nearest the median shape go on; their mean is the frame's result (the agreeing mean
    // would not be used).
    const std::vector<int> kept = StartsNearestTheMedianShape(s.landmarks, options_.starts_after_merge);
    s.merged_starts.clear();
    for (int k : kept) s.merged_starts.push_back(s.results[k]);
    mean = cascade.PredictMany(grey, *person_, camera_, s.merged_starts, nullptr, &s.workspaces[0], nullptr, threads,
                               nullptr, -1, merged_stage);
  } else {
    mean = MeanOfAgreeingStarts(s.results, s.landmarks, options_.outlier_start_distance);
    if (merged_stage > 0)
      mean = cascade.Predict(grey, *person_, camera_, mean, nullptr, &s.mean_workspace, -1, merged_stage);
  }
  result.motion = mean;
  result.landmarks_px = cascade.CurrentLandmarks(*person_, camera_, mean.flat(), s.mean_workspace, &result.selection);

  result.parts = {};
  result.parts.spread = StartSpread(s.landmarks);
  const std::string problem =
      SanityProblem(result.motion, result.landmarks_px, camera_.width, camera_.height, options_.failure);
  result.parts.sane = problem.empty();
  result.parts.insane_reason = problem;
  if (result.parts.sane) ScoreAppearance(grey, result);
  CombineConfidence(result.parts, options_.failure);
  result.confidence = result.parts.confidence;
  result.confidence_known = true;
}

bool FaceTracker::Verify(const cv::Mat& grey, const FrameResult& result) {
  if (!verifier_ || options_.verify_every <= 0) return true;
  if (++frames_since_verification_ < options_.verify_every) return true;
  frames_since_verification_ = 0;
  const Stopwatch clock(CpuClock::kThread);
  const bool found = verifier_(grey, FaceSearchHint::FromLandmarks(result.landmarks_px));
  summary_.verification.Add(clock.WallSeconds(), clock.CpuSeconds());
  verification_misses_ = found ? 0 : verification_misses_ + 1;
  if (!found) spdlog::debug("frame {}: no face at the track ({} in a row)", result.frame_number, verification_misses_);
  return verification_misses_ < options_.verify_misses;
}

void FaceTracker::ScoreAppearance(const cv::Mat& grey, FrameResult& result) {
  if (!appearance_.has_mean()) return;
  const cv::Mat patch = appearance_.CanonicalPatch(grey, result.landmarks_px);
  result.parts.appearance_known = true;
  result.parts.appearance_ncc = appearance_.Correlation(patch);
}

bool FaceTracker::Initialize(const cv::Mat& image, const cv::Mat& grey, FrameResult& result) {
  ++summary_.detection_attempts;
  const cv::Mat bgr = image.channels() == 3 ? image : cv::Mat();
  std::optional<FaceSearchHint> hint;
  if (last_landmarks_ && last_landmarks_->allFinite()) hint = FaceSearchHint::FromLandmarks(*last_landmarks_);
  std::optional<Initialization> found = initializer_(bgr, grey, camera_, has_identity_ ? &identity_ : nullptr,
                                                     result.frame_number, hint ? &*hint : nullptr);
  if (!found) {
    if (result.failure_reason.empty()) result.failure_reason = "no face found";
    return false;
  }
  const LandmarkFit& fit = found->fit;
  GOMBF_CHECK(fit.motion.num_expressions() == basis_.num_expressions(),
              "tracker: the initializer returned {} expressions, the model has {}", fit.motion.num_expressions(),
              basis_.num_expressions());
  if (!has_identity_) {
    SetIdentity(fit.identity);
    identity_final_ = options_.identity_frames == 1;
    if (identity_final_) identity_frame_numbers_ = {result.frame_number};
  }
  result.motion = fit.motion;
  result.selection = fit.selection;
  result.landmarks_px = fit.projected_px + fit.motion.displacement_px();
  result.parts = {};
  const std::string problem =
      SanityProblem(result.motion, result.landmarks_px, camera_.width, camera_.height, options_.failure);
  result.parts.sane = problem.empty();
  result.parts.insane_reason = problem;
  // A detection is judged by appearance only against a complete mean patch: a partial one may come
  // from a false start.
  if (result.parts.sane && !appearance_.learning()) ScoreAppearance(grey, result);
  CombineConfidence(result.parts, options_.failure);
  result.confidence = result.parts.confidence;
  result.confidence_known = true;
  if (result.confidence < options_.confidence_threshold) {
    result.failure_reason = result.parts.sane
                                ? fmt::format("detected face rejected: appearance {:.2f}", result.parts.appearance_ncc)
                                : "detected face rejected: " + result.parts.insane_reason;
    spdlog::debug("frame {}: {}", result.frame_number, result.failure_reason);
    return false;
  }
  return true;
}

void FaceTracker::Accept(const cv::Mat& grey, FrameResult& result) {
  // A velocity needs two tracked frames in a row; an initialization starts from rest.
  has_velocity_ = result.source == ResultOrigin::kTracked;
  if (has_velocity_) {
    before_previous_rotation_ = previous_.rotation();
    before_previous_translation_ = previous_.translation_cm();
  }
  if (result.source == ResultOrigin::kInitialized) {
    frames_since_verification_ = 0;
    verification_misses_ = 0;
  }
  tracking_ = true;
  ++track_length_;
  previous_ = result.motion;
  last_landmarks_ = result.landmarks_px;
  // Teach the mean face patch with frames the starts agree on (and the initializer's own frames).
  if (appearance_.learning() && (result.source == ResultOrigin::kInitialized ||
                                 result.parts.spread_score >= options_.failure.appearance_learning_min_score))
    appearance_.Learn(appearance_.CanonicalPatch(grey, result.landmarks_px));
  if (!identity_final_) {
    identity_landmarks_.push_back(result.landmarks_px);
    identity_frame_numbers_.push_back(result.frame_number);
    RefineIdentityIfDue();
  }
}

void FaceTracker::RefineIdentityIfDue() {
  if (static_cast<int>(identity_landmarks_.size()) < options_.identity_frames) return;
  const JointFit joint = fitter_->FitJointly(identity_landmarks_, camera_);
  spdlog::info("identity refined over {} frames (mean residual {:.2f} px)", identity_landmarks_.size(),
               joint.summary.residual_px);
  SetIdentity(joint.identity);
  // Continue from the last frame's pose and expression as re-fitted with the joint identity.
  previous_ = joint.frames.back().motion;
  identity_final_ = true;
  identity_landmarks_.clear();
}

}  // namespace gombf
