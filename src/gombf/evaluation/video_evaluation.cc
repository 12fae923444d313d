#include "gombf/evaluation/video_evaluation.h"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <set>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/markdown_table.h"
#include "gombf/evaluation/plots.h"
#include "gombf/io/video_folder.h"

namespace gombf {

namespace {

// The prediction folder that corresponds to a ground-truth video.
std::filesystem::path PredictionVideoFolder(const std::filesystem::path& predictions, const VideoFolder& truth,
                                            bool single_truth_video) {
  // One ground-truth video and a prediction root that is itself a video folder: they correspond.
  if (single_truth_video && IsVideoFolder(predictions) && !std::filesystem::is_directory(predictions / truth.name))
    return predictions;
  return predictions / truth.name;
}

std::string CsvNumber(double value) {
  if (std::isnan(value)) return "";
  if (std::isinf(value)) return "inf";
  return fmt::format("{}", value);
}

std::string SummaryRow(const std::string& method, const std::string& video, const ErrorStatistics& s66,
                       const ErrorStatistics& s68) {
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", method, video, s66.frames, s66.missing,
                     CsvNumber(s66.mean), CsvNumber(s66.median), CsvNumber(s66.auc), CsvNumber(s66.failure_share),
                     CsvNumber(s68.mean), CsvNumber(s68.median), CsvNumber(s68.auc), CsvNumber(s68.failure_share));
}

// The columns of StatsRow, the first one named `label` (method or video).
std::vector<std::string> StatsHeader(const std::string& label, double threshold) {
  return {label, "frames", "missing", "mean", "median", fmt::format("AUC@{}", threshold), "failures"};
}

std::vector<std::string> StatsRow(const std::string& label, const ErrorStatistics& s) {
  return {label,
          std::to_string(s.frames),
          std::to_string(s.missing),
          FormatValue(s.mean),
          FormatValue(s.median),
          FormatValue(s.auc),
          fmt::format("{:.1f}%", 100.0 * s.failure_share)};
}

}  // namespace

std::vector<double> MethodEvaluation::Errors66() const {
  std::vector<double> errors;
  for (const auto& frame : frames) errors.push_back(frame.error.error_66);
  return errors;
}

std::vector<double> MethodEvaluation::Errors68() const {
  std::vector<double> errors;
  for (const auto& frame : frames) errors.push_back(frame.error.error_68);
  return errors;
}

namespace {
// "3 (12, 40-45)": the count and the first runs of consecutive numbers.
std::string FrameList(const std::vector<int64_t>& frames) {
  if (frames.empty()) return "none";
  std::string runs;
  constexpr int kRunsShown = 4;
  int shown = 0;
  for (size_t i = 0; i < frames.size() && shown < kRunsShown; ++shown) {
    size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    runs += (shown ? ", " : "") + (j == i ? fmt::format("{}", frames[i]) : fmt::format("{}-{}", frames[i], frames[j]));
    i = j + 1;
    if (shown + 1 == kRunsShown && i < frames.size()) runs += ", …";
  }
  return fmt::format("{} ({})", frames.size(), runs);
}

// The shift s in [-kMaxShift, kMaxShift] under which the most predicted frames f have ground truth at
// f + s, when it matches more than no shift and at least 90% of the predictions.
int64_t LikelyFrameShift(const std::map<int64_t, Landmarks2D>& truth, const std::map<int64_t, Landmarks2D>& predicted) {
  constexpr int64_t kMaxShift = 10;
  auto matches = [&](int64_t shift) {
    size_t count = 0;
    for (const auto& [number, points] : predicted) count += truth.count(number + shift);
    return count;
  };
  const size_t unshifted = matches(0);
  int64_t best = 0;
  size_t best_count = unshifted;
  for (int64_t shift = -kMaxShift; shift <= kMaxShift; ++shift)
    if (shift != 0)
      if (const size_t count = matches(shift); count > best_count) best = shift, best_count = count;
  if (best == 0 || best_count <= unshifted || 10 * best_count < 9 * predicted.size()) return 0;
  return best;
}
}  // namespace

