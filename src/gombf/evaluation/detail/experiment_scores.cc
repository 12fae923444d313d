#include "gombf/evaluation/detail/experiment_scores.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/markdown_table.h"
#include "gombf/evaluation/plots.h"
#include "gombf/tracking/track_evaluation.h"

namespace gombf::detail {

namespace fs = std::filesystem;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The sizes, the test videos and how they are scored, in words.
std::string SetupText(const ExperimentContext& ctx) {
  const ExperimentSizes& s = ctx.sizes;
  return fmt::format(
      "Size `{}`: training {} real images (spread over the labels) or {} per synthetic set; validation {} afw stills; "
      "T = {}, F = {}, M = {}, starts per image {} + {} + {} (expression, rotation, translation); tracking L = {}. "
      "Test videos: {} afw pseudo-videos × {} frames (`gombf synth warp-video`, exact landmarks) and {} synthetic "
      "ground-truth videos × {} frames (`gombf synth video`, held-out identities), {}×{}. Each video is initialised "
      "from its first frame's annotation (an oracle detector, so the comparison is between regressors); the tracker's "
      "failure detection stays on (a lost face is re-initialised from the annotation at most every 5 frames, and the "
      "frames in between count as failures). Error: mean distance over 66 points / outer-eye distance; failure: > "
      "0.08 or not tracked.\n\n",
      s.name, s.train_images, s.syn_images, s.validation_images, s.stages, s.depth, s.features, s.expression_starts,
      s.rotation_starts, s.translation_starts, s.tracker_starts, s.pseudo_videos, s.pseudo_frames, s.synth_videos,
      s.synth_frames, s.video_width, s.video_height);
}

}  // namespace

std::string TrackerId(const fs::path& file) {
  return fmt::format("{} {} {}", file.string(), fs::file_size(file),
                     fs::last_write_time(file).time_since_epoch().count());
}

ModelScore ScoreTracker(ExperimentContext& ctx, const std::string& name, const TrainedTracker& tracker,
                        const std::string& id, int tracker_starts) {
  ModelScore score;
  score.name = name;
  double ms_sum = 0;
  int ms_videos = 0;
  double rotation_sum = 0, expression_sum = 0;
  int synthetic_frames = 0;
  for (const fs::path& video : ctx.test_videos) {
    const std::string video_name = video.filename().string();
    std::string folder = name;  // a file-safe form of the display name
    for (char& c : folder)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '-';
    const fs::path dir = ctx.options.out / "tracks" / folder / video_name;
    ctx.local.Run("track " + name + " " + video_name, fmt::format("{} {} {}", id, tracker_starts, video.string()),
                  {dir / "tracking.csv", dir / "ms_per_frame.txt"}, [&] {
                    TrackVideoRequest request;
                    request.input = video;
                    request.out = dir;
                    request.initializer = InitializerKind::kAnnotation;
                    request.tracker.starts = tracker_starts;
                    request.tracker.threads = ctx.options.threads;
                    const TrackVideoResult result = TrackVideoStep(*ctx.resources, tracker, request);
                    WriteTextFileAtomically(dir / "ms_per_frame.txt",
                                            fmt::format("{}\n", result.summary.regression.ms_per_frame()));
                  });
    VideoScore v;
    v.video = video_name;
    if (fs::exists(video / "ground_truth.csv")) {
      const GroundTruthComparison comparison = CompareWithGroundTruth(dir, video);
      for (const FrameErrors& frame : comparison.frames) {
        v.errors.push_back(frame.tracked ? frame.landmark_error : kInf);
        if (frame.tracked) {
          rotation_sum += frame.rotation_deg;
          expression_sum += frame.expression_mae;
          ++synthetic_frames;
        }
      }
      v.rotation_mean_deg = comparison.summary.tracked ? comparison.summary.rotation_mean_deg : kNan;
      v.expression_mae = comparison.summary.tracked ? comparison.summary.expression_mae_mean : kNan;
    } else {
      v.errors = LandmarkErrorsAgainstAnnotation(video, dir);
    }
    v.stats = SummariseErrors(v.errors);
    score.all_errors.insert(score.all_errors.end(), v.errors.begin(), v.errors.end());
    const double ms = std::stod(ReadText(dir / "ms_per_frame.txt"));
    if (ms > 0) ms_sum += ms, ++ms_videos;
    score.videos.push_back(std::move(v));
  }
  score.stats = SummariseErrors(score.all_errors);
  score.ms_per_frame = ms_videos ? ms_sum / ms_videos : kNan;
  if (synthetic_frames) {
    score.rotation_mean_deg = rotation_sum / synthetic_frames;
    score.expression_mae = expression_sum / synthetic_frames;
  }
  return score;
}

