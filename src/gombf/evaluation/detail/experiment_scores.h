// How the experiments score a trained model and write it up: every test video tracked (a resumable
// stage in OUT/tracks/), the 66-point errors, the rotation and expression errors on the synthetic
// videos, the regression time per frame; the tables, plots and header every experiment's report.md
// shares.
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "gombf/evaluation/detail/experiment_preparation.h"
#include "gombf/evaluation/metrics.h"

namespace gombf::detail {

// Tracking results of one model on one test video.
struct VideoScore {
  std::string video;
  std::vector<double> errors;  // 66-point, +inf untracked
  ErrorStatistics stats;
  double rotation_mean_deg = std::numeric_limits<double>::quiet_NaN();  // synthetic videos only
  double expression_mae = std::numeric_limits<double>::quiet_NaN();
};

// … and on all of them.
struct ModelScore {
  std::string name;
  std::vector<VideoScore> videos;
  std::vector<double> all_errors;
  ErrorStatistics stats;
  double rotation_mean_deg = std::numeric_limits<double>::quiet_NaN();
  double expression_mae = std::numeric_limits<double>::quiet_NaN();
  // The per-frame regression (L cascades, mean, confidence).
  double ms_per_frame = std::numeric_limits<double>::quiet_NaN();
  // The training log's last validation error, when known.
  double validation_error = std::numeric_limits<double>::quiet_NaN();
  double training_seconds = std::numeric_limits<double>::quiet_NaN();
};

// A text that changes whenever the tracker file does (path, size, modification time), for the stamps.
std::string TrackerId(const std::filesystem::path& file);

// Tracks every test video with `tracker` (identified by `id` for the stamps) with L = `tracker_starts`
// and scores it; `name` is the display name (its file-safe form names OUT/tracks/NAME/).
ModelScore ScoreTracker(ExperimentContext& ctx, const std::string& name, const TrainedTracker& tracker,
                        const std::string& id, int tracker_starts);
// The same for a trained model, with its validation error and training time.
ModelScore ScoreTrainingRun(ExperimentContext& ctx, const TrainingRun& run, const std::string& name,
                            int tracker_starts);

// One row per model: frames, tracked share, mean / median error, AUC, failures, the synthetic videos'
// rotation and expression errors, ms per frame (and the validation error).
std::string ScoresTable(const std::vector<ModelScore>& scores, bool with_validation);
// One row per test video, one column per model: the mean error and the lost frames.
std::string PerVideoTable(const std::vector<ModelScore>& scores);
// OUT/ced.png and OUT/per_video.png of every model; returns the Markdown that shows them.
std::string ScorePlots(const std::filesystem::path& out, const std::vector<ModelScore>& scores,
                       const std::string& title);

// The report's title, command, data and set-up paragraphs.
std::string ReportHeader(const ExperimentContext& ctx, const std::string& title);

}  // namespace gombf::detail
