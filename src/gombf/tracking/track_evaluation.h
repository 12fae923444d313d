// Checking tracker output against ground truth:
//  * CompareWithGroundTruth: a `gombf track` folder against a synthetic video (`gombf synth video`:
//    annot/NNNNNN.pts + ground_truth.csv) — landmark error, rotation error (geodesic, degrees),
//    translation error (cm) and expression error (mean |δ − δ̂| over the model's expressions) per frame.
//  * CompareWithDlib: the tracker and dlib's detector (Haar box, or the previous frame's landmarks'
//    box when Haar finds nothing, as in ../shared/NOTES.md) on every frame of annotated videos (the
//    300VW layout, e.g. `gombf synth warp-video` pseudo-videos), in the same run: per-frame landmark
//    errors of both and a per-video table.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/model/face_model.h"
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
struct TrackingCsv {
  std::vector<std::string> expression_names;
  std::vector<TrackedRow> rows;
};
// Reads and validates a tracking.csv (header, column counts, numbers); errors name file and line.
TrackingCsv ReadTrackingCsv(const std::filesystem::path& path);

struct GroundTruthRow {
  int64_t frame = 0;
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_cm = Eigen::Vector3d::Zero();
  Eigen::VectorXd expression;
};
struct GroundTruthCsv {
  std::vector<std::string> expression_names;
  std::vector<GroundTruthRow> rows;
};
// `gombf synth video`'s ground_truth.csv.
GroundTruthCsv ReadGroundTruthCsv(const std::filesystem::path& path);

struct FrameErrors {
  int64_t frame = 0;
  bool tracked = false;
  double landmark_error = 0;   // 66-point error / outer-eye distance (core/landmarks.h)
  double rotation_deg = 0;     // geodesic angle between tracked and true head rotation
  double translation_cm = 0;   // |t − t̂|
  double expression_mae = 0;   // mean |δ_j − δ̂_j|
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

// Tracker against dlib on annotated videos.
struct VideoComparison {
  std::string name;
  int frames = 0;
  int tracker_tracked = 0;        // frames with success = 1
  int dlib_found = 0;             // frames where Haar (or the previous box) gave dlib a face
  double tracker_mean = 0, tracker_median = 0, tracker_failure_share = 0;
  double dlib_mean = 0, dlib_median = 0, dlib_failure_share = 0;
  double tracker_ms_per_frame = 0, dlib_ms_per_frame = 0;
  std::vector<double> tracker_errors, dlib_errors;  // per frame; untracked frames count as +inf
};

// Runs both on every frame of each video folder (imgs/ or vid.avi, with annot/). `make_tracker` builds a
// fresh tracker per video (a new person). Errors use the 66-point metric; a frame without a result
// counts as a failure (error +inf, excluded from the means, included in the failure share).
std::vector<VideoComparison> CompareWithDlib(const std::vector<std::filesystem::path>& videos,
                                             const std::function<std::unique_ptr<FaceTracker>()>& make_tracker,
                                             const LandmarkDetector& dlib, int max_frames = -1);
// Markdown table, one row per video and a mean row.
std::string FormatDlibComparison(const std::vector<VideoComparison>& videos);
void WriteDlibComparisonCsv(const std::filesystem::path& path, const std::vector<VideoComparison>& videos);

}  // namespace gombf