MethodEvaluation EvaluatePredictions(const std::filesystem::path& ground_truth,
                                     const std::filesystem::path& predictions, const std::string& name,
                                     double threshold) {
  GOMBF_CHECK(std::filesystem::is_directory(predictions), "{}: prediction folder does not exist", predictions.string());
  std::vector<VideoFolder> truth_videos;
  for (VideoFolder& video : ListVideoFolders(ground_truth))
    if (!video.annotations.empty()) truth_videos.push_back(std::move(video));
  GOMBF_CHECK(!truth_videos.empty(), "{}: no ground truth: no video folder with {}/ inside", ground_truth.string(),
              kAnnotationFolder);
  MethodEvaluation method;
  method.name = name;
  method.predictions = predictions;
  for (const VideoFolder& truth : truth_videos) {
    const auto truth_frames = ReadFrameLandmarks(truth.annotations);
    const auto folder = PredictionVideoFolder(predictions, truth, truth_videos.size() == 1);
    std::map<int64_t, Landmarks2D> predicted;
    if (std::filesystem::is_directory(folder) && IsVideoFolder(folder))
      predicted = ReadFrameLandmarks(LandmarkFolder(OpenVideoFolder(folder)));
    else
      ++method.missing_videos;
    std::vector<double> errors_66, errors_68;
    VideoEvaluation video{.video = truth.name};
    for (const auto& [number, truth_points] : truth_frames) {
      FrameEvaluation frame{.video = truth.name, .frame = number, .predicted = false, .error = MissingFrameError()};
      if (const auto it = predicted.find(number); it != predicted.end()) {
        frame.predicted = true;
        ++method.matched_frames;
        try {
          frame.error = ComputeFrameError(it->second, truth_points);
        } catch (const Error& e) {
          Fail("{} frame {}: {}", truth.annotations.string(), number, e.what());
        }
      }
      if (!frame.predicted) video.missing_frames.push_back(number);
      errors_66.push_back(frame.error.error_66);
      errors_68.push_back(frame.error.error_68);
      method.frames.push_back(frame);
    }
    for (const auto& [number, points] : predicted)
      if (!truth_frames.count(number)) video.extra_frames.push_back(number);
    method.unmatched_predictions += video.extra_frames.size();
    video.likely_shift = LikelyFrameShift(truth_frames, predicted);
    video.stats_66 = SummariseErrors(errors_66, threshold);
    video.stats_68 = SummariseErrors(errors_68, threshold);
    method.videos.push_back(std::move(video));
  }
  method.overall_66 = SummariseErrors(method.Errors66(), threshold);
  method.overall_68 = SummariseErrors(method.Errors68(), threshold);
  return method;
}

std::string DescribeFrameAlignment(const MethodEvaluation& method) {
  const size_t truth_frames = method.frames.size();
  if (method.matched_frames == truth_frames && method.unmatched_predictions == 0) return "";
  std::string text = fmt::format(
      "{}: predictions and ground truth do not line up: {} of {} ground-truth frames matched, {} missing (counted "
      "as failures), {} predicted frames without ground truth (ignored){}\n",
      method.name, method.matched_frames, truth_frames, truth_frames - method.matched_frames,
      method.unmatched_predictions,
      method.missing_videos ? fmt::format("; {} videos have no prediction folder", method.missing_videos) : "");
  constexpr size_t kVideosShown = 5;
  size_t shown = 0;
  for (const VideoEvaluation& video : method.videos) {
    if (video.missing_frames.empty() && video.extra_frames.empty()) continue;
    if (++shown > kVideosShown) {
      text += "  … (errors.csv lists every frame)\n";
      break;
    }
    text += fmt::format("  {}: missing {}; extra {}{}\n", video.video, FrameList(video.missing_frames),
                        FrameList(video.extra_frames),
                        video.likely_shift ? fmt::format("; the predictions look shifted: prediction frame f matches "
                                                         "ground-truth frame f{:+d} (numbered from another start?)",
                                                         video.likely_shift)
                                           : "");
  }
  return text;
}

std::string FormatEvaluationSummary(const std::vector<MethodEvaluation>& methods) {
  std::string text = fmt::format("{:<24} {:>8} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "method", "frames", "missing",
                                 "mean66", "median66", "AUC66", "fail66", "mean68");
  for (const auto& m : methods)
    text +=
        fmt::format("{:<24} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8.1f}% {:>9}\n", m.name, m.overall_66.frames,
                    m.overall_66.missing, FormatValue(m.overall_66.mean), FormatValue(m.overall_66.median),
                    FormatValue(m.overall_66.auc), 100.0 * m.overall_66.failure_share, FormatValue(m.overall_68.mean));
  return text;
}

