#include "gombf/fitting/face_detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"

namespace gombf {

std::filesystem::path DefaultHaarCascadeDir() { return "/usr/share/opencv4/haarcascades"; }

ScopedOpenCvThreads::ScopedOpenCvThreads(int threads) {
  GOMBF_CHECK(threads >= 0, "OpenCV threads must be 0 (OpenCV's setting) or positive, got {}", threads);
  if (threads == 0) return;
  previous_ = cv::getNumThreads();
  changed_ = true;
  cv::setNumThreads(threads);
}

ScopedOpenCvThreads::~ScopedOpenCvThreads() {
  if (changed_) cv::setNumThreads(previous_);
}

std::filesystem::path FaceDetectorOptions::ResolvedCascade() const {
  GOMBF_CHECK(!cascade.empty(), "face detector: no cascade file given");
  std::filesystem::path path = cascade;
  if (!std::filesystem::exists(path) && !cascade.has_parent_path()) path = DefaultHaarCascadeDir() / cascade;
  GOMBF_CHECK(std::filesystem::exists(path),
              "face detector: cascade {} not found (as given, nor in {}; Debian package opencv-data)", cascade.string(),
              DefaultHaarCascadeDir().string());
  // A directory, a pipe or an unreadable file said "not a readable OpenCV cascade" (or hung, for a pipe).
  CheckReadableFile(path, "Haar cascade file");
  return path;
}

void FaceDetectorOptions::Validate() const {
  GOMBF_CHECK(std::isfinite(scale_factor) && scale_factor > 1.0 && scale_factor < 2.0,
              "face detector: scale factor {} must be in (1, 2)", scale_factor);
  GOMBF_CHECK(min_neighbors >= 0, "face detector: min neighbours {} must be >= 0", min_neighbors);
  GOMBF_CHECK(min_size_px >= 8, "face detector: min size {} px must be >= 8", min_size_px);
  ResolvedCascade();
}

FaceDetector::FaceDetector(FaceDetectorOptions options) : options_(std::move(options)) {
  options_.Validate();
  const std::filesystem::path file = options_.ResolvedCascade();
  GOMBF_CHECK(classifier_.load(file.string()) && !classifier_.empty(),
              "face detector: {} is not a readable OpenCV cascade", file.string());
}

std::vector<cv::Rect> FaceDetector::Detect(const cv::Mat& image) { return Detect(image, cv::Size(), cv::Size()); }

std::vector<cv::Rect> FaceDetector::Detect(const cv::Mat& image, cv::Size min_size, cv::Size max_size) {
  GOMBF_CHECK(!image.empty(), "face detector: empty image");
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else
    gray = image;
  if (options_.contrast != HaarContrast::kNone) {
    cv::Mat equalized;  // never in place: `gray` may share the caller's pixels
    if (options_.contrast == HaarContrast::kClahe) {
      cv::createCLAHE(2.0, cv::Size(8, 8))->apply(gray, equalized);
    } else {
      cv::equalizeHist(gray, equalized);
    }
    gray = equalized;
  }
  std::vector<cv::Rect> faces;
  min_size.width = std::max(min_size.width, options_.min_size_px);
  min_size.height = std::max(min_size.height, options_.min_size_px);
  classifier_.detectMultiScale(gray, faces, options_.scale_factor, options_.min_neighbors, 0, min_size, max_size);
  std::stable_sort(faces.begin(), faces.end(),
                   [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  return faces;
}

std::optional<cv::Rect> FaceDetector::DetectLargest(const cv::Mat& image) {
  auto faces = Detect(image);
  if (faces.empty()) return std::nullopt;
  return faces.front();
}

}  // namespace gombf
