#include "gombf/tracking/track_evaluation.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/markdown_table.h"
#include "gombf/core/progress.h"
#include "gombf/core/stopwatch.h"
#include "gombf/fitting/face_detector.h"
#include "gombf/geometry/rotation.h"
#include "gombf/io/video_folder.h"

namespace gombf {

namespace {

constexpr double kFailureThreshold = 0.08;

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (!fields.empty() && !fields.back().empty() && fields.back().back() == '\r') fields.back().pop_back();
  return fields;
}

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> line_numbers;
};

CsvTable ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  GOMBF_CHECK(in.good(), "{}: cannot open", path.string());
  CsvTable table;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    auto fields = SplitCsvLine(line);
    if (table.header.empty()) {
      table.header = std::move(fields);
      continue;
    }
    GOMBF_CHECK(fields.size() == table.header.size(), "{}:{}: {} fields, the header has {}", path.string(), number,
                fields.size(), table.header.size());
    table.rows.push_back(std::move(fields));
    table.line_numbers.push_back(number);
  }
  GOMBF_CHECK(!table.header.empty(), "{}: empty file", path.string());
  return table;
}

int Column(const CsvTable& table, const std::string& name, const std::filesystem::path& path) {
  const auto it = std::find(table.header.begin(), table.header.end(), name);
  GOMBF_CHECK(it != table.header.end(), "{}: no column '{}'", path.string(), name);
  return static_cast<int>(it - table.header.begin());
}

double Number(const std::string& text, const std::filesystem::path& path, int line, const std::string& column) {
  try {
    size_t used = 0;
    const double value = std::stod(text, &used);
    GOMBF_CHECK(used == text.size(), "");
    return value;
  } catch (...) {
    Fail("{}:{}: column '{}' is not a number: '{}'", path.string(), line, column, text);
  }
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double Mean(const std::vector<double>& values) {
  if (values.empty()) return 0;
  double sum = 0;
  for (double v : values) sum += v;
  return sum / values.size();
}

Eigen::Matrix3d RotationFromDegrees(const Eigen::Vector3d& deg) {
  return CameraFromModelRotation({Radians(deg[0]), Radians(deg[1]), Radians(deg[2])});
}

}  // namespace

