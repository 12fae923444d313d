// Checking tracker output against ground truth:
//  * CompareWithGroundTruth: a `gombf track` folder against a synthetic video (`gombf synth video`:
//    annot/NNNNNN.pts + ground_truth.csv) — landmark error, rotation error (geodesic, degrees),
//    translation error (cm) and expression error (mean |δ − δ̂| over the model's expressions) per frame.
//  * CompareWithDlib: one or more trackers and dlib's detector (Haar box, or the previous frame's
//    landmarks' box when Haar finds nothing, as in ../shared/NOTES.md) on every frame of annotated
//    videos (the 300VW layout, e.g. `gombf synth warp-video` pseudo-videos), in the same run: per-frame
//    landmark errors, per-video and pooled figures, and the quality of the trackers' lost flag.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gombf/core/landmarks.h"
#include "gombf/fitting/face_search.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/model/face_model.h"
#include "gombf/tracking/output_smoothing.h"
#include "gombf/tracking/tracker.h"

namespace gombf {

// One row of tracking.csv (see track_outputs.h); values are meaningful when success.
struct TrackedRow {
  int64_t frame = 0;
  bool success = false;
  double confidence = 0;
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();  // yaw, pitch, roll
  Eigen::Vector3d translation_cm = Eigen::Vector3d::Zero();
  Eigen::VectorXd expression;
  Landmarks2D landmarks_px = Landmarks2D::Zero();
};
// A CSV of per-frame rows with one column per expression, named in the header.
template <typename Row>
struct ExpressionCsv {
  std::vector<std::string> expression_names;
  std::vector<Row> rows;
};
using TrackingCsv = ExpressionCsv<TrackedRow>;
// Reads and validates a tracking.csv (header, column counts, numbers); errors name file and line.
TrackingCsv ReadTrackingCsv(const std::filesystem::path& path);

struct GroundTruthRow {
  int64_t frame = 0;
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_cm = Eigen::Vector3d::Zero();
  Eigen::VectorXd expression;
};
using GroundTruthCsv = ExpressionCsv<GroundTruthRow>;
// `gombf synth video`'s ground_truth.csv.
GroundTruthCsv ReadGroundTruthCsv(const std::filesystem::path& path);

struct FrameErrors {
  int64_t frame = 0;
  bool tracked = false;
  double landmark_error = 0;  // 66-point error / outer-eye distance (core/landmarks.h)
  double rotation_deg = 0;    // geodesic angle between tracked and true head rotation
  double translation_cm = 0;  // |t − t̂|
  double expression_mae = 0;  // mean |δ_j − δ̂_j|
};
struct ErrorSummary {
  int frames = 0, tracked = 0;
  double landmark_mean = 0, landmark_median = 0;
  double rotation_mean_deg = 0, rotation_median_deg = 0;
  double translation_mean_cm = 0;
  double expression_mae_mean = 0;
  double failure_share = 0;  // tracked frames with landmark error > 0.08, plus untracked frames, / frames
};
struct GroundTruthComparison {
  std::vector<FrameErrors> frames;
  ErrorSummary summary;
};

// `track_dir` holds tracking.csv; `video_dir` holds annot/ and ground_truth.csv. Expression columns
// are matched by name (a name missing on either side is an error).
GroundTruthComparison CompareWithGroundTruth(const std::filesystem::path& track_dir,
                                             const std::filesystem::path& video_dir);
void WriteFrameErrorsCsv(const std::filesystem::path& path, const std::vector<FrameErrors>& frames);
std::string FormatErrorSummary(const ErrorSummary& summary);

// Trackers against dlib on annotated videos, on the same frames in one run.
//
// Per method (each tracker, and dlib on every frame), per video and pooled over all frames, for the
// 66-point and the 68-point error (core/landmarks.h), with the definitions of evaluation/metrics.h:
// frames with a result, mean (over those), median (over all frames, "no result" = +inf), failure share
// (error > failure_threshold or no result) and AUC of the CED up to failure_threshold, normalised to
// [0, 1]. For a tracker also the quality of its "lost" decision (LostFlagFigures).
struct ErrorFigures {
  int frames = 0, with_result = 0;
  double mean = 0, median = 0, failure_share = 0, auc = 0;  // NaN where undefined (no frames / no result)
};
ErrorFigures SummariseErrorList(const std::vector<double>& errors, double failure_threshold = 0.08);

// What a tracker reported on a frame.
enum class TrackerFrameState : char {
  kTracked = 't',        // success, regressed from the previous frame
  kInitialized = 'i',    // success from the initializer, before any earlier result in the video
  kReinitialized = 'r',  // success from the initializer after an earlier result (the track was dropped)
  kLost = 'l',           // success = 0 after an earlier result
  kNotFound = 'n',       // success = 0 before any result
};

// Failure detection: does the tracker drop its estimate exactly when it is off? A frame is truly off
// when the tracker's landmarks are more than `off_threshold` eye distances from the truth. Judged are
// the tracked frames (flag not raised; off by their own error) and the decision frames, where the
// tracker dropped the estimate it had on the frame before (a lost frame or a re-initialization directly
// after a frame with a result; flag raised). A dropped frame carries no landmarks, so it is judged by the
// landmarks the tracker reported last (on the frame before, held over: what a client still shows).
// Lost frames after the decision frame (waiting for the detector) are not judged.
struct LostFlagFigures {
  int judged = 0, truly_off = 0, flagged = 0, flagged_off = 0;
  double precision = 0, recall = 0;  // flagged_off / flagged, flagged_off / truly_off; NaN when 0 / 0
  int reported_off_face = 0;         // frames reported tracked (success = 1) with error > off_face_threshold
  int reinitializations = 0;         // frames in state kReinitialized
};

struct MethodFrames {  // one method on one video (or pooled)
  std::string name;
  bool is_tracker = false;
  std::vector<double> errors_66, errors_68;  // per frame; +inf: no result
  std::vector<TrackerFrameState> states;     // trackers only
  // Trackers: the frame's failure-detection evidence (FrameResult::parts; NaN on frames without a result).
  std::vector<double> confidences, spreads, appearance_nccs;
  std::vector<double>
      held_errors_66;  // trackers: error of the last reported landmarks at decision frames (NaN elsewhere)
  double seconds = 0;  // time in this method (wall)
  // Smoothness, one term per three frames in a row with results, within a video: shake |e(t−1) − 2e(t) +
  // e(t+1)| of the 66-point error, and the residual jitter, the mean over the 66 points of the same second
  // difference of the landmark's offset from the truth (over the truth's outer-eye distance).
  std::vector<double> shake_66, residual_jitter;
  // A smoothed column (DlibComparisonOptions::smoothing): the tracker column it smooths.
  std::string smoothed_from;
  // Lag behind the truth (trackers): for k = −kMaxLagFrames..kMaxLagFrames, the summed squared distance of
  // the reported landmark centroid at frame t from the true centroid at t − k, and the number of such
  // pairs (within a video); the k of the least mean is the lag (LagAtLeastCost).
  std::vector<double> lag_cost_sum, lag_cost_count;
  double ms_per_frame() const { return errors_66.empty() ? 0.0 : 1000.0 * seconds / errors_66.size(); }
  void Append(const MethodFrames& other);
};

// A smoothed copy of every tracker's results in the same run (post-processing: OutputSmoother, so the
// tracker runs once), a column "<tracker>+<name>" after the trackers.
struct SmoothingVariant {
  std::string name;
  OutputSmoothingOptions options;
};

inline constexpr int kMaxLagFrames = 10;

// The terms |x(t−1) − 2x(t) + x(t+1)| over the triples of consecutive values that are all finite.
std::vector<double> SecondDifferences(const std::vector<double>& series);
// The lag (frames, fractional: parabola through the minimum and its neighbours) of the least mean cost
// sum[i] / count[i] over lags i − kMaxLagFrames; NaN when nothing was counted.
double LagAtLeastCost(const std::vector<double>& sum, const std::vector<double>& count);

struct DlibComparisonOptions {
  int max_frames = -1;  // per video; −1: all
  std::vector<SmoothingVariant> smoothing;
  double failure_threshold = 0.08;  // failure share and AUC
  double off_threshold = 0.2;       // "truly off" for the lost flag
  double off_face_threshold = 0.5;  // "off the face" for frames reported tracked
  bool run_dlib = true;
  // OpenCV's threads during the run (ScopedOpenCvThreads; 0: OpenCV's default, every core). 1: the trackers'
  // face search and dlib's Haar pass each on one core, as the ms/frame ratios claim (the trackers' own
  // work is single-threaded by TrackerOptions::threads).
  int opencv_threads = 1;
  // The Haar detector of the dlib columns: the trackers' face-search detector by default (CLAHE), so both
  // sides find faces alike (track-vs-dlib passes its --haar-contrast to both).
  FaceDetectorOptions detector = FaceSearchOptions{}.detector;
  void Validate() const;
};
LostFlagFigures EvaluateLostFlag(const MethodFrames& tracker, const DlibComparisonOptions& options);

struct VideoComparison {
  std::string name;
  int frames = 0;
  std::vector<int64_t> frame_numbers;  // 300VW numbers of the frames compared
  // The trackers in the order given, then their smoothed copies (per tracker, per variant), then dlib, then
  // the extra dlib predictors.
  std::vector<MethodFrames> methods;
};

// A further dlib shape predictor run per frame beside the shipped one (its own column, e.g. one trained
// without the benchmark's hold-out: fitting/shape_predictor_training.h), with the same Haar-box procedure.
struct DlibPredictorUnderTest {
  std::string name;
  const LandmarkDetector* predictor = nullptr;
};

struct TrackerUnderTest {
  std::string name;
  // A fresh tracker for a video (a new person); gets the video folder (for annotation initializers).
  std::function<std::unique_ptr<FaceTracker>(const std::filesystem::path& video_root)> make;
};

// Runs every tracker and dlib's detector (Haar box, else the previous dlib landmarks' box, as in
// ../shared/NOTES.md) on every frame of each video folder (imgs/ or vid.avi, with annot/), one video at
// a time, the methods one after the other on each frame. The "dlib" column uses `dlib` (options.run_dlib);
// each of `extra_dlib` adds a column of its name after it, from the same Haar box of the frame (detected
// once) or, without one, its own previous landmarks' box; the Haar time counts in every dlib column.
std::vector<VideoComparison> CompareWithDlib(const std::vector<std::filesystem::path>& videos,
                                             const std::vector<TrackerUnderTest>& trackers,
                                             const LandmarkDetector& dlib, const DlibComparisonOptions& options = {},
                                             const std::vector<DlibPredictorUnderTest>& extra_dlib = {});
// The methods pooled over all videos (frames concatenated in video order).
std::vector<MethodFrames> PoolComparison(const std::vector<VideoComparison>& videos);
// Markdown: the pooled table (66 and 68 points), the lost-flag table, then one row per video and method.
std::string FormatDlibComparison(const std::vector<VideoComparison>& videos, const DlibComparisonOptions& options = {});
// The pooled figures (and per video) for scripts.
nlohmann::json DlibComparisonJson(const std::vector<VideoComparison>& videos,
                                  const DlibComparisonOptions& options = {});
// One line per method, pooled (for scripts without a JSON parser): method,kind,frames,with_result,
// median_66,mean_66,failure_share_66,auc_66,median_68,mean_68,failure_share_68,auc_68,ms_per_frame,
// lost_precision,lost_recall,truly_off,flagged,reported_off_face,reinitializations (empty: undefined / dlib),
// shake_66,residual_jitter,lag_frames (trackers: behind the truth, LagAtLeastCost).
std::string PooledComparisonCsv(const std::vector<VideoComparison>& videos, const DlibComparisonOptions& options = {});
// video,frame, per method <name>_66,<name>_68 (empty: no result), per tracker <name>_state (t/i/r/l/n),
// <name>_confidence, <name>_spread, <name>_appearance (failure_detection.h; empty without a result).
void WriteDlibComparisonCsv(const std::filesystem::path& path, const std::vector<VideoComparison>& videos);

}  // namespace gombf
