#include "gombf/tracking/track_evaluation.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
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
    const auto it = std::find(truth.expression_names.begin(), truth.expression_names.end(), tracked.expression_names[j]);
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
      e.rotation_deg =
          Degrees(RotationAngleBetween(RotationFromDegrees(row.rotation_deg), RotationFromDegrees(t->second->rotation_deg)));
      e.translation_cm = (row.translation_cm - t->second->translation_cm).norm();
      double sum = 0;
      for (size_t j = 0; j < truth_column.size(); ++j) sum += std::abs(row.expression[j] - t->second->expression[truth_column[j]]);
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

std::vector<VideoComparison> CompareWithDlib(const std::vector<std::filesystem::path>& videos,
                                             const std::function<std::unique_ptr<FaceTracker>()>& make_tracker,
                                             const LandmarkDetector& dlib, int max_frames) {
  using Clock = std::chrono::steady_clock;
  std::vector<VideoComparison> results;
  FaceDetector detector;
  for (const auto& path : videos) {
    const VideoFolder folder = OpenVideoFolder(path);
    const auto truth = ReadFrameLandmarks(LandmarkFolder(folder));
    auto source = OpenVideoFolderFrames(folder);
    auto tracker = make_tracker();
    VideoComparison v;
    v.name = folder.name;
    double tracker_seconds = 0, dlib_seconds = 0;
    std::optional<Landmarks2D> previous_dlib;
    Frame frame;
    while ((max_frames < 0 || v.frames < max_frames) && source->Next(frame)) {
      const int64_t number = FrameNumber(frame);
      const auto t = truth.find(number);
      GOMBF_CHECK(t != truth.end(), "{}: frame {} has no annotation", folder.root.string(), number);
      ++v.frames;
      const auto tracker_start = Clock::now();
      const FrameResult result = tracker->Track(frame.image_bgr, frame.timestamp_ms);
      const auto dlib_start = Clock::now();
      cv::Mat grey;
      cv::cvtColor(frame.image_bgr, grey, cv::COLOR_BGR2GRAY);
      std::optional<cv::Rect2d> box;
      if (auto haar = detector.DetectLargest(grey))
        box = DlibBoxFromHaarBox(cv::Rect2d(*haar));
      else if (previous_dlib)
        box = DlibBoxFromLandmarks(*previous_dlib);
      std::optional<Landmarks2D> dlib_landmarks;
      if (box) dlib_landmarks = dlib.Detect(grey, *box);
      const auto dlib_end = Clock::now();
      tracker_seconds += std::chrono::duration<double>(dlib_start - tracker_start).count();
      dlib_seconds += std::chrono::duration<double>(dlib_end - dlib_start).count();
      previous_dlib = dlib_landmarks;
      const double inf = std::numeric_limits<double>::infinity();
      v.tracker_errors.push_back(result.success ? NormalizedLandmarkError(result.landmarks_px, t->second) : inf);
      v.dlib_errors.push_back(dlib_landmarks ? NormalizedLandmarkError(*dlib_landmarks, t->second) : inf);
      v.tracker_tracked += result.success;
      v.dlib_found += dlib_landmarks.has_value();
    }
    auto stats = [](const std::vector<double>& errors, double& mean, double& median, double& failures) {
      std::vector<double> finite;
      int failed = 0;
      for (double e : errors) {
        if (std::isfinite(e)) finite.push_back(e);
        failed += !(e <= kFailureThreshold);
      }
      mean = Mean(finite);
      median = Median(finite);
      failures = errors.empty() ? 0 : static_cast<double>(failed) / errors.size();
    };
    stats(v.tracker_errors, v.tracker_mean, v.tracker_median, v.tracker_failure_share);
    stats(v.dlib_errors, v.dlib_mean, v.dlib_median, v.dlib_failure_share);
    v.tracker_ms_per_frame = v.frames ? 1000.0 * tracker_seconds / v.frames : 0;
    v.dlib_ms_per_frame = v.frames ? 1000.0 * dlib_seconds / v.frames : 0;
    results.push_back(std::move(v));
  }
  return results;
}

std::string FormatDlibComparison(const std::vector<VideoComparison>& videos) {
  std::string text =
      "| video | frames | tracker: tracked | mean | median | failures | ms/frame | dlib: found | mean | median | "
      "failures | ms/frame |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  VideoComparison all;
  double tracker_ms = 0, dlib_ms = 0;
  for (const auto& v : videos) {
    text += fmt::format("| {} | {} | {} | {:.4f} | {:.4f} | {:.1f}% | {:.2f} | {} | {:.4f} | {:.4f} | {:.1f}% | {:.2f} |\n",
                        v.name, v.frames, v.tracker_tracked, v.tracker_mean, v.tracker_median,
                        100 * v.tracker_failure_share, v.tracker_ms_per_frame, v.dlib_found, v.dlib_mean, v.dlib_median,
                        100 * v.dlib_failure_share, v.dlib_ms_per_frame);
    all.frames += v.frames;
    all.tracker_tracked += v.tracker_tracked;
    all.dlib_found += v.dlib_found;
    all.tracker_errors.insert(all.tracker_errors.end(), v.tracker_errors.begin(), v.tracker_errors.end());
    all.dlib_errors.insert(all.dlib_errors.end(), v.dlib_errors.begin(), v.dlib_errors.end());
    tracker_ms += v.tracker_ms_per_frame * v.frames;
    dlib_ms += v.dlib_ms_per_frame * v.frames;
  }
  auto pooled = [](const std::vector<double>& errors) {
    std::vector<double> finite;
    int failed = 0;
    for (double e : errors) {
      if (std::isfinite(e)) finite.push_back(e);
      failed += !(e <= kFailureThreshold);
    }
    return std::array<double, 3>{Mean(finite), Median(finite), errors.empty() ? 0.0 : double(failed) / errors.size()};
  };
  const auto t = pooled(all.tracker_errors), d = pooled(all.dlib_errors);
  text += fmt::format("| **all** | {} | {} | {:.4f} | {:.4f} | {:.1f}% | {:.2f} | {} | {:.4f} | {:.4f} | {:.1f}% | {:.2f} |\n",
                      all.frames, all.tracker_tracked, t[0], t[1], 100 * t[2], all.frames ? tracker_ms / all.frames : 0,
                      all.dlib_found, d[0], d[1], 100 * d[2], all.frames ? dlib_ms / all.frames : 0);
  return text;
}

void WriteDlibComparisonCsv(const std::filesystem::path& path, const std::vector<VideoComparison>& videos) {
  std::string text = "video,frame,tracker_error,dlib_error\n";
  auto field = [](double e) { return std::isfinite(e) ? fmt::format("{:.5f}", e) : std::string(); };
  for (const auto& v : videos)
    for (size_t f = 0; f < v.tracker_errors.size(); ++f)
      text += fmt::format("{},{},{},{}\n", v.name, f + 1, field(v.tracker_errors[f]), field(v.dlib_errors[f]));
  WriteTextFileAtomically(path, text);
}

}  // namespace gombf