TrackingCsv ReadTrackingCsv(const std::filesystem::path& path) {
  const CsvTable table = ReadCsv(path);
  const int frame = Column(table, "frame", path), success = Column(table, "success", path),
            confidence = Column(table, "confidence", path), yaw = Column(table, "yaw", path),
            tz = Column(table, "tz", path), x0 = Column(table, "x_0", path), y0 = Column(table, "y_0", path);
  GOMBF_CHECK(x0 > tz && y0 == x0 + kNumLandmarks && static_cast<int>(table.header.size()) == y0 + kNumLandmarks,
              "{}: columns are not laid out as tracking.csv (… tz, expressions, x_0..x_67, y_0..y_67)", path.string());
  TrackingCsv csv;
  csv.expression_names.assign(table.header.begin() + tz + 1, table.header.begin() + x0);
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const auto& f = table.rows[r];
    const int line = table.line_numbers[r];
    TrackedRow row;
    row.frame = static_cast<int64_t>(Number(f[frame], path, line, "frame"));
    row.success = f[success] == "1";
    if (!f[confidence].empty()) row.confidence = Number(f[confidence], path, line, "confidence");
    if (row.success) {
      for (int k = 0; k < 3; ++k) {
        row.rotation_deg[k] = Number(f[yaw + k], path, line, table.header[yaw + k]);
        row.translation_cm[k] = Number(f[yaw + 3 + k], path, line, table.header[yaw + 3 + k]);
      }
      row.expression.resize(x0 - tz - 1);
      for (int j = 0; j < row.expression.size(); ++j)
        row.expression[j] = Number(f[tz + 1 + j], path, line, table.header[tz + 1 + j]);
      for (int i = 0; i < kNumLandmarks; ++i) {
        row.landmarks_px(0, i) = Number(f[x0 + i], path, line, table.header[x0 + i]);
        row.landmarks_px(1, i) = Number(f[y0 + i], path, line, table.header[y0 + i]);
      }
    }
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

GroundTruthCsv ReadGroundTruthCsv(const std::filesystem::path& path) {
  const CsvTable table = ReadCsv(path);
  const int frame = Column(table, "frame", path), yaw = Column(table, "yaw_deg", path),
            tx = Column(table, "tx_cm", path), height = Column(table, "height", path);
  GroundTruthCsv csv;
  csv.expression_names.assign(table.header.begin() + height + 1, table.header.end());
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const auto& f = table.rows[r];
    const int line = table.line_numbers[r];
    GroundTruthRow row;
    row.frame = static_cast<int64_t>(Number(f[frame], path, line, "frame"));
    for (int k = 0; k < 3; ++k) {
      row.rotation_deg[k] = Number(f[yaw + k], path, line, table.header[yaw + k]);
      row.translation_cm[k] = Number(f[tx + k], path, line, table.header[tx + k]);
    }
    row.expression.resize(static_cast<int>(csv.expression_names.size()));
    for (int j = 0; j < row.expression.size(); ++j)
      row.expression[j] = Number(f[height + 1 + j], path, line, table.header[height + 1 + j]);
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

namespace {
ErrorSummary Summarise(const std::vector<FrameErrors>& frames) {
  ErrorSummary s;
  s.frames = static_cast<int>(frames.size());
  std::vector<double> landmark, rotation, translation, expression;
  int failures = 0;
  for (const auto& f : frames) {
    if (!f.tracked) {
      ++failures;
      continue;
    }
    ++s.tracked;
    landmark.push_back(f.landmark_error);
    rotation.push_back(f.rotation_deg);
    translation.push_back(f.translation_cm);
    expression.push_back(f.expression_mae);
    failures += f.landmark_error > kFailureThreshold;
  }
  s.landmark_mean = Mean(landmark);
  s.landmark_median = Median(landmark);
  s.rotation_mean_deg = Mean(rotation);
  s.rotation_median_deg = Median(rotation);
  s.translation_mean_cm = Mean(translation);
  s.expression_mae_mean = Mean(expression);
  s.failure_share = s.frames > 0 ? static_cast<double>(failures) / s.frames : 0;
  return s;
}
}  // namespace

GroundTruthComparison CompareWithGroundTruth(const std::filesystem::path& track_dir,
                                             const std::filesystem::path& video_dir) {
  const TrackingCsv tracked = ReadTrackingCsv(track_dir / "tracking.csv");
  const GroundTruthCsv truth = ReadGroundTruthCsv(video_dir / "ground_truth.csv");
  const auto annotations = ReadFrameLandmarks(video_dir / kAnnotationFolder);
  // Expression j of the tracker ↔ column map[j] of the ground truth, by ARKit name.
  std::vector<int> truth_column(tracked.expression_names.size());
  for (size_t j = 0; j < tracked.expression_names.size(); ++j) {
    const auto it =
        std::find(truth.expression_names.begin(), truth.expression_names.end(), tracked.expression_names[j]);
    GOMBF_CHECK(it != truth.expression_names.end(), "{}: expression '{}' of the tracking has no ground truth column",
                (video_dir / "ground_truth.csv").string(), tracked.expression_names[j]);
    truth_column[j] = static_cast<int>(it - truth.expression_names.begin());
  }
  std::map<int64_t, const GroundTruthRow*> truth_by_frame;
  for (const auto& row : truth.rows) truth_by_frame[row.frame] = &row;
  GroundTruthComparison comparison;
  for (const auto& row : tracked.rows) {
    const auto t = truth_by_frame.find(row.frame);
    const auto a = annotations.find(row.frame);
    GOMBF_CHECK(t != truth_by_frame.end() && a != annotations.end(), "{}: frame {} has no ground truth",
                video_dir.string(), row.frame);
    FrameErrors e;
    e.frame = row.frame;
    e.tracked = row.success;
    if (row.success) {
      e.landmark_error = NormalizedLandmarkError(row.landmarks_px, a->second);
      e.rotation_deg = Degrees(
          RotationAngleBetween(RotationFromDegrees(row.rotation_deg), RotationFromDegrees(t->second->rotation_deg)));
      e.translation_cm = (row.translation_cm - t->second->translation_cm).norm();
      double sum = 0;
      for (size_t j = 0; j < truth_column.size(); ++j)
        sum += std::abs(row.expression[j] - t->second->expression[truth_column[j]]);
      e.expression_mae = truth_column.empty() ? 0 : sum / truth_column.size();
    }
    comparison.frames.push_back(e);
  }
  comparison.summary = Summarise(comparison.frames);
  return comparison;
}

void WriteFrameErrorsCsv(const std::filesystem::path& path, const std::vector<FrameErrors>& frames) {
  std::string text = "frame,tracked,landmark_error,rotation_deg,translation_cm,expression_mae\n";
  for (const auto& f : frames) {
    if (f.tracked)
      text += fmt::format("{},1,{:.5f},{:.4f},{:.4f},{:.5f}\n", f.frame, f.landmark_error, f.rotation_deg,
                          f.translation_cm, f.expression_mae);
    else
      text += fmt::format("{},0,,,,\n", f.frame);
  }
  WriteTextFileAtomically(path, text);
}

std::string FormatErrorSummary(const ErrorSummary& s) {
  return fmt::format(
      "frames {}, tracked {} ({:.1f}%)\n"
      "landmark error (66 points / outer-eye distance): mean {:.4f}, median {:.4f}; failures (> 0.08 or lost) {:.1f}%\n"
      "rotation error: mean {:.2f}°, median {:.2f}°; translation error: mean {:.2f} cm; expression MAE: {:.4f}\n",
      s.frames, s.tracked, s.frames ? 100.0 * s.tracked / s.frames : 0.0, s.landmark_mean, s.landmark_median,
      100.0 * s.failure_share, s.rotation_mean_deg, s.rotation_median_deg, s.translation_mean_cm,
      s.expression_mae_mean);
}

ErrorFigures SummariseErrorList(const std::vector<double>& errors, double failure_threshold) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  ErrorFigures f;
  f.frames = static_cast<int>(errors.size());
  std::vector<double> finite;
  int failed = 0;
  double auc = 0;
  for (double e : errors) {
    if (std::isfinite(e)) finite.push_back(e);
    failed += !(e <= failure_threshold);
    // ∫₀ᵀ CED(e) de / T = mean over frames of max(0, 1 − e/T) (evaluation/metrics.h AreaUnderCed).
    auc += std::max(0.0, failure_threshold - e) / failure_threshold;
  }
  f.with_result = static_cast<int>(finite.size());
  if (errors.empty()) {
    f.mean = f.median = f.failure_share = f.auc = nan;
    return f;
  }
  f.mean = finite.empty() ? nan : Mean(finite);
  f.median = Median(errors);  // +inf for the frames without a result: they count as the worst
  f.failure_share = static_cast<double>(failed) / f.frames;
  f.auc = auc / f.frames;
  return f;
}

void MethodFrames::Append(const MethodFrames& other) {
  errors_66.insert(errors_66.end(), other.errors_66.begin(), other.errors_66.end());
  errors_68.insert(errors_68.end(), other.errors_68.begin(), other.errors_68.end());
  states.insert(states.end(), other.states.begin(), other.states.end());
  confidences.insert(confidences.end(), other.confidences.begin(), other.confidences.end());
  spreads.insert(spreads.end(), other.spreads.begin(), other.spreads.end());
  appearance_nccs.insert(appearance_nccs.end(), other.appearance_nccs.begin(), other.appearance_nccs.end());
  held_errors_66.insert(held_errors_66.end(), other.held_errors_66.begin(), other.held_errors_66.end());
  seconds += other.seconds;
  shake_66.insert(shake_66.end(), other.shake_66.begin(), other.shake_66.end());
  residual_jitter.insert(residual_jitter.end(), other.residual_jitter.begin(), other.residual_jitter.end());
  if (smoothed_from.empty()) smoothed_from = other.smoothed_from;
  lag_cost_sum.resize(std::max(lag_cost_sum.size(), other.lag_cost_sum.size()), 0.0);
  lag_cost_count.resize(std::max(lag_cost_count.size(), other.lag_cost_count.size()), 0.0);
  for (size_t k = 0; k < other.lag_cost_sum.size(); ++k) lag_cost_sum[k] += other.lag_cost_sum[k];
  for (size_t k = 0; k < other.lag_cost_count.size(); ++k) lag_cost_count[k] += other.lag_cost_count[k];
}

std::vector<double> SecondDifferences(const std::vector<double>& series) {
  std::vector<double> terms;
  for (size_t t = 1; t + 1 < series.size(); ++t)
    if (std::isfinite(series[t - 1]) && std::isfinite(series[t]) && std::isfinite(series[t + 1]))
      terms.push_back(std::abs(series[t - 1] - 2 * series[t] + series[t + 1]));
  return terms;
}

double LagAtLeastCost(const std::vector<double>& sum, const std::vector<double>& count) {
  std::vector<double> cost(sum.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < sum.size() && i < count.size(); ++i)
    if (count[i] > 0) cost[i] = sum[i] / count[i];
  if (cost.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t best = std::min_element(cost.begin(), cost.end()) - cost.begin();
  if (!std::isfinite(cost[best])) return std::numeric_limits<double>::quiet_NaN();
  double lag = static_cast<double>(best);
  if (best > 0 && best + 1 < cost.size() && std::isfinite(cost[best - 1]) && std::isfinite(cost[best + 1])) {
    // The vertex of the parabola through the minimum and its neighbours.
    const double a = cost[best - 1], b = cost[best], c = cost[best + 1];
    const double curvature = a - 2 * b + c;
    if (curvature > 0) lag += 0.5 * (a - c) / curvature;
  }
  return lag - kMaxLagFrames;
}

namespace {

// Fills `m`'s shake and residual jitter from one video's reported landmarks (nullopt: no result).
void AddSmoothness(MethodFrames& m, const std::vector<std::optional<Landmarks2D>>& reported,
                   const std::vector<const Landmarks2D*>& truth) {
  std::vector<double> errors(reported.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t t = 0; t < reported.size(); ++t)
    if (reported[t]) errors[t] = NormalizedLandmarkError(*reported[t], *truth[t]);
  for (double term : SecondDifferences(errors)) m.shake_66.push_back(term);
  const auto points = LandmarkIndices(LandmarkSubset::k66);
  for (size_t t = 1; t + 1 < reported.size(); ++t) {
    if (!reported[t - 1] || !reported[t] || !reported[t + 1]) continue;
    const Landmarks2D second =
        (*reported[t - 1] - *truth[t - 1]) - 2 * (*reported[t] - *truth[t]) + (*reported[t + 1] - *truth[t + 1]);
    double sum = 0;
    for (int i : points) sum += second.col(i).norm();
    m.residual_jitter.push_back(sum / points.size() / OuterEyeCornerDistance(*truth[t]));
  }
}

// Adds one video's lag costs (the reported centroid at t against the true one at t − k) to `m`.
void AddLagCost(MethodFrames& m, const std::vector<std::optional<Landmarks2D>>& reported,
                const std::vector<const Landmarks2D*>& truth) {
  m.lag_cost_sum.resize(2 * kMaxLagFrames + 1, 0.0);
  m.lag_cost_count.resize(2 * kMaxLagFrames + 1, 0.0);
  const int n = static_cast<int>(reported.size());
  for (int t = 0; t < n; ++t) {
    if (!reported[t]) continue;
    const Eigen::Vector2d centroid = reported[t]->rowwise().mean();
    for (int k = -kMaxLagFrames; k <= kMaxLagFrames; ++k) {
      if (t - k < 0 || t - k >= n) continue;
      // Over the outer-eye distance, so faces of every size weigh alike.
      const double eye = OuterEyeCornerDistance(*truth[t - k]);
      m.lag_cost_sum[k + kMaxLagFrames] += (centroid - truth[t - k]->rowwise().mean()).squaredNorm() / (eye * eye);
      m.lag_cost_count[k + kMaxLagFrames] += 1;
    }
  }
}

}  // namespace

void DlibComparisonOptions::Validate() const {
  GOMBF_CHECK(max_frames == -1 || max_frames >= 1, "track-vs-dlib: --max-frames must be −1 or at least 1, got {}",
              max_frames);
  GOMBF_CHECK(failure_threshold > 0, "track-vs-dlib: failure threshold {} must be positive", failure_threshold);
  GOMBF_CHECK(off_threshold > 0, "track-vs-dlib: --off-threshold {} must be positive", off_threshold);
  GOMBF_CHECK(off_face_threshold > 0, "track-vs-dlib: --off-face-threshold {} must be positive", off_face_threshold);
  GOMBF_CHECK(opencv_threads >= 0, "track-vs-dlib: --opencv-threads must be 0 (every core) or positive, got {}",
              opencv_threads);
}

LostFlagFigures EvaluateLostFlag(const MethodFrames& tracker, const DlibComparisonOptions& options) {
  LostFlagFigures f;
  const size_t n = tracker.states.size();
  GOMBF_CHECK(tracker.errors_66.size() == n && tracker.held_errors_66.size() == n,
              "lost flag: {} states, {} errors, {} held errors", n, tracker.errors_66.size(),
              tracker.held_errors_66.size());
  for (size_t i = 0; i < n; ++i) {
    const TrackerFrameState state = tracker.states[i];
    const bool success = state == TrackerFrameState::kTracked || state == TrackerFrameState::kInitialized ||
                         state == TrackerFrameState::kReinitialized;
    if (success && tracker.errors_66[i] > options.off_face_threshold) ++f.reported_off_face;
    f.reinitializations += state == TrackerFrameState::kReinitialized;
    bool flagged = false, off = false;
    if (state == TrackerFrameState::kTracked) {
      off = tracker.errors_66[i] > options.off_threshold;
    } else if (std::isfinite(tracker.held_errors_66[i])) {  // a decision frame
      flagged = true;
      off = tracker.held_errors_66[i] > options.off_threshold;
    } else {
      continue;
    }
    ++f.judged;
    f.truly_off += off;
    f.flagged += flagged;
    f.flagged_off += flagged && off;
  }
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  f.precision = f.flagged > 0 ? static_cast<double>(f.flagged_off) / f.flagged : nan;
  f.recall = f.truly_off > 0 ? static_cast<double>(f.flagged_off) / f.truly_off : nan;
  return f;
}

std::vector<VideoComparison> CompareWithDlib(const std::vector<std::filesystem::path>& videos,
                                             const std::vector<TrackerUnderTest>& trackers,
                                             const LandmarkDetector& dlib, const DlibComparisonOptions& options,
                                             const std::vector<DlibPredictorUnderTest>& extra_dlib) {
  options.Validate();
  const ScopedOpenCvThreads opencv_threads(options.opencv_threads);
  GOMBF_CHECK(!trackers.empty() || options.run_dlib || !extra_dlib.empty(),
              "track-vs-dlib: nothing to compare (no tracker, no dlib)");
  // The dlib columns in order: the shipped "dlib", then the extra predictors.
  std::vector<DlibPredictorUnderTest> dlib_columns;
  if (options.run_dlib) dlib_columns.push_back({"dlib", &dlib});
  for (const auto& extra : extra_dlib) {
    GOMBF_CHECK(extra.predictor != nullptr && !extra.name.empty(), "track-vs-dlib: extra dlib predictor without {}",
                extra.predictor ? "a name" : "a predictor");
    for (const auto& t : trackers) GOMBF_CHECK(t.name != extra.name, "track-vs-dlib: two methods named {}", extra.name);
    for (const auto& d : dlib_columns)
      GOMBF_CHECK(d.name != extra.name, "track-vs-dlib: two methods named {}", extra.name);
    dlib_columns.push_back(extra);
  }
  constexpr double inf = std::numeric_limits<double>::infinity();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<VideoComparison> results;
  FaceDetector detector(options.detector);
  Progress progress("track-vs-dlib videos", videos.size());
  for (const auto& path : videos) {
    const VideoFolder folder = OpenVideoFolder(path);
    const auto truth = ReadFrameLandmarks(LandmarkFolder(folder));
    auto source = OpenVideoFolderFrames(folder);
    VideoComparison v;
    v.name = folder.name;
    std::vector<std::unique_ptr<FaceTracker>> running;
    const size_t variants = options.smoothing.size();
    const size_t tracker_columns = trackers.size() * (1 + variants);
    std::vector<std::optional<Landmarks2D>> last_reported(tracker_columns);
    // Every method's landmarks per frame (nullopt: no result) and the truth, for the smoothness figures.
    std::vector<std::vector<std::optional<Landmarks2D>>> reported;
    std::vector<const Landmarks2D*> truth_per_frame;
    for (const auto& t : trackers) {
      running.push_back(t.make(folder.root));
      MethodFrames m;
      m.name = t.name;
      m.is_tracker = true;
      v.methods.push_back(std::move(m));
    }
    // Column trackers.size() + k·variants + s: tracker k smoothed with variant s (OutputSmoother on its
    // results; the tracker never sees it).
    std::vector<OutputSmoother> smoothers;
    for (size_t k = 0; k < trackers.size(); ++k)
      for (const auto& variant : options.smoothing) {
        smoothers.emplace_back(variant.options);
        MethodFrames m;
        m.name = trackers[k].name + "+" + variant.name;
        m.is_tracker = true;
        m.smoothed_from = trackers[k].name;
        v.methods.push_back(std::move(m));
      }
    for (const auto& column : dlib_columns) {
      MethodFrames m;
      m.name = column.name;
      v.methods.push_back(std::move(m));
    }
    std::vector<std::optional<Landmarks2D>> previous_dlib(dlib_columns.size());
    reported.resize(v.methods.size());
    Frame frame;
    while ((options.max_frames < 0 || v.frames < options.max_frames) && source->Next(frame)) {
      if (InterruptRequested()) break;
      const int64_t number = FrameNumber(frame);
      const auto t = truth.find(number);
      GOMBF_CHECK(t != truth.end(), "{}: frame {} has no annotation", folder.root.string(), number);
      ++v.frames;
      v.frame_numbers.push_back(number);
      truth_per_frame.push_back(&t->second);
      // One tracker column's bookkeeping for this frame's result.
      auto record = [&](size_t k, const FrameResult& result) {
        MethodFrames& m = v.methods[k];
        const bool had_result = last_reported[k].has_value();
        const bool was_success_before = !m.states.empty() && (m.states.back() == TrackerFrameState::kTracked ||
                                                              m.states.back() == TrackerFrameState::kInitialized ||
                                                              m.states.back() == TrackerFrameState::kReinitialized);
        TrackerFrameState state;
        if (result.success)
          state = result.source == ResultOrigin::kTracked ? TrackerFrameState::kTracked
                  : had_result                            ? TrackerFrameState::kReinitialized
                                                          : TrackerFrameState::kInitialized;
        else
          state = had_result ? TrackerFrameState::kLost : TrackerFrameState::kNotFound;
        // A decision frame: the estimate of the frame before was dropped here.
        const bool decision =
            state != TrackerFrameState::kTracked && state != TrackerFrameState::kInitialized && was_success_before;
        m.held_errors_66.push_back(decision ? NormalizedLandmarkError(*last_reported[k], t->second) : nan);
        m.states.push_back(state);
        m.confidences.push_back(result.success ? result.confidence : nan);
        m.spreads.push_back(result.success ? result.parts.spread : nan);
        m.appearance_nccs.push_back(result.success && result.parts.appearance_known ? result.parts.appearance_ncc
                                                                                    : nan);
        m.errors_66.push_back(result.success ? NormalizedLandmarkError(result.landmarks_px, t->second) : inf);
        m.errors_68.push_back(
            result.success ? NormalizedLandmarkError(result.landmarks_px, t->second, LandmarkSubset::k68) : inf);
        if (result.success) last_reported[k] = result.landmarks_px;
        reported[k].push_back(result.success ? std::optional<Landmarks2D>(result.landmarks_px) : std::nullopt);
      };
      for (size_t k = 0; k < trackers.size(); ++k) {
        const Stopwatch clock;
        const FrameResult result = running[k]->Track(frame.image_bgr, frame.timestamp_ms, number);
        const double track_seconds = clock.WallSeconds();
        v.methods[k].seconds += track_seconds;
        record(k, result);
        for (size_t s = 0; s < variants; ++s) {
          const size_t column = trackers.size() + k * variants + s;
          const Stopwatch smoothing_clock;
          const FrameResult smoothed = smoothers[k * variants + s].Apply(result, frame.timestamp_ms);
          // The smoothed column's time: the tracker's plus the filter's.
          v.methods[column].seconds += track_seconds + smoothing_clock.WallSeconds();
          record(column, smoothed);
        }
      }
      if (!dlib_columns.empty()) {
        // One Haar pass per frame serves every dlib column; its time counts in each.
        const Stopwatch haar_clock;
        cv::Mat grey;
        cv::cvtColor(frame.image_bgr, grey, cv::COLOR_BGR2GRAY);
        const std::optional<cv::Rect> haar = detector.DetectLargest(grey);
        const double haar_seconds = haar_clock.WallSeconds();
        for (size_t d = 0; d < dlib_columns.size(); ++d) {
          MethodFrames& m = v.methods[tracker_columns + d];
          const Stopwatch clock;
          std::optional<cv::Rect2d> box;
          if (haar)
            box = DlibBoxFromHaarBox(cv::Rect2d(*haar));
          else if (previous_dlib[d])
            box = DlibBoxFromLandmarks(*previous_dlib[d]);
          std::optional<Landmarks2D> dlib_landmarks;
          // dlib's previous points may have collapsed (it always answers, even off the face): a box of
          // a pixel or less is no face, not an error that ends the benchmark.
          if (box && box->width > 1 && box->height > 1) dlib_landmarks = dlib_columns[d].predictor->Detect(grey, *box);
          m.seconds += haar_seconds + clock.WallSeconds();
          previous_dlib[d] = dlib_landmarks;
          reported[tracker_columns + d].push_back(dlib_landmarks);
          m.errors_66.push_back(dlib_landmarks ? NormalizedLandmarkError(*dlib_landmarks, t->second) : inf);
          m.errors_68.push_back(
              dlib_landmarks ? NormalizedLandmarkError(*dlib_landmarks, t->second, LandmarkSubset::k68) : inf);
        }
      }
    }
    for (size_t k = 0; k < v.methods.size() && k < reported.size(); ++k)
      AddSmoothness(v.methods[k], reported[k], truth_per_frame);
    for (size_t k = 0; k < tracker_columns; ++k) AddLagCost(v.methods[k], reported[k], truth_per_frame);
    results.push_back(std::move(v));
    progress.Advance();
    if (InterruptRequested()) break;
  }
  progress.Finish();
  return results;
}

std::vector<MethodFrames> PoolComparison(const std::vector<VideoComparison>& videos) {
  std::vector<MethodFrames> pooled;
  for (const auto& v : videos) {
    if (pooled.empty())
      for (const auto& m : v.methods) {
        MethodFrames empty;
        empty.name = m.name;
        empty.is_tracker = m.is_tracker;
        pooled.push_back(std::move(empty));
      }
    GOMBF_CHECK(v.methods.size() == pooled.size(), "track-vs-dlib: video {} has {} methods, the first {}", v.name,
                v.methods.size(), pooled.size());
    for (size_t k = 0; k < pooled.size(); ++k) pooled[k].Append(v.methods[k]);
  }
  return pooled;
}

namespace {

std::string Figure(double value, const char* format = "{:.4f}") {
  if (std::isnan(value)) return "–";
  if (std::isinf(value)) return "∞";
  return fmt::format(fmt::runtime(format), value);
}
std::string Percent(double share) { return std::isnan(share) ? "–" : fmt::format("{:.1f}%", 100 * share); }

nlohmann::json FiguresJson(const ErrorFigures& f) {
  auto number = [](double v) -> nlohmann::json { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"frames", f.frames},
          {"with_result", f.with_result},
          {"mean", number(f.mean)},
          {"median", number(f.median)},
          {"failure_share", number(f.failure_share)},
          {"auc", number(f.auc)}};
}

double MeanOrNan(const std::vector<double>& values) {
  return values.empty() ? std::numeric_limits<double>::quiet_NaN() : Mean(values);
}

// A tracker column's lag behind the truth (frames); NaN for dlib (per frame: no lag).
double LagFrames(const MethodFrames& m) {
  return m.is_tracker ? LagAtLeastCost(m.lag_cost_sum, m.lag_cost_count) : std::numeric_limits<double>::quiet_NaN();
}

nlohmann::json MethodJson(const MethodFrames& m, const DlibComparisonOptions& options) {
  nlohmann::json j = {{"name", m.name},
                      {"kind", m.is_tracker ? "tracker" : "dlib"},
                      {"frames", m.errors_66.size()},
                      {"ms_per_frame", m.ms_per_frame()},
                      {"error_66", FiguresJson(SummariseErrorList(m.errors_66, options.failure_threshold))},
                      {"error_68", FiguresJson(SummariseErrorList(m.errors_68, options.failure_threshold))}};
  auto finite_or_null = [](double v) -> nlohmann::json {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  j["shake_66"] = finite_or_null(MeanOrNan(m.shake_66));
  j["residual_jitter"] = finite_or_null(MeanOrNan(m.residual_jitter));
  if (m.is_tracker) j["lag_frames"] = finite_or_null(LagFrames(m));
  if (!m.smoothed_from.empty()) j["smoothed_from"] = m.smoothed_from;
  if (m.is_tracker) {
    const LostFlagFigures f = EvaluateLostFlag(m, options);
    auto number = [](double v) -> nlohmann::json { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    j["lost_flag"] = {{"judged", f.judged},
                      {"truly_off", f.truly_off},
                      {"flagged", f.flagged},
                      {"flagged_off", f.flagged_off},
                      {"precision", number(f.precision)},
                      {"recall", number(f.recall)},
                      {"reported_off_face", f.reported_off_face},
                      {"reinitialisations", f.reinitializations}};
  }
  return j;
}

// The columns of ErrorRow, the first one named `label`.
std::vector<std::string> ErrorHeader(const std::string& label, const DlibComparisonOptions& options) {
  return {label,
          "frames",
          "with result",
          "median",
          "mean",
          "failures",
          fmt::format("AUC@{}", options.failure_threshold),
          "median (68)",
          "mean (68)",
          "failures (68)",
          "AUC (68)",
          "ms/frame"};
}

std::vector<std::string> ErrorRow(const std::string& label, const MethodFrames& m,
                                  const DlibComparisonOptions& options) {
  const ErrorFigures a = SummariseErrorList(m.errors_66, options.failure_threshold);
  const ErrorFigures b = SummariseErrorList(m.errors_68, options.failure_threshold);
  return {
      label,          std::to_string(a.frames), std::to_string(a.with_result), Figure(a.median),
      Figure(a.mean), Percent(a.failure_share), Figure(a.auc, "{:.3f}"),       Figure(b.median),
      Figure(b.mean), Percent(b.failure_share), Figure(b.auc, "{:.3f}"),       fmt::format("{:.2f}", m.ms_per_frame())};
}

}  // namespace

std::string FormatDlibComparison(const std::vector<VideoComparison>& videos, const DlibComparisonOptions& options) {
  const auto pooled = PoolComparison(videos);
  std::vector<std::vector<std::string>> pooled_rows;
  for (const auto& m : pooled) pooled_rows.push_back(ErrorRow(m.name, m, options));
  std::string text = fmt::format("## Pooled over {} videos\n\n", videos.size()) +
                     MarkdownTable(ErrorHeader("method", options), pooled_rows, MarkdownAlignment::kLeft);
  bool any_tracker = false;
  for (const auto& m : pooled) any_tracker |= m.is_tracker;
  if (any_tracker) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& m : pooled) {
      if (!m.is_tracker) continue;
      const LostFlagFigures f = EvaluateLostFlag(m, options);
      rows.push_back({m.name, std::to_string(f.judged), std::to_string(f.truly_off), std::to_string(f.flagged),
                      Figure(f.precision, "{:.3f}"), Figure(f.recall, "{:.3f}"), std::to_string(f.reinitializations),
                      std::to_string(f.reported_off_face)});
    }
    text +=
        fmt::format(
            "\n## Failure detection (truly off: error > {}; judged: tracked frames and the frames where the "
            "tracker dropped its estimate)\n\n",
            options.off_threshold) +
        MarkdownTable({"tracker", "judged", "truly off", "flagged lost", "precision", "recall", "re-initialisations",
                       fmt::format("reported tracked but off the face (> {})", options.off_face_threshold)},
                      rows, MarkdownAlignment::kLeft);
  }
  text +=
      "\n## Smoothness\n\nShake: mean |e(t−1) − 2e(t) + e(t+1)| of the 66-point error e over three frames in a row "
      "with results (within a video). Residual jitter: the mean over the 66 points of the same second difference of "
      "each landmark's offset from the truth, over the outer-eye distance. Lag (trackers): the shift k (frames, "
      "fractional) at which the reported landmark centroid at t is closest to the true centroid at t − k (mean "
      "squared distance over the outer-eye distance); a smoothed column's added lag is its lag minus its raw "
      "tracker's.\n\n";
  std::vector<std::vector<std::string>> smoothness;
  for (const auto& m : pooled)
    smoothness.push_back({m.name, Figure(MeanOrNan(m.shake_66), "{:.5f}"),
                          Figure(MeanOrNan(m.residual_jitter), "{:.5f}"),
                          m.is_tracker ? Figure(LagFrames(m), "{:.2f}") : std::string()});
  text += MarkdownTable({"method", "shake", "residual jitter", "lag behind the truth (frames)"}, smoothness,
                        MarkdownAlignment::kLeft);
  std::vector<std::vector<std::string>> per_video;
  for (const auto& v : videos)
    for (const auto& m : v.methods) per_video.push_back(ErrorRow(v.name + " / " + m.name, m, options));
  text +=
      "\n## Per video\n\n" + MarkdownTable(ErrorHeader("video / method", options), per_video, MarkdownAlignment::kLeft);
  return text;
}

nlohmann::json DlibComparisonJson(const std::vector<VideoComparison>& videos, const DlibComparisonOptions& options) {
  nlohmann::json j;
  j["videos"] = videos.size();
  int frames = 0;
  for (const auto& v : videos) frames += v.frames;
  j["frames"] = frames;
  j["failure_threshold"] = options.failure_threshold;
  j["off_threshold"] = options.off_threshold;
  j["off_face_threshold"] = options.off_face_threshold;
  j["pooled"] = nlohmann::json::array();
  for (const auto& m : PoolComparison(videos)) j["pooled"].push_back(MethodJson(m, options));
  j["per_video"] = nlohmann::json::array();
  for (const auto& v : videos) {
    nlohmann::json video = {{"name", v.name}, {"frames", v.frames}, {"methods", nlohmann::json::array()}};
    for (const auto& m : v.methods) video["methods"].push_back(MethodJson(m, options));
    j["per_video"].push_back(std::move(video));
  }
  return j;
}

std::string PooledComparisonCsv(const std::vector<VideoComparison>& videos, const DlibComparisonOptions& options) {
  auto number = [](double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string(); };
  std::string text =
      "method,kind,frames,with_result,median_66,mean_66,failure_share_66,auc_66,median_68,mean_68,failure_share_68,"
      "auc_68,ms_per_frame,lost_precision,lost_recall,truly_off,flagged,reported_off_face,reinitialisations,shake_66,"
      "residual_jitter,lag_frames\n";
  for (const auto& m : PoolComparison(videos)) {
    const ErrorFigures a = SummariseErrorList(m.errors_66, options.failure_threshold);
    const ErrorFigures b = SummariseErrorList(m.errors_68, options.failure_threshold);
    text +=
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{:.3f}", m.name, m.is_tracker ? "tracker" : "dlib", a.frames,
                    a.with_result, number(a.median), number(a.mean), number(a.failure_share), number(a.auc),
                    number(b.median), number(b.mean), number(b.failure_share), number(b.auc), m.ms_per_frame());
    if (m.is_tracker) {
      const LostFlagFigures f = EvaluateLostFlag(m, options);
      text += fmt::format(",{},{},{},{},{},{}", number(f.precision), number(f.recall), f.truly_off, f.flagged,
                          f.reported_off_face, f.reinitializations);
    } else {
      text += ",,,,,,";
    }
    text += fmt::format(",{},{},{}\n", number(MeanOrNan(m.shake_66)), number(MeanOrNan(m.residual_jitter)),
                        number(LagFrames(m)));
  }
  return text;
}

void WriteDlibComparisonCsv(const std::filesystem::path& path, const std::vector<VideoComparison>& videos) {
  std::string text = "video,frame";
  if (!videos.empty())
    for (const auto& m : videos.front().methods) {
      text += fmt::format(",{}_66,{}_68", m.name, m.name);
      if (m.is_tracker) text += fmt::format(",{0}_state,{0}_confidence,{0}_spread,{0}_appearance", m.name);
    }
  text += "\n";
  auto field = [](double e) { return std::isfinite(e) ? fmt::format("{:.5f}", e) : std::string(); };
  for (const auto& v : videos)
    for (int f = 0; f < v.frames; ++f) {
      text += fmt::format("{},{}", v.name, v.frame_numbers[f]);
      for (const auto& m : v.methods) {
        text += fmt::format(",{},{}", field(m.errors_66[f]), field(m.errors_68[f]));
        if (m.is_tracker)
          text += fmt::format(",{},{},{},{}", static_cast<char>(m.states[f]), field(m.confidences[f]),
                              field(m.spreads[f]), field(m.appearance_nccs[f]));
      }
      text += "\n";
    }
  WriteTextFileAtomically(path, text);
}

}  // namespace gombf
