#include "gombf/tracking/landmark_calibration.h"

#include <cmath>

#include "gombf/core/error.h"

namespace gombf {

void LandmarkCalibrationOptions::Validate() const {
  GOMBF_CHECK(frames >= 0 && frames <= 100000, "tracker: --calibration-frames must be in [0, 100000] (got {})", frames);
  GOMBF_CHECK(std::isfinite(weight) && weight >= 0 && weight <= 1,
              "tracker: --calibration-weight must be in [0, 1] (got {})", weight);
  GOMBF_CHECK(std::isfinite(max_disagreement) && max_disagreement > 0,
              "tracker: calibration max disagreement must be > 0 outer-eye distances (got {})", max_disagreement);
}

LandmarkCalibration::LandmarkCalibration(const LandmarkCalibrationOptions& options) : options_(options) {
  options_.Validate();
}

bool LandmarkCalibration::Observe(const Landmarks2D& detected_px, const Landmarks2D& tracked_px,
                                  const Eigen::Matrix3d& R_cam_from_model, double depth_cm, double focal_length_px) {
  if (!collecting()) return false;
  ++attempts_;
  if (!detected_px.allFinite() || !tracked_px.allFinite() || !R_cam_from_model.allFinite() || !(depth_cm > 0) ||
      !(focal_length_px > 0))
    return false;
  if (NormalizedLandmarkError(detected_px, tracked_px, LandmarkSubset::k68) > options_.max_disagreement) return false;
  const double cm_per_px = depth_cm / focal_length_px;
  Landmarks3D in_camera_cm = Landmarks3D::Zero();
  in_camera_cm.topRows<2>() = (detected_px - tracked_px) * cm_per_px;
  sum_in_model_cm_ += R_cam_from_model.transpose() * in_camera_cm;
  ++count_;
  return true;
}

Landmarks3D LandmarkCalibration::offsets_in_model_cm() const {
  return count_ > 0 ? Landmarks3D(sum_in_model_cm_ / count_) : Landmarks3D::Zero();
}

Landmarks2D LandmarkCalibration::Correction(const Eigen::Matrix3d& R_cam_from_model, double depth_cm,
                                            double focal_length_px) const {
  if (!ready() || !(depth_cm > 0)) return Landmarks2D::Zero();
  const Landmarks3D in_camera_cm = R_cam_from_model * offsets_in_model_cm();
  return in_camera_cm.topRows<2>() * (options_.weight * focal_length_px / depth_cm);
}

void LandmarkCalibration::Reset() {
  sum_in_model_cm_.setZero();
  count_ = 0;
  attempts_ = 0;
}

}  // namespace gombf
