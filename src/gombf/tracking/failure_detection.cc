#include "gombf/tracking/failure_detection.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/geometry/rotation.h"

namespace gombf {

namespace {

// Points that move little with expression (eyebrows, nose, eyes: iBUG 18–48): the patch alignment
// uses only these, so an open mouth does not shrink the patch.
constexpr int kAlignFirst = 17;
constexpr int kAlignLast = 47;

// Least-squares similarity (Umeyama, no reflection) taking `from` onto `to`, as a 2×3 matrix.
Eigen::Matrix<double, 2, 3> SimilarityOnto(const Landmarks2D& from, const Landmarks2D& to) {
  const int n = kAlignLast - kAlignFirst + 1;
  const Eigen::Matrix2Xd a = from.middleCols(kAlignFirst, n);
  const Eigen::Matrix2Xd b = to.middleCols(kAlignFirst, n);
  const Eigen::Vector2d mean_a = a.rowwise().mean(), mean_b = b.rowwise().mean();
  const Eigen::Matrix2Xd ca = a.colwise() - mean_a, cb = b.colwise() - mean_b;
  // For 2D similarity: scale·R = [[p, −q], [q, p]] with p = Σ(a·b)/Σ|a|², q = Σ(a×b)/Σ|a|².
  const double norm = ca.squaredNorm();
  double p = 0, q = 0;
  for (int i = 0; i < n; ++i) {
    p += ca(0, i) * cb(0, i) + ca(1, i) * cb(1, i);
    q += ca(0, i) * cb(1, i) - ca(1, i) * cb(0, i);
  }
  p /= std::max(norm, 1e-12);
  q /= std::max(norm, 1e-12);
  Eigen::Matrix2d sr;
  sr << p, -q, q, p;
  Eigen::Matrix<double, 2, 3> m;
  m.leftCols<2>() = sr;
  m.col(2) = mean_b - sr * mean_a;
  return m;
}

}  // namespace

void FailureDetectionOptions::Validate() const {
  GOMBF_CHECK(spread_good >= 0 && spread_bad > spread_good,
              "failure detection: need 0 <= spread_good < spread_bad (got {}, {})", spread_good, spread_bad);
  GOMBF_CHECK(appearance_bad >= -1 && appearance_good > appearance_bad && appearance_good <= 1,
              "failure detection: need -1 <= appearance_bad < appearance_good <= 1 (got {}, {})", appearance_bad,
              appearance_good);
  GOMBF_CHECK(appearance_learning_frames >= 1, "failure detection: appearance_learning_frames must be >= 1 (got {})",
              appearance_learning_frames);
  GOMBF_CHECK(appearance_learning_min_score >= 0 && appearance_learning_min_score <= 1,
              "failure detection: appearance_learning_min_score must be in [0, 1] (got {})",
              appearance_learning_min_score);
  GOMBF_CHECK(patch_size >= 16 && patch_size <= 256, "failure detection: patch_size must be in [16, 256] (got {})",
              patch_size);
  GOMBF_CHECK(min_eye_distance_px > 0, "failure detection: min_eye_distance_px must be > 0 (got {})",
              min_eye_distance_px);
  GOMBF_CHECK(max_eye_distance_fraction > 0, "failure detection: max_eye_distance_fraction must be > 0 (got {})",
              max_eye_distance_fraction);
  GOMBF_CHECK(min_inside_fraction >= 0 && min_inside_fraction <= 1,
              "failure detection: min_inside_fraction must be in [0, 1] (got {})", min_inside_fraction);
  GOMBF_CHECK(max_abs_yaw_deg > 0 && max_abs_pitch_deg > 0, "failure detection: angle limits must be > 0");
}

double RampScore(double value, double bad, double good) {
  if (!std::isfinite(value)) return 0.0;
  const double score = (value - bad) / (good - bad);
  return std::clamp(score, 0.0, 1.0);
}

double StartSpread(std::span<const Landmarks2D> results) {
  if (results.size() < 2) return 0.0;
  Landmarks2D mean = Landmarks2D::Zero();
  for (const auto& r : results) mean += r;
  mean /= static_cast<double>(results.size());
  double sum_variance = 0;  // Σ over points of the per-point variance (x and y together)
  for (const auto& r : results) sum_variance += (r - mean).squaredNorm();
  sum_variance /= static_cast<double>(results.size());
  const double rms_std = std::sqrt(sum_variance / kNumLandmarks);
  const double eye = OuterEyeCornerDistance(mean);
  if (!(eye > 1e-9)) return std::numeric_limits<double>::infinity();
  return rms_std / eye;
}

std::string SanityProblem(const MotionVector& motion, const Landmarks2D& landmarks_px, int image_width,
                          int image_height, const FailureDetectionOptions& options) {
  if (!motion.AllFinite() || !landmarks_px.allFinite()) return "non-finite motion or landmarks";
  if (motion.translation_cm().z() <= 0) return "face behind the camera";
  const double yaw = Degrees(motion.rotation()[0]), pitch = Degrees(motion.rotation()[1]);
  if (std::abs(yaw) > options.max_abs_yaw_deg)
    return fmt::format("yaw {:.0f}° beyond ±{:.0f}°", yaw, options.max_abs_yaw_deg);
  if (std::abs(pitch) > options.max_abs_pitch_deg)
    return fmt::format("pitch {:.0f}° beyond ±{:.0f}°", pitch, options.max_abs_pitch_deg);
  const double eye = OuterEyeCornerDistance(landmarks_px);
  if (eye < options.min_eye_distance_px) return fmt::format("eye distance {:.1f} px too small", eye);
  if (eye > options.max_eye_distance_fraction * std::max(image_width, image_height))
    return fmt::format("eye distance {:.0f} px larger than the image allows", eye);
  int inside = 0;
  for (int i = 0; i < kNumLandmarks; ++i) {
    const double x = landmarks_px(0, i), y = landmarks_px(1, i);
    inside += x >= 0 && y >= 0 && x < image_width && y < image_height;
  }
  if (inside < options.min_inside_fraction * kNumLandmarks)
    return fmt::format("only {} of {} landmarks inside the image", inside, kNumLandmarks);
  return {};
}

AppearanceModel::AppearanceModel(const FailureDetectionOptions& options) : options_(options) { options_.Validate(); }

cv::Mat AppearanceModel::CanonicalPatch(const cv::Mat& grey, const Landmarks2D& landmarks_px) {
  GOMBF_CHECK(grey.type() == CV_8UC1 && !grey.empty(), "appearance model: needs a non-empty 8-bit grey image");
  const int size = options_.patch_size;
  if (!has_layout_) {
    // The first face seen, rotated upright (eye line horizontal) and scaled so the 68 points span 80%
    // of the patch, centred.
    const Eigen::Vector2d eye_vector = landmarks_px.col(kLeftEyeOuterCorner) - landmarks_px.col(kRightEyeOuterCorner);
    const double angle = std::atan2(eye_vector.y(), eye_vector.x());
    Eigen::Matrix2d upright;
    upright << std::cos(-angle), -std::sin(-angle), std::sin(-angle), std::cos(-angle);
    const Eigen::Vector2d centre = landmarks_px.rowwise().mean();
    Eigen::Matrix2Xd rotated = upright * (landmarks_px.colwise() - centre);
    const double extent = std::max(rotated.row(0).maxCoeff() - rotated.row(0).minCoeff(),
                                   rotated.row(1).maxCoeff() - rotated.row(1).minCoeff());
    GOMBF_CHECK(extent > 1e-6, "appearance model: degenerate landmarks");
    const Eigen::Vector2d box_centre(0.5 * (rotated.row(0).maxCoeff() + rotated.row(0).minCoeff()),
                                     0.5 * (rotated.row(1).maxCoeff() + rotated.row(1).minCoeff()));
    const double scale = 0.8 * size / extent;
    canonical_layout_ = ((rotated.colwise() - box_centre) * scale).array() + 0.5 * size;
    // Inner face: the hull of jaw line and eyebrows, pulled 10% toward its centre so that the jaw
    // line's background does not enter.
    const Eigen::Vector2d layout_centre = canonical_layout_.rowwise().mean();
    std::vector<cv::Point> outline;
    for (int i = 0; i <= 26; ++i) {
      const Eigen::Vector2d p = layout_centre + 0.9 * (canonical_layout_.col(i) - layout_centre);
      outline.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
    }
    std::vector<cv::Point> hull;
    cv::convexHull(outline, hull);
    mask_ = cv::Mat::zeros(size, size, CV_8UC1);
    cv::fillConvexPoly(mask_, hull, cv::Scalar(255));
    has_layout_ = true;
  }
  const Eigen::Matrix<double, 2, 3> m = SimilarityOnto(landmarks_px, canonical_layout_);
  cv::Mat affine(2, 3, CV_64F);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) affine.at<double>(r, c) = m(r, c);
  cv::Mat warped;
  cv::warpAffine(grey, warped, affine, cv::Size(size, size), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat patch;
  warped.convertTo(patch, CV_32F);
  cv::GaussianBlur(patch, patch, cv::Size(3, 3), 0.8);
  cv::Scalar mean, stddev;
  cv::meanStdDev(patch, mean, stddev, mask_);
  patch -= mean[0];
  patch *= 1.0 / std::max(stddev[0], 1.0);  // a flat patch stays near zero instead of blowing up noise
  patch.setTo(0, mask_ == 0);
  return patch;
}

double AppearanceModel::Correlation(const cv::Mat& patch) const {
  if (!has_mean()) return 1.0;
  const double dot = patch.dot(mean_);
  const double norms = std::sqrt(patch.dot(patch) * mean_.dot(mean_));
  if (!(norms > 1e-12)) return 0.0;
  return dot / norms;
}

void AppearanceModel::Reset() {
  has_layout_ = false;
  mask_.release();
  sum_.release();
  mean_.release();
  learned_ = 0;
}

void AppearanceModel::Learn(const cv::Mat& patch) {
  if (!learning()) return;
  if (sum_.empty()) sum_ = cv::Mat::zeros(patch.size(), CV_32F);
  sum_ += patch;
  ++learned_;
  mean_ = sum_ / static_cast<double>(learned_);
}

void CombineConfidence(ConfidenceParts& parts, const FailureDetectionOptions& options) {
  parts.spread_score = RampScore(parts.spread, options.spread_bad, options.spread_good);
  parts.appearance_score =
      parts.appearance_known ? RampScore(parts.appearance_ncc, options.appearance_bad, options.appearance_good) : 1.0;
  parts.confidence = parts.sane ? std::min(parts.spread_score, parts.appearance_score) : 0.0;
}

}  // namespace gombf
