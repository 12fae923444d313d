// The motion vector P = [δ; θ; t; D] the tracker regresses per frame (paper Eq. 3, 9).
//   δ  expression blendshape weights, one per model expression (53 for ICT), in [0, 1]
//   θ  head rotation (yaw, pitch, roll) in radians, see rotation.h
//   t  translation of the model origin in the camera frame, centimetres
//   D  2D landmark displacements, 68 points × (x, y), pixels, added to the projected landmarks
// One contiguous vector with named views; the regression sees it flat, everything else by name.
#pragma once

#include <Eigen/Core>

#include <array>
#include <string_view>

#include "gombf/core/landmarks.h"
#include "gombf/geometry/rotation.h"

namespace gombf {

enum class Modality { kExpression = 0, kRotation = 1, kTranslation = 2, kDisplacement = 3 };
inline constexpr std::array<Modality, 4> kAllModalities = {Modality::kExpression, Modality::kRotation,
                                                           Modality::kTranslation, Modality::kDisplacement};
std::string_view ModalityName(Modality modality);

// Where each part sits in the flat vector, for a model with `num_expressions` blendshapes.
struct MotionLayout {
  int num_expressions = 0;

  int size() const { return num_expressions + 3 + 3 + 2 * kNumLandmarks; }
  int offset(Modality modality) const;
  int length(Modality modality) const;
};

class MotionVector {
 public:
  MotionVector() = default;
  explicit MotionVector(int num_expressions);  // all zeros
  MotionVector(int num_expressions, const Eigen::VectorXd& flat);

  MotionLayout layout() const { return {num_expressions_}; }
  int num_expressions() const { return num_expressions_; }

  auto expression() { return values_.segment(0, num_expressions_); }
  auto expression() const { return values_.segment(0, num_expressions_); }
  auto rotation() { return values_.segment<3>(num_expressions_); }
  auto rotation() const { return values_.segment<3>(num_expressions_); }
  EulerAngles euler() const { return EulerAngles::FromVector(rotation()); }
  Eigen::Matrix3d R_cam_from_model() const { return CameraFromModelRotation(euler()); }
  auto translation_cm() { return values_.segment<3>(num_expressions_ + 3); }
  auto translation_cm() const { return values_.segment<3>(num_expressions_ + 3); }
  Eigen::Map<Landmarks2D> displacement_px() { return Eigen::Map<Landmarks2D>(values_.data() + num_expressions_ + 6); }
  Eigen::Map<const Landmarks2D> displacement_px() const {
    return Eigen::Map<const Landmarks2D>(values_.data() + num_expressions_ + 6);
  }
  auto part(Modality modality) { return values_.segment(layout().offset(modality), layout().length(modality)); }
  auto part(Modality modality) const { return values_.segment(layout().offset(modality), layout().length(modality)); }

  const Eigen::VectorXd& flat() const { return values_; }
  Eigen::VectorXd& flat() { return values_; }
  bool AllFinite() const { return values_.allFinite(); }

 private:
  int num_expressions_ = 0;
  Eigen::VectorXd values_;
};

}  // namespace gombf
