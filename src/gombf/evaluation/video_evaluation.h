// Landmark accuracy of predictions over 300VW-layout folders (what `gombf eval` runs).
//
// Ground truth: a video folder with annot/NNNNNN.pts, or a folder of such video folders. Predictions
// mirror it: a folder of video folders with the same names (or, for a single ground-truth video, the
// video folder itself), each holding annot/ or landmarks/ with NNNNNN.pts. Every ground-truth frame
// is evaluated; a frame the method has no .pts for counts as a failure (error +inf, see metrics.h).
// Predicted frames without ground truth are ignored and counted.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "gombf/evaluation/metrics.h"

namespace gombf {

struct FrameEvaluation {
  std::string video;
  int64_t frame = 0;  // 300VW frame number
  bool predicted = false;
  FrameError error;
};

struct VideoEvaluation {
  std::string video;
  ErrorStatistics stats_66, stats_68;
  std::vector<int64_t> missing_frames;  // ground-truth frames without a prediction
  std::vector<int64_t> extra_frames;    // predicted frames without ground truth
  // When predictions and ground truth are offset (e.g. numbered from another start): the shift s such
  // that prediction frame f + s has ground truth for at least 90% of the predictions, more than s = 0; 0 if none.
  int64_t likely_shift = 0;
};

struct MethodEvaluation {
  std::string name;
  std::filesystem::path predictions;
  std::vector<FrameEvaluation> frames;  // by video (name order), then frame number
  std::vector<VideoEvaluation> videos;  // name order
  ErrorStatistics overall_66, overall_68;
  size_t missing_videos = 0;         // ground-truth videos without any prediction folder
  size_t unmatched_predictions = 0;  // predicted frames that have no ground truth
  size_t matched_frames = 0;         // ground-truth frames with a prediction
  std::vector<double> Errors66() const;
  std::vector<double> Errors68() const;
};

// Fails when the ground truth has no annotated frames, naming the folder.
MethodEvaluation EvaluatePredictions(const std::filesystem::path& ground_truth,
                                     const std::filesystem::path& predictions, const std::string& name,
                                     double threshold = kFailureThreshold);

// Writes into `out`:
//   report.md    overall and per-video tables (both subsets), missing-frame counts, the plots
//   errors.csv   method,video,frame,predicted,error_66,error_68 (inf for missing frames)
//   summary.csv  method,video,frames,missing,{mean,median,auc,failure_share}_{66,68}; video "ALL" is overall
//   ced.png, ced_68.png   CED curves (66 / 68 points) of every method up to the threshold
//   per_video.png         mean error (66 points, predicted frames) per video and method
void WriteEvaluationReport(const std::filesystem::path& out, const std::filesystem::path& ground_truth,
                           const std::vector<MethodEvaluation>& methods);

// How the method's frames line up with the ground truth, as lines for the terminal: matched, missing and
// extra counts, the first missing and extra frame numbers per video, a likely numbering shift. Empty
// when every ground-truth frame has a prediction and no prediction is extra.
std::string DescribeFrameAlignment(const MethodEvaluation& method);

// The overall table as plain text (for the terminal).
std::string FormatEvaluationSummary(const std::vector<MethodEvaluation>& methods);

}  // namespace gombf