ModelScore ScoreTrainingRun(ExperimentContext& ctx, const TrainingRun& run, const std::string& name,
                            int tracker_starts) {
  ModelScore score = ScoreTracker(ctx, name, run.tracker, TrackerId(ctx.options.out / "models" / (run.name + ".gmbf")),
                                  tracker_starts);
  if (!run.logs.empty() && run.logs.back().validation)
    score.validation_error = run.logs.back().validation->landmark_error_mean;
  score.training_seconds = run.seconds;
  return score;
}

std::string ScoresTable(const std::vector<ModelScore>& scores, bool with_validation) {
  std::vector<std::string> header = {"model",
                                     "frames",
                                     "tracked",
                                     "mean error",
                                     "median",
                                     "AUC@0.08",
                                     "failure share",
                                     "rotation err (°, synth)",
                                     "expression MAE (synth)",
                                     "ms / frame"};
  if (with_validation) header.insert(header.begin() + 1, "validation error (afw stills)");
  std::vector<std::vector<std::string>> rows;
  for (const ModelScore& s : scores) {
    std::vector<std::string> row = {
        s.name,
        std::to_string(s.stats.frames),
        FormatValue(1.0 - static_cast<double>(s.stats.missing) / std::max<size_t>(1, s.stats.frames), 3),
        FormatValue(s.stats.mean),
        FormatValue(s.stats.median),
        FormatValue(s.stats.auc, 3),
        FormatValue(s.stats.failure_share, 3),
        FormatValue(s.rotation_mean_deg, 2),
        FormatValue(s.expression_mae, 4),
        FormatValue(s.ms_per_frame, 2)};
    if (with_validation) row.insert(row.begin() + 1, FormatValue(s.validation_error));
    rows.push_back(row);
  }
  return MarkdownTable(header, rows);
}

std::string PerVideoTable(const std::vector<ModelScore>& scores) {
  std::vector<std::string> header = {"video"};
  for (const ModelScore& s : scores) header.push_back(s.name);
  std::vector<std::vector<std::string>> rows;
  for (size_t v = 0; v < scores.front().videos.size(); ++v) {
    std::vector<std::string> row = {scores.front().videos[v].video};
    for (const ModelScore& s : scores)
      row.push_back(FormatValue(s.videos[v].stats.mean) +
                    (s.videos[v].stats.missing ? fmt::format(" ({} lost)", s.videos[v].stats.missing) : ""));
    rows.push_back(row);
  }
  return MarkdownTable(header, rows);
}

std::string ScorePlots(const fs::path& out, const std::vector<ModelScore>& scores, const std::string& title) {
  std::vector<MethodErrors> ced;
  for (const ModelScore& s : scores) ced.push_back({s.name, s.all_errors});
  PlotCed(out / "ced.png", ced, "CED: " + title);
  std::vector<std::string> videos, methods;
  for (const VideoScore& v : scores.front().videos) videos.push_back(v.video);
  std::vector<std::vector<double>> values;
  for (const ModelScore& s : scores) {
    methods.push_back(s.name);
    std::vector<double> row;
    for (const VideoScore& v : s.videos) row.push_back(v.stats.mean);
    values.push_back(row);
  }
  bool any = false;
  for (const auto& row : values)
    for (double v : row) any |= std::isfinite(v);
  if (!any) return "![CED](ced.png)\n\nNo video had a tracked frame, so there is no per-video plot.\n\n";
  PlotPerVideo(out / "per_video.png", videos, methods, values, "mean landmark error per video: " + title,
               "mean error / outer-eye distance");
  return "![CED](ced.png)\n\n![per-video error](per_video.png)\n\n";
}

std::string ReportHeader(const ExperimentContext& ctx, const std::string& title) {
  return fmt::format(
             "# Experiment `{}`: {}\n\nCommand: `gombf experiment {} --size {}`. Labels: `{}` (training), `{}` "
             "(validation). Shared data: `{}`.\n\n",
             ctx.options.name, title, ctx.options.name, ctx.sizes.name, ctx.real_labels.string(),
             ctx.validation_labels.string(), ctx.shared.root().string()) +
         SetupText(ctx);
}

}  // namespace gombf::detail
