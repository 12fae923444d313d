// Viola–Jones face detection with OpenCV's Haar cascades (opencv-data), the paper's first-frame detector.
// Detection costs 35–45 ms on a 640×480 frame here: run it at (re-)initialization only.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "gombf/core/enum_names.h"

namespace gombf {

// Where Debian's opencv-data installs the cascades.
std::filesystem::path DefaultHaarCascadeDir();

enum class HaarContrast { kEqualize, kClahe, kNone };
inline constexpr std::array<EnumName<HaarContrast>, 3> kHaarContrastNames{
    {{HaarContrast::kEqualize, "equalize"}, {HaarContrast::kClahe, "clahe"}, {HaarContrast::kNone, "none"}}};

struct FaceDetectorOptions {
  // A file, or a bare name looked up in DefaultHaarCascadeDir(). alt2 found the most faces on the
  // shared HELEN/AFW crops (see the fitting notes for the per-cascade rates).
  std::filesystem::path cascade = "haarcascade_frontalface_alt2.xml";
  double scale_factor = 1.1;  // image pyramid step
  int min_neighbors = 3;      // overlapping detections needed to accept a face
  int min_size_px = 40;       // smallest face side searched
  // What the grey image gets before detection. Whole-image equalisation (the OpenCV samples') suits an
  // image that is mostly face, as the annotated crops `label --detect` reads are (CLAHE found fewer of
  // them: afw 289 → 277, helen 813 → 772). On a 640×480 frame it lets the background set the face's
  // contrast, so the face search of the trackers uses CLAHE, 8 × 8 tiles equalised on their own
  // (FaceSearchOptions::detector, docs/fitting.md "The Haar passes' contrast").
  HaarContrast contrast = HaarContrast::kEqualize;

  void Validate() const;
  // The cascade file this refers to (fails naming it when it does not exist).
  std::filesystem::path ResolvedCascade() const;
};

// OpenCV's worker threads (its parallel_for_, which the Haar cascades, resizes and warps use) while this
// object lives; `threads` 0 keeps OpenCV's setting. OpenCV's default is every core: a measurement that
// claims one core (track-vs-dlib, bench detect) sets 1 for both sides of its ratio.
class ScopedOpenCvThreads {
 public:
  explicit ScopedOpenCvThreads(int threads);
  ~ScopedOpenCvThreads();
  ScopedOpenCvThreads(const ScopedOpenCvThreads&) = delete;
  ScopedOpenCvThreads& operator=(const ScopedOpenCvThreads&) = delete;

 private:
  int previous_ = 0;
  bool changed_ = false;
};

// Not thread-safe (cv::CascadeClassifier keeps scratch state): one detector per thread.
class FaceDetector {
 public:
  explicit FaceDetector(FaceDetectorOptions options = {});
  const FaceDetectorOptions& options() const { return options_; }

  // All faces, largest first, in pixels of `image` (BGR or grey).
  std::vector<cv::Rect> Detect(const cv::Mat& image);
  // The same within a size range (max_size empty: no upper bound; min_size below the option: the option).
  std::vector<cv::Rect> Detect(const cv::Mat& image, cv::Size min_size, cv::Size max_size);
  // The largest face, if any.
  std::optional<cv::Rect> DetectLargest(const cv::Mat& image);

 private:
  FaceDetectorOptions options_;
  cv::CascadeClassifier classifier_;
};

}  // namespace gombf
