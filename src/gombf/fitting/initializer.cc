#include "gombf/fitting/initializer.h"

#include "gombf/core/error.h"

namespace gombf {

FaceInitializer::FaceInitializer(const LandmarkFitter& fitter, const LandmarkDetector& landmark_detector,
                                 FaceDetectorOptions detector_options)
    : fitter_(&fitter), landmark_detector_(&landmark_detector), face_detector_(std::move(detector_options)) {}

std::optional<DetectedFace> FaceInitializer::Detect(const cv::Mat& image) {
  const std::vector<cv::Rect> faces = face_detector_.Detect(image);
  if (faces.empty()) return std::nullopt;
  DetectedFace face;
  face.faces_found = static_cast<int>(faces.size());
  face.haar_box = faces.front();
  face.dlib_box = DlibBoxFromHaarBox(cv::Rect2d(face.haar_box));
  face.landmarks_px = landmark_detector_->Detect(image, face.dlib_box);
  return face;
}

std::optional<FaceInitialization> FaceInitializer::TryInitialize(const cv::Mat& image, const PinholeCamera* camera,
                                                                 const Eigen::VectorXd* identity) {
  auto detection = Detect(image);
  if (!detection) return std::nullopt;
  const PinholeCamera used = camera ? *camera : PinholeCamera::Default(image.cols, image.rows);
  FaceInitialization init;
  init.detection = *detection;
  init.fit = identity ? fitter_->FitWithIdentity(detection->landmarks_px, used, *identity)
                      : fitter_->Fit(detection->landmarks_px, used);
  return init;
}

FaceInitialization FaceInitializer::Initialize(const cv::Mat& image, const std::string& name_for_errors,
                                               const PinholeCamera* camera, const Eigen::VectorXd* identity) {
  auto init = TryInitialize(image, camera, identity);
  GOMBF_CHECK(init.has_value(), "no face found in {} (Haar cascade {}, min size {} px)", name_for_errors,
              face_detector_.options().cascade.string(), face_detector_.options().min_size_px);
  return std::move(*init);
}

}  // namespace gombf
