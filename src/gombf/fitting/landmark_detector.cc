#include "gombf/fitting/landmark_detector.h"

#include <dlib/image_processing/shape_predictor.h>
#include <dlib/opencv/cv_image.h>

#include <algorithm>
#include <cmath>
#include <variant>

#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"
#include "gombf/fitting/detail/dlib_conversions.h"
#include "gombf/fitting/detail/shape_predictor_cache.h"

namespace gombf {

std::filesystem::path DefaultShapePredictorPath() { return "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"; }

cv::Rect2d DlibBoxFromHaarBox(const cv::Rect2d& haar_box) {
  const double side = std::max(haar_box.width, haar_box.height) * kDlibFromHaarScale;
  const double cx = haar_box.x + 0.5 * haar_box.width;
  const double cy =
      haar_box.y + 0.5 * haar_box.height + kDlibFromHaarShiftY * std::max(haar_box.width, haar_box.height);
  return {cx - 0.5 * side, cy - 0.5 * side, side, side};
}

cv::Rect2d HaarBoxFromLandmarks(const Landmarks2D& landmarks_px) {
  const Eigen::Vector2d low = landmarks_px.rowwise().minCoeff();
  const Eigen::Vector2d high = landmarks_px.rowwise().maxCoeff();
  const double landmark_side = (high - low).maxCoeff();
  const double side = kHaarFromLandmarkBoxScale * landmark_side;
  const Eigen::Vector2d centre = 0.5 * (low + high) - Eigen::Vector2d(0, kHaarAboveLandmarkBoxCentre * landmark_side);
  return {centre.x() - 0.5 * side, centre.y() - 0.5 * side, side, side};
}

cv::Rect2d DlibBoxFromLandmarks(const Landmarks2D& landmarks_px) {
  return DlibBoxFromHaarBox(HaarBoxFromLandmarks(landmarks_px));
}

struct LandmarkDetector::Impl {
  detail::LoadedShapePredictor predictor;
};

LandmarkDetector::LandmarkDetector(const std::filesystem::path& model, Implementation implementation) {
  GOMBF_CHECK(std::filesystem::exists(model), "landmark detector: {} not found (Debian package libdlib-data)",
              model.string());
  CheckReadableFile(model, "dlib shape predictor");
  try {
    // Large predictors (Debian's is 99 MB, 0.7 s to decode) are kept decoded in the cache folder;
    // small ones decode in milliseconds and are not worth a cache file each.
    constexpr uintmax_t kSmallestCachedBytes = 16u << 20;
    const bool cached =
        implementation == Implementation::kCachedArrays && std::filesystem::file_size(model) >= kSmallestCachedBytes;
    impl_ = std::make_unique<Impl>(
        Impl{detail::LoadShapePredictor(model, cached ? detail::ShapePredictorCacheFile(model) : "")});
  } catch (const std::exception& e) {
    Fail("landmark detector: {} is not a dlib shape predictor: {}", model.string(), e.what());
  }
  const unsigned long parts =
      std::visit([](const auto& predictor) -> unsigned long { return predictor.num_parts(); }, impl_->predictor);
  GOMBF_CHECK(parts == kNumLandmarks, "landmark detector: {} predicts {} points, expected {}", model.string(), parts,
              kNumLandmarks);
}

LandmarkDetector::~LandmarkDetector() = default;
LandmarkDetector::LandmarkDetector(LandmarkDetector&&) noexcept = default;
LandmarkDetector& LandmarkDetector::operator=(LandmarkDetector&&) noexcept = default;

Landmarks2D LandmarkDetector::Detect(const cv::Mat& image, const cv::Rect2d& dlib_box) const {
  GOMBF_CHECK(!image.empty() && image.depth() == CV_8U && (image.channels() == 3 || image.channels() == 1),
              "landmark detector: expected an 8-bit BGR or grey image, got {} channels of depth {}", image.channels(),
              image.depth());
  GOMBF_CHECK(dlib_box.width > 1 && dlib_box.height > 1 && std::isfinite(dlib_box.x) && std::isfinite(dlib_box.y),
              "landmark detector: degenerate face box {}x{}", dlib_box.width, dlib_box.height);
  const dlib::rectangle box = detail::DlibRectangle(dlib_box);
  const auto predict = [&](const auto& view) {
    return std::visit([&](const auto& predictor) { return predictor(view, box); }, impl_->predictor);
  };
  // The views wrap the pixels, no copy.
  const dlib::full_object_detection shape = image.channels() == 3 ? predict(dlib::cv_image<dlib::bgr_pixel>(image))
                                                                  : predict(dlib::cv_image<unsigned char>(image));
  Landmarks2D landmarks;
  for (int i = 0; i < kNumLandmarks; ++i) landmarks.col(i) = detail::PtsFromDlibPart(shape.part(i));
  return landmarks;
}

}  // namespace gombf