void WriteEvaluationReport(const std::filesystem::path& out, const std::filesystem::path& ground_truth,
                           const std::vector<MethodEvaluation>& methods) {
  GOMBF_CHECK(!methods.empty(), "no methods to report");
  std::filesystem::create_directories(out);
  const double threshold = methods.front().overall_66.threshold;

  std::string errors_csv = "method,video,frame,predicted,error_66,error_68\n";
  for (const auto& m : methods)
    for (const auto& f : m.frames)
      errors_csv += fmt::format("{},{},{},{},{},{}\n", m.name, f.video, f.frame, f.predicted ? 1 : 0,
                                CsvNumber(f.error.error_66), CsvNumber(f.error.error_68));
  WriteTextFileAtomically(out / "errors.csv", errors_csv);

  std::string summary_csv =
      "method,video,frames,missing,mean_66,median_66,auc_66,failure_share_66,mean_68,median_68,auc_68,"
      "failure_share_68\n";
  for (const auto& m : methods) {
    summary_csv += SummaryRow(m.name, "ALL", m.overall_66, m.overall_68);
    for (const auto& v : m.videos) summary_csv += SummaryRow(m.name, v.video, v.stats_66, v.stats_68);
  }
  WriteTextFileAtomically(out / "summary.csv", summary_csv);

  std::vector<MethodErrors> ced_66, ced_68;
  for (const auto& m : methods) {
    ced_66.push_back({m.name, m.Errors66()});
    ced_68.push_back({m.name, m.Errors68()});
  }
  PlotCed(out / "ced.png", ced_66, "Cumulative error distribution (66 points)", threshold);
  PlotCed(out / "ced_68.png", ced_68, "Cumulative error distribution (68 points)", threshold);
  // Videos in the order of the first method (every method is evaluated on the same ground truth).
  std::vector<std::string> videos, names;
  for (const auto& v : methods.front().videos) videos.push_back(v.video);
  std::vector<std::vector<double>> means;
  for (const auto& m : methods) {
    names.push_back(m.name);
    std::vector<double> row;
    for (const auto& v : m.videos) row.push_back(v.stats_66.mean);
    means.push_back(row);
  }
  PlotPerVideo(out / "per_video.png", videos, names, means, "Mean error per video (66 points, predicted frames)",
               "mean normalised error");

  std::string report = "# Landmark evaluation\n\n";
  report += fmt::format(
      "Ground truth: `{}` ({} videos, {} annotated frames). Error: mean point-to-point distance / "
      "outer-eye-corner distance of the ground truth. Frames without a prediction count as "
      "failures (error +inf) in median, AUC and failure share, not in the mean. AUC is the area "
      "under the CED from 0 to {} divided by {}; failure: error > {}.\n\n",
      ground_truth.string(), videos.size(), methods.front().frames.size(), threshold, threshold, threshold);
  for (const auto& [label, pick] : {std::pair{"66 points", 66}, std::pair{"68 points", 68}}) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& m : methods) rows.push_back(StatsRow(m.name, pick == 66 ? m.overall_66 : m.overall_68));
    report += fmt::format("## Overall ({})\n\n", label) +
              MarkdownTable(StatsHeader("method", threshold), rows, MarkdownAlignment::kLeft) + "\n";
  }
  std::vector<std::vector<std::string>> predictions;
  for (const auto& m : methods)
    predictions.push_back({m.name, fmt::format("`{}`", m.predictions.string()), std::to_string(m.missing_videos),
                           std::to_string(m.unmatched_predictions)});
  report += "## Predictions\n\n" +
            MarkdownTable({"method", "folder", "videos without predictions", "predicted frames without ground truth"},
                          predictions, MarkdownAlignment::kLeft);
  for (const auto& m : methods)
    if (const std::string alignment = DescribeFrameAlignment(m); !alignment.empty())
      report += "\n```\n" + alignment + "```\n";
  report += "\n![CED, 66 points](ced.png)\n\n![CED, 68 points](ced_68.png)\n\n![Per video](per_video.png)\n\n";
  report += "## Per video (66 points)\n\n";
  for (const auto& m : methods) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& v : m.videos) rows.push_back(StatsRow(v.video, v.stats_66));
    report += fmt::format("### {}\n\n", m.name) +
              MarkdownTable(StatsHeader("video", threshold), rows, MarkdownAlignment::kLeft) + "\n";
  }
  report += "Per-frame errors: `errors.csv`; all statistics for both subsets: `summary.csv`.\n";
  WriteTextFileAtomically(out / "report.md", report);
}

}  // namespace gombf
