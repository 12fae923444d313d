#include "gombf/fitting/initializer.h"

#include <spdlog/spdlog.h>

#include "gombf/core/error.h"
#include "gombf/core/stopwatch.h"

namespace gombf {

FaceInitializer::FaceInitializer(const LandmarkFitter& fitter, const LandmarkDetector& landmark_detector,
                                 FaceDetectorOptions detector_options)
    : FaceInitializer(fitter, landmark_detector, [&] {
        FaceSearchOptions search;
        search.detector = std::move(detector_options);
        return search;
      }()) {}

FaceInitializer::FaceInitializer(const LandmarkFitter& fitter, const LandmarkDetector& landmark_detector,
                                 FaceSearchOptions search_options)
    : fitter_(&fitter), landmark_detector_(&landmark_detector), search_(landmark_detector, std::move(search_options)) {}

std::optional<DetectedFace> FaceInitializer::Detect(const cv::Mat& image, const FaceSearchHint* hint) {
  std::optional<FoundFace> found = search_.Find(image, hint);
  if (!found) return std::nullopt;
  DetectedFace face;
  face.faces_found = found->faces_found;
  face.haar_box = found->box.BoundingBox();
  face.dlib_box = found->dlib_box;
  face.landmarks_px = found->landmarks_px;
  face.box = found->box;
  return face;
}

std::optional<FaceInitialization> FaceInitializer::TryInitialize(const cv::Mat& image, const PinholeCamera* camera,
                                                                 const Eigen::VectorXd* identity,
                                                                 const FaceSearchHint* hint) {
  auto detection = Detect(image, hint);
  if (!detection) return std::nullopt;
  const PinholeCamera used = camera ? *camera : PinholeCamera::Default(image.cols, image.rows);
  FaceInitialization init;
  init.detection = *detection;
  const Stopwatch fit_clock(CpuClock::kThread);
  init.fit = identity ? fitter_->FitWithIdentity(detection->landmarks_px, used, *identity)
                      : fitter_->Fit(detection->landmarks_px, used);
  spdlog::debug("initialisation: model fit {:.2f} ms CPU ({})", 1e3 * fit_clock.CpuSeconds(),
                identity ? "identity kept" : "identity fitted");
  return init;
}

FaceInitialization FaceInitializer::Initialize(const cv::Mat& image, const std::string& name_for_errors,
                                               const PinholeCamera* camera, const Eigen::VectorXd* identity) {
  auto init = TryInitialize(image, camera, identity);
  GOMBF_CHECK(init.has_value(), "no face found in {} (Haar cascade {}, min size {} px)", name_for_errors,
              search_.options().detector.cascade.string(), search_.options().detector.min_size_px);
  return std::move(*init);
}

}  // namespace gombf
