#include "gombf/tracking/output_smoothing.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "gombf/core/error.h"
#include "gombf/geometry/rotation.h"

namespace gombf {

namespace {
constexpr double kMaxCutoffHz = 1000;
constexpr double kMaxBeta = 1e6;

// The axis·angle vector of a rotation (|v| ≤ π) and back.
Eigen::Vector3d LogMap(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd angle_axis(rotation);
  return angle_axis.angle() * angle_axis.axis();
}
Eigen::Matrix3d ExpMap(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}
}  // namespace

void OneEuroParameters::Validate(std::string_view channel) const {
  auto cutoff_ok = [](double hz) { return std::isfinite(hz) && hz > 0 && hz <= kMaxCutoffHz; };
  GOMBF_CHECK(cutoff_ok(min_cutoff_hz), "smoothing: {} min_cutoff {} Hz is not in (0, {}]", channel, min_cutoff_hz,
              kMaxCutoffHz);
  GOMBF_CHECK(std::isfinite(beta) && beta >= 0 && beta <= kMaxBeta, "smoothing: {} beta {} is not in [0, {:g}]",
              channel, beta, kMaxBeta);
  GOMBF_CHECK(cutoff_ok(derivative_cutoff_hz), "smoothing: {} d_cutoff {} Hz is not in (0, {}]", channel,
              derivative_cutoff_hz, kMaxCutoffHz);
}

nlohmann::json OneEuroParameters::ToJson() const {
  return {
      {"min_cutoff_hz", min_cutoff_hz}, {"beta", beta}, {"d_cutoff_hz", derivative_cutoff_hz}, {"predict", predict}};
}

double OneEuroAlpha(double cutoff_hz, double dt_seconds) {
  const double tau = 1.0 / (2 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt_seconds);
}

OneEuroFilter::OneEuroFilter(OneEuroParameters parameters, int group_size)
    : parameters_(parameters), group_size_(group_size) {
  parameters_.Validate("filter");
  GOMBF_CHECK(group_size >= 1, "OneEuroFilter: group size {} must be at least 1", group_size);
}

Eigen::VectorXd OneEuroFilter::Filter(const Eigen::VectorXd& x, double dt_seconds, double speed_unit) {
  GOMBF_CHECK(x.size() % group_size_ == 0, "OneEuroFilter: {} values are not groups of {}", x.size(), group_size_);
  GOMBF_CHECK(x.allFinite(), "OneEuroFilter: the sample is not finite");
  if (!has_state_ || x.size() != value_.size()) {
    GOMBF_CHECK(!has_state_, "OneEuroFilter: sample of {} values after {} (Reset before changing the size)", x.size(),
                value_.size());
    value_ = x;
    velocity_ = Eigen::VectorXd::Zero(x.size());
    has_state_ = true;
    return value_;
  }
  GOMBF_CHECK(std::isfinite(dt_seconds) && dt_seconds > 0, "OneEuroFilter: time step {} s must be positive",
              dt_seconds);
  GOMBF_CHECK(std::isfinite(speed_unit) && speed_unit > 0, "OneEuroFilter: speed unit {} must be positive", speed_unit);
  const double derivative_alpha = OneEuroAlpha(parameters_.derivative_cutoff_hz, dt_seconds);
  for (int g = 0; g < x.size(); g += group_size_) {
    auto value = value_.segment(g, group_size_);
    auto velocity = velocity_.segment(g, group_size_);
    if (parameters_.predict) {
      const Eigen::VectorXd prediction = value + velocity * dt_seconds;
      const Eigen::VectorXd surprise = x.segment(g, group_size_) - prediction;
      const double cutoff = parameters_.min_cutoff_hz + parameters_.beta * surprise.norm() / dt_seconds / speed_unit;
      const Eigen::VectorXd updated = prediction + OneEuroAlpha(cutoff, dt_seconds) * surprise;
      velocity += derivative_alpha * ((updated - value) / dt_seconds - velocity);
      value = updated;
      continue;
    }
    const Eigen::VectorXd step = x.segment(g, group_size_) - value;
    velocity += derivative_alpha * (step / dt_seconds - velocity);
    const double cutoff = parameters_.min_cutoff_hz + parameters_.beta * velocity.norm() / speed_unit;
    value += OneEuroAlpha(cutoff, dt_seconds) * step;
  }
  return value_;
}

LandmarkOneEuroFilter::LandmarkOneEuroFilter(OneEuroParameters shape, OneEuroParameters motion)
    : shape_(shape, 2), motion_(motion, 4) {}

void LandmarkOneEuroFilter::Reset() {
  shape_.Reset();
  motion_.Reset();
}

namespace {
// RMS distance of centred points from their centroid (at least 1e-9 px, so a degenerate face divides safely).
double RmsRadius(const Landmarks2D& centred) {
  return std::max(std::sqrt(centred.colwise().squaredNorm().mean()), 1e-9);
}
Eigen::Matrix2d PlaneRotation(double angle) { return Eigen::Rotation2Dd(angle).toRotationMatrix(); }
}  // namespace

Landmarks2D LandmarkOneEuroFilter::Filter(const Landmarks2D& points, double dt_seconds, double eye_distance_px) {
  GOMBF_CHECK(points.allFinite(), "LandmarkOneEuroFilter: the landmarks are not finite");
  GOMBF_CHECK(std::isfinite(eye_distance_px) && eye_distance_px > 0,
              "LandmarkOneEuroFilter: eye distance {} px must be positive", eye_distance_px);
  const Eigen::Vector2d centroid = points.rowwise().mean();
  const Landmarks2D centred = points.colwise() - centroid;
  const double scale = RmsRadius(centred);
  const bool first = !has_state();
  if (first) {
    reference_centred_ = centred;
    reference_scale_ = scale;
    previous_angle_ = 0;
  }
  // Procrustes angle from the reference to this frame, unwrapped to the nearest turn of the last one.
  const double cross = (reference_centred_.row(0).array() * centred.row(1).array() -
                        reference_centred_.row(1).array() * centred.row(0).array())
                           .sum();
  const double dot = (reference_centred_.array() * centred.array()).sum();
  double angle = std::atan2(cross, dot);
  angle = previous_angle_ + std::remainder(angle - previous_angle_, 2 * std::numbers::pi);
  previous_angle_ = angle;
  const double s0 = reference_scale_;
  const Landmarks2D shape = PlaneRotation(-angle) * centred * (s0 / scale);
  const Eigen::Vector4d motion(centroid.x(), centroid.y(), s0 * angle, s0 * std::log(scale / s0));
  // The shape is at the reference scale: its speed unit is the eye distance at that scale.
  const Eigen::VectorXd shape_out = shape_.Filter(Eigen::Map<const Eigen::VectorXd>(shape.data(), shape.size()),
                                                  dt_seconds, eye_distance_px * s0 / scale);
  const Eigen::VectorXd motion_out = motion_.Filter(motion, dt_seconds, eye_distance_px);
  if (first) return points;
  const Landmarks2D filtered_shape = Eigen::Map<const Landmarks2D>(shape_out.data());
  const double filtered_scale = s0 * std::exp(motion_out[3] / s0);
  return (PlaneRotation(motion_out[2] / s0) * filtered_shape * (filtered_scale / s0)).colwise() +
         Eigen::Vector2d(motion_out[0], motion_out[1]);
}

RotationOneEuroFilter::RotationOneEuroFilter(OneEuroParameters parameters) : parameters_(parameters) {
  parameters_.Validate("rotation filter");
}

Eigen::Matrix3d RotationOneEuroFilter::Filter(const Eigen::Matrix3d& rotation, double dt_seconds) {
  GOMBF_CHECK(rotation.allFinite(), "RotationOneEuroFilter: the rotation is not finite");
  if (!has_state_) {
    value_ = rotation;
    angular_velocity_.setZero();
    has_state_ = true;
    return value_;
  }
  GOMBF_CHECK(std::isfinite(dt_seconds) && dt_seconds > 0, "RotationOneEuroFilter: time step {} s must be positive",
              dt_seconds);
  const double derivative_alpha = OneEuroAlpha(parameters_.derivative_cutoff_hz, dt_seconds);
  Eigen::Matrix3d updated;
  if (parameters_.predict) {
    // The surprise: the step from the rotation predicted by the angular velocity to the sample.
    const Eigen::Matrix3d prediction = value_ * ExpMap(angular_velocity_ * dt_seconds);
    const Eigen::Vector3d surprise = LogMap(prediction.transpose() * rotation);
    const double cutoff = parameters_.min_cutoff_hz + parameters_.beta * surprise.norm() / dt_seconds;
    updated = prediction * ExpMap(OneEuroAlpha(cutoff, dt_seconds) * surprise);
    angular_velocity_ += derivative_alpha * (LogMap(value_.transpose() * updated) / dt_seconds - angular_velocity_);
  } else {
    // The step from the filtered rotation to the new sample, in the filtered rotation's own axes: the
    // shortest way round, so ±180° in any Euler angle is no discontinuity.
    const Eigen::Vector3d step = LogMap(value_.transpose() * rotation);
    angular_velocity_ += derivative_alpha * (step / dt_seconds - angular_velocity_);
    const double cutoff = parameters_.min_cutoff_hz + parameters_.beta * angular_velocity_.norm();
    updated = value_ * ExpMap(OneEuroAlpha(cutoff, dt_seconds) * step);
  }
  const Eigen::Matrix3d move = value_.transpose() * updated;
  // Re-orthonormalise against drift over long runs, and carry the velocity into the new axes.
  value_ = Eigen::Quaterniond(updated).normalized().toRotationMatrix();
  angular_velocity_ = move.transpose() * angular_velocity_;
  return value_;
}

void OutputSmoothingOptions::Validate() const {
  for (const SmoothingGroup& group : kSmoothingGroups) (this->*group.parameters).Validate(group.name);
}

nlohmann::json OutputSmoothingOptions::ToJson() const {
  nlohmann::json json = {{"filter", "one-euro"}};
  for (const SmoothingGroup& group : kSmoothingGroups)
    json[std::string(group.name)] = (this->*group.parameters).ToJson();
  return json;
}

namespace {
OutputSmoothingOptions Validated(OutputSmoothingOptions options) {
  options.Validate();
  return options;
}
}  // namespace

OutputSmoother::OutputSmoother(OutputSmoothingOptions options)
    : options_(Validated(options)),
      expression_(options_.expression, 1),
      translation_(options_.translation, 3),
      displacement_(options_.landmarks, 2),
      landmarks_(options_.landmarks, options_.face_motion),
      rotation_(options_.rotation) {}

void OutputSmoother::Reset() {
  has_state_ = false;
  expression_.Reset();
  translation_.Reset();
  landmarks_.Reset();
  displacement_.Reset();
  rotation_.Reset();
}

FrameResult OutputSmoother::Apply(const FrameResult& raw, double timestamp_ms) {
  if (!raw.success || raw.source == ResultOrigin::kInitialized) Reset();
  if (!raw.success) return raw;
  GOMBF_CHECK(std::isfinite(timestamp_ms), "smoothing: frame {}: timestamp {} ms is not finite", raw.frame_number,
              timestamp_ms);
  GOMBF_CHECK(raw.motion.AllFinite() && raw.landmarks_px.allFinite(), "smoothing: frame {}: the result is not finite",
              raw.frame_number);
  const double dt_seconds = (timestamp_ms - previous_timestamp_ms_) / 1000.0;
  if (has_state_) {
    GOMBF_CHECK(dt_seconds > 0,
                "smoothing: frame {}: timestamp {} ms is not after the previous frame's ({}, {} ms); timestamps must "
                "increase",
                raw.frame_number, timestamp_ms, previous_frame_, previous_timestamp_ms_);
    GOMBF_CHECK(raw.motion.num_expressions() == num_expressions_,
                "smoothing: frame {} has {} expressions, the frames before {}", raw.frame_number,
                raw.motion.num_expressions(), num_expressions_);
  }
  num_expressions_ = raw.motion.num_expressions();
  FrameResult out = raw;
  const double eye_distance_px = std::max(OuterEyeCornerDistance(raw.landmarks_px), 1.0);
  out.motion.expression() = expression_.Filter(raw.motion.expression(), dt_seconds);
  out.motion.translation_cm() = translation_.Filter(raw.motion.translation_cm(), dt_seconds);
  const Eigen::Matrix3d rotation = rotation_.Filter(RotationFromEuler(raw.motion.euler()), dt_seconds);
  out.motion.rotation() = EulerFromRotation(rotation).AsVector();
  out.landmarks_px = landmarks_.Filter(raw.landmarks_px, dt_seconds, eye_distance_px);
  const Eigen::VectorXd displacement =
      displacement_.Filter(Eigen::Map<const Eigen::VectorXd>(raw.motion.displacement_px().data(), 2 * kNumLandmarks),
                           dt_seconds, eye_distance_px);
  out.motion.displacement_px() = Eigen::Map<const Landmarks2D>(displacement.data());
  has_state_ = true;
  previous_timestamp_ms_ = timestamp_ms;
  previous_frame_ = raw.frame_number;
  return out;
}

}  // namespace gombf
