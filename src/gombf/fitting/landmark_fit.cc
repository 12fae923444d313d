#include "gombf/fitting/landmark_fit.h"

#include <Eigen/Geometry>
#include <LBFGSB.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <limits>
#include <optional>

#include "gombf/core/cpu_time.h"
#include "gombf/core/error.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/value_ranges.h"
#include "gombf/geometry/rotation.h"
#include "gombf/projection/contour.h"

namespace gombf {

namespace {

struct Pose {
  Eigen::Matrix3d R_cam_from_model = FrontalCameraFromModel();
  Eigen::Vector3d t_cm = Eigen::Vector3d::Zero();
};

// The subset's points of a selection, gathered from all sub-basis points (3×S) into 3×K.
Eigen::Matrix3Xd GatherSelected(const Eigen::Matrix3Xd& all_points, const LandmarkSelection& selection,
                                std::span<const int> indices) {
  Eigen::Matrix3Xd gathered(3, indices.size());
  for (size_t i = 0; i < indices.size(); ++i) gathered.col(i) = all_points.col(selection[indices[i]]);
  return gathered;
}

template <int Rows>
Eigen::Matrix<double, Rows, Eigen::Dynamic> GatherTarget(const Eigen::Matrix<double, Rows, kNumLandmarks>& landmarks,
                                                         std::span<const int> indices) {
  Eigen::Matrix<double, Rows, Eigen::Dynamic> gathered(Rows, indices.size());
  for (size_t i = 0; i < indices.size(); ++i) gathered.col(i) = landmarks.col(indices[i]);
  return gathered;
}

double MeanReprojectionErrorPx(const Pose& pose, const Eigen::Matrix3Xd& object_cm, const Eigen::Matrix2Xd& image_px,
                               const PinholeCamera& camera) {
  double sum = 0;
  for (Eigen::Index k = 0; k < object_cm.cols(); ++k) {
    const Eigen::Vector3d p = pose.R_cam_from_model * object_cm.col(k) + pose.t_cm;
    if (p.z() <= 0) return std::numeric_limits<double>::infinity();
    sum += (camera.Project(p) - image_px.col(k)).norm();
  }
  return sum / static_cast<double>(object_cm.cols());
}

// Rigid pose by cv::solvePnP: Levenberg–Marquardt (SOLVEPNP_ITERATIVE) from `guess`, or, without a
// guess, from the better of EPnP and a frontal pose at the depth that matches the landmarks' spread.
Pose SolvePose(const Eigen::Matrix3Xd& object_cm, const Eigen::Matrix2Xd& image_px, const PinholeCamera& camera,
               const Pose* guess) {
  const int K = static_cast<int>(object_cm.cols());
  // Inputs no pose can explain are named here, not reported as solvePnP's failure (a 1×1 image, an
  // annotation of another image, an absurd focal length all used to read "solvePnP found no pose").
  GOMBF_CHECK(image_px.allFinite(), "landmark fit: the {} landmarks are not all finite numbers", K);
  GOMBF_CHECK(kFocalLengthPxRange.Contains(camera.focal_length_px),
              "landmark fit: the camera's focal length {} px (for the {}×{} image) is not in {}",
              camera.focal_length_px, camera.width, camera.height, kFocalLengthPxRange.ToString());
  const Eigen::Vector2d low = image_px.rowwise().minCoeff(), high = image_px.rowwise().maxCoeff();
  const Eigen::Vector2d middle = 0.5 * (low + high);
  GOMBF_CHECK(middle.x() >= -0.5 * camera.width && middle.x() <= 1.5 * camera.width &&
                  middle.y() >= -0.5 * camera.height && middle.y() <= 1.5 * camera.height,
              "landmark fit: the landmarks (x {:.1f}..{:.1f}, y {:.1f}..{:.1f} px) lie outside the {}×{} image: the "
              "landmarks belong to another image, or the image is too small",
              low.x(), high.x(), low.y(), high.y(), camera.width, camera.height);
  GOMBF_CHECK((high - low).maxCoeff() >= 2,
              "landmark fit: the {} landmarks span {:.2f} px: too small a face for a pose", K, (high - low).maxCoeff());
  cv::Mat object(K, 3, CV_64F), image(K, 2, CV_64F);
  for (int k = 0; k < K; ++k) {
    for (int c = 0; c < 3; ++c) object.at<double>(k, c) = object_cm(c, k);
    for (int c = 0; c < 2; ++c) image.at<double>(k, c) = image_px(c, k);
  }
  const cv::Matx33d intrinsics(camera.focal_length_px, 0, camera.cx, 0, camera.focal_length_px, camera.cy, 0, 0, 1);
  auto to_cv = [](const Pose& pose, cv::Mat& rvec, cv::Mat& tvec) {
    cv::Matx33d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = pose.R_cam_from_model(r, c);
    cv::Rodrigues(R, rvec);
    tvec = (cv::Mat_<double>(3, 1) << pose.t_cm.x(), pose.t_cm.y(), pose.t_cm.z());
  };
  auto from_cv = [](const cv::Mat& rvec, const cv::Mat& tvec) {
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    Pose pose;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) pose.R_cam_from_model(r, c) = R(r, c);
    pose.t_cm = {tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)};
    return pose;
  };
  auto refine = [&](const Pose& start) -> std::optional<Pose> {
    cv::Mat rvec, tvec;
    to_cv(start, rvec, tvec);
    if (!cv::solvePnP(object, image, intrinsics, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE))
      return std::nullopt;
    Pose pose = from_cv(rvec, tvec);
    if (!pose.R_cam_from_model.allFinite() || !pose.t_cm.allFinite() || pose.t_cm.z() <= 0) return std::nullopt;
    return pose;
  };
  if (guess) {
    if (auto pose = refine(*guess)) return *pose;
  }
  std::vector<Pose> starts;
  {
    cv::Mat rvec, tvec;
    if (cv::solvePnP(object, image, intrinsics, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_EPNP)) {
      Pose epnp = from_cv(rvec, tvec);
      if (epnp.R_cam_from_model.allFinite() && epnp.t_cm.allFinite() && epnp.t_cm.z() > 0) starts.push_back(epnp);
    }
  }
  {
    // Frontal start: depth from the ratio of the spreads of model and image points.
    Pose frontal;
    const Eigen::Vector3d object_centre = object_cm.rowwise().mean();
    const Eigen::Vector2d image_centre = image_px.rowwise().mean();
    const double object_spread = (object_cm.topRows<2>().colwise() - object_centre.head<2>()).norm();
    const double image_spread = (image_px.colwise() - image_centre).norm();
    const double depth = camera.focal_length_px * object_spread / std::max(image_spread, 1e-9);
    const Eigen::Vector3d centre_in_cam((image_centre.x() - camera.cx) * depth / camera.focal_length_px,
                                        (image_centre.y() - camera.cy) * depth / camera.focal_length_px, depth);
    frontal.t_cm = centre_in_cam - frontal.R_cam_from_model * object_centre;
    starts.push_back(frontal);
  }
  std::optional<Pose> best;
  double best_error = std::numeric_limits<double>::infinity();
  for (const Pose& start : starts) {
    const auto pose = refine(start);
    if (!pose) continue;
    const double error = MeanReprojectionErrorPx(*pose, object_cm, image_px, camera);
    if (error < best_error) {
      best_error = error;
      best = pose;
    }
  }
  // The depth the frontal start implied says whether the camera is the likely culprit.
  GOMBF_CHECK(
      best.has_value(),
      "landmark fit: solvePnP found no pose in front of the camera for {} points with focal length {} px on the "
      "{}×{} image (the landmarks' spread puts the face {:.0f} cm away: check the focal length)",
      K, camera.focal_length_px, camera.width, camera.height, starts.back().t_cm.z());
  return *best;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// SO(3) exponential and its left Jacobian (d Exp(ω)·v / dω = −[Exp(ω)·v]× · J_l(ω)).
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& omega) {
  const double angle = omega.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + Skew(omega);
  return Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
}

Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& omega) {
  const double angle = omega.norm();
  const Eigen::Matrix3d W = Skew(omega);
  if (angle < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(angle)) / (angle * angle) * W +
         (angle - std::sin(angle)) / (angle * angle * angle) * W * W;
}

// One frame of the shape problem. Model-frame points X = x0 + G·[α; δ] (the selected landmarks), put in
// the residual's frame by Y = scale·R·X + t with R = Exp(ω)·R0, t = t0 + τ, scale = scale0·e^σ. The
// pose increments (ω, τ[, σ]) are optimised with α, δ when `refine_pose` is set (3D: with scale).
struct ShapeFrame {
  Eigen::MatrixXd G;   // 3K × (n_id + m_exp), model frame, cm
  Eigen::VectorXd x0;  // 3K, model frame at α = 0 (or the fixed α), δ = 0
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t0 = Eigen::Vector3d::Zero();
  double scale0 = 1;
  bool refine_pose = false;
  bool refine_scale = false;
  Eigen::VectorXd target;                 // 2K image pixels, or 3K world coordinates
  double weight = 1;                      // s²
  const PinholeCamera* camera = nullptr;  // null: 3D residual

  int pose_parameters() const { return refine_pose ? (refine_scale ? 7 : 6) : 0; }
};

// The energy with analytic gradient, for LBFGSpp. x = [α (n_id); per frame: δ_f, (ω_f, τ_f[, σ_f])].
class ShapeObjective {
 public:
  ShapeObjective(const std::vector<ShapeFrame>& frames, int num_identities, int num_expressions,
                 const Eigen::VectorXd& inverse_variance, double identity_weight, double expression_weight)
      : frames_(frames),
        n_id_(num_identities),
        m_exp_(num_expressions),
        inverse_variance_(inverse_variance),
        w1_(identity_weight),
        w2_(expression_weight) {}

  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
    grad.resize(x.size());
    double energy = 0;
    const auto identity = x.head(n_id_);
    auto grad_identity = grad.head(n_id_);
    grad_identity = 2.0 * w1_ * inverse_variance_.cwiseProduct(identity);
    energy += w1_ * identity.cwiseAbs2().cwiseProduct(inverse_variance_).sum();
    int offset = n_id_;
    for (const ShapeFrame& frame : frames_) {
      const auto expression = x.segment(offset, m_exp_);
      model_points_ = frame.x0;
      if (n_id_ > 0) model_points_.noalias() += frame.G.leftCols(n_id_) * identity;
      model_points_.noalias() += frame.G.rightCols(m_exp_) * expression;
      Eigen::Matrix3d R = frame.R0;
      Eigen::Vector3d t = frame.t0;
      double scale = frame.scale0;
      Eigen::Vector3d omega = Eigen::Vector3d::Zero();
      if (frame.refine_pose) {
        omega = x.segment<3>(offset + m_exp_);
        R = ExpSO3(omega) * frame.R0;
        t += x.segment<3>(offset + m_exp_ + 3);
        if (frame.refine_scale) scale *= std::exp(x[offset + m_exp_ + 6]);
      }
      const Eigen::Matrix3d sR = scale * R;
      const Eigen::Index K = model_points_.size() / 3;
      const auto X = Eigen::Map<const Eigen::Matrix3Xd>(model_points_.data(), 3, K);
      points_.resize(3, K);
      points_.noalias() = sR * X;
      points_.colwise() += t;
      point_gradient_.resize(3, K);
      if (frame.camera) {
        const double f_px = frame.camera->focal_length_px;
        for (Eigen::Index k = 0; k < K; ++k) {
          const double px = points_(0, k), py = points_(1, k);
          const double pz = std::max(points_(2, k), 1e-6);
          const double inv_z = 1.0 / pz;
          const double ru = f_px * px * inv_z + frame.camera->cx - frame.target[2 * k];
          const double rv = f_px * py * inv_z + frame.camera->cy - frame.target[2 * k + 1];
          energy += frame.weight * (ru * ru + rv * rv);
          const double g = 2.0 * frame.weight * f_px * inv_z;
          point_gradient_(0, k) = g * ru;
          point_gradient_(1, k) = g * rv;
          point_gradient_(2, k) = -g * inv_z * (px * ru + py * rv);
        }
      } else {
        const auto target = Eigen::Map<const Eigen::Matrix3Xd>(frame.target.data(), 3, K);
        const Eigen::Matrix3Xd residual = points_ - target;
        energy += frame.weight * residual.squaredNorm();
        point_gradient_ = 2.0 * frame.weight * residual;
      }
      // Back to the model frame: dE/dX = (sR)ᵀ·dE/dY.
      model_gradient_.resize(3 * K);
      Eigen::Map<Eigen::Matrix3Xd>(model_gradient_.data(), 3, K).noalias() = sR.transpose() * point_gradient_;
      if (n_id_ > 0) grad_identity.noalias() += frame.G.leftCols(n_id_).transpose() * model_gradient_;
      auto grad_expression = grad.segment(offset, m_exp_);
      grad_expression.noalias() = frame.G.rightCols(m_exp_).transpose() * model_gradient_;
      grad_expression.array() += w2_;
      energy += w2_ * expression.sum();  // δ ≥ 0: |δ| = δ
      if (frame.refine_pose) {
        // dE/dτ = Σ gY;  dE/dω = J_lᵀ Σ (Y − t) × gY;  dE/dσ = Σ (Y − t)·gY.
        Eigen::Vector3d torque = Eigen::Vector3d::Zero();
        double dilation = 0;
        for (Eigen::Index k = 0; k < K; ++k) {
          const Eigen::Vector3d arm = points_.col(k) - t;
          torque += arm.cross(point_gradient_.col(k));
          dilation += arm.dot(point_gradient_.col(k));
        }
        grad.segment<3>(offset + m_exp_) = LeftJacobianSO3(omega).transpose() * torque;
        grad.segment<3>(offset + m_exp_ + 3) = point_gradient_.rowwise().sum();
        if (frame.refine_scale) grad[offset + m_exp_ + 6] = dilation;
      }
      offset += m_exp_ + frame.pose_parameters();
    }
    if (energy < best_energy_) {
      best_energy_ = energy;
      best_x_ = x;
    }
    return energy;
  }

  // Gauss–Newton diagonal of the Hessian at x (2·Jᵀ J of the landmark term + the prior's), used to
  // rescale the variables so L-BFGS-B sees a well-conditioned problem.
  Eigen::VectorXd DiagonalHessian(const Eigen::VectorXd& x) const {
    Eigen::VectorXd diagonal = Eigen::VectorXd::Zero(x.size());
    diagonal.head(n_id_) = 2.0 * w1_ * inverse_variance_;
    int offset = n_id_;
    for (const ShapeFrame& frame : frames_) {
      Eigen::VectorXd model_points = frame.x0;
      if (n_id_ > 0) model_points.noalias() += frame.G.leftCols(n_id_) * x.head(n_id_);
      model_points.noalias() += frame.G.rightCols(m_exp_) * x.segment(offset, m_exp_);
      Eigen::Matrix3d R = frame.R0;
      Eigen::Vector3d t = frame.t0;
      double scale = frame.scale0;
      if (frame.refine_pose) {
        R = ExpSO3(x.segment<3>(offset + m_exp_)) * frame.R0;
        t += x.segment<3>(offset + m_exp_ + 3);
        if (frame.refine_scale) scale *= std::exp(x[offset + m_exp_ + 6]);
      }
      const Eigen::Matrix3d sR = scale * R;
      const Eigen::Index K = model_points.size() / 3;
      const int P = frame.pose_parameters();
      Eigen::MatrixXd rows(frame.camera ? 2 : 3, m_exp_ + n_id_ + P);
      for (Eigen::Index k = 0; k < K; ++k) {
        const Eigen::Vector3d X = model_points.segment<3>(3 * k);
        const Eigen::Vector3d Y = sR * X + t;
        Eigen::MatrixXd projection;  // ∂residual/∂Y
        if (frame.camera) {
          const double f_px = frame.camera->focal_length_px, inv_z = 1.0 / std::max(Y.z(), 1e-6);
          projection.resize(2, 3);
          projection << f_px * inv_z, 0, -f_px * Y.x() * inv_z * inv_z, 0, f_px * inv_z, -f_px * Y.y() * inv_z * inv_z;
        } else {
          projection = Eigen::Matrix3d::Identity();
        }
        const Eigen::MatrixXd through_model = projection * sR;
        if (n_id_ > 0) rows.leftCols(n_id_).noalias() = through_model * frame.G.block(3 * k, 0, 3, n_id_);
        rows.middleCols(n_id_, m_exp_).noalias() = through_model * frame.G.block(3 * k, n_id_, 3, m_exp_);
        if (P > 0) {
          rows.middleCols(n_id_ + m_exp_, 3) = -projection * Skew(Y - t);
          rows.middleCols(n_id_ + m_exp_ + 3, 3) = projection;
          if (frame.refine_scale) rows.col(n_id_ + m_exp_ + 6) = projection * (Y - t);
        }
        const Eigen::VectorXd column_norms = rows.colwise().squaredNorm().transpose();
        diagonal.head(n_id_) += 2.0 * frame.weight * column_norms.head(n_id_);
        diagonal.segment(offset, m_exp_ + P) += 2.0 * frame.weight * column_norms.tail(m_exp_ + P);
      }
      offset += m_exp_ + P;
    }
    return diagonal;
  }

  double best_energy() const { return best_energy_; }
  const Eigen::VectorXd& best_x() const { return best_x_; }

 private:
  const std::vector<ShapeFrame>& frames_;
  int n_id_, m_exp_;
  const Eigen::VectorXd& inverse_variance_;
  double w1_, w2_;
  Eigen::VectorXd model_points_, model_gradient_;
  Eigen::Matrix3Xd points_, point_gradient_;
  double best_energy_ = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x_;
};

// The sub-basis rows of the selected points: G = [B_id | B_exp] and x0 = neutral + B_id·α_fixed.
ShapeFrame BuildShapeFrame(const LandmarkBasis& basis, const LandmarkSelection& selection, std::span<const int> indices,
                           int n_id_fitted, const Eigen::VectorXd& fixed_identity_points) {
  const int K = static_cast<int>(indices.size());
  const int m_exp = basis.num_expressions();
  ShapeFrame frame;
  frame.G.resize(3 * K, n_id_fitted + m_exp);
  frame.x0.resize(3 * K);
  for (int i = 0; i < K; ++i) {
    const int p = selection[indices[i]];
    if (n_id_fitted > 0)
      frame.G.block(3 * i, 0, 3, n_id_fitted) = basis.identity_basis().block(3 * p, 0, 3, n_id_fitted);
    frame.G.block(3 * i, n_id_fitted, 3, m_exp) = basis.expression_basis().middleRows<3>(3 * p);
    frame.x0.segment<3>(3 * i) = fixed_identity_points.segment<3>(3 * p);
  }
  return frame;
}

// Minimises the energy from x (in place, kept inside the bounds). Returns the L-BFGS-B iterations.
int MinimizeShape(const std::vector<ShapeFrame>& frames, int n_id, int m_exp, const Eigen::VectorXd& inverse_variance,
                  const FitOptions& options, Eigen::VectorXd& x) {
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd lower(x.size()), upper(x.size());
  for (int i = 0; i < n_id; ++i) {
    const double sigma = 1.0 / std::sqrt(inverse_variance[i]);
    lower[i] = options.identity_bound > 0 ? -options.identity_bound * sigma : -inf;
    upper[i] = options.identity_bound > 0 ? options.identity_bound * sigma : inf;
  }
  int offset = n_id;
  for (const ShapeFrame& frame : frames) {
    lower.segment(offset, m_exp).setZero();
    upper.segment(offset, m_exp).setOnes();
    lower.segment(offset + m_exp, frame.pose_parameters()).setConstant(-inf);
    upper.segment(offset + m_exp, frame.pose_parameters()).setConstant(inf);
    offset += m_exp + frame.pose_parameters();
  }
  GOMBF_CHECK(offset == x.size(), "landmark fit: internal parameter layout mismatch ({} vs {})", offset, x.size());
  x = x.cwiseMax(lower).cwiseMin(upper);

  LBFGSpp::LBFGSBParam<double> param;
  param.m = 10;
  param.epsilon = options.solver_tolerance;
  param.epsilon_rel = 0;
  param.past = 1;
  param.delta = 1e-10;
  param.max_iterations = options.max_solver_iterations;
  param.max_linesearch = 30;
  LBFGSpp::LBFGSBSolver<double> solver(param);
  ShapeObjective objective(frames, n_id, m_exp, inverse_variance, options.identity_weight, options.expression_weight);
  // Diagonal preconditioning: x = d ⊙ y with d = 1/√diag(H). The identity and expression modes move
  // the landmarks by very different amounts, and without this L-BFGS-B crawls along the valley.
  const Eigen::VectorXd d = (objective.DiagonalHessian(x).array() + 1e-9).rsqrt().matrix();
  auto scaled = [&](const Eigen::VectorXd& y, Eigen::VectorXd& grad_y) {
    const double value = objective(d.cwiseProduct(y), grad_y);
    grad_y = grad_y.cwiseProduct(d);
    return value;
  };
  Eigen::VectorXd y = x.cwiseQuotient(d);
  const Eigen::VectorXd lower_y = lower.cwiseQuotient(d), upper_y = upper.cwiseQuotient(d);
  const Eigen::VectorXd start = x;
  double energy = 0;
  int iterations = 0;
  try {
    iterations = solver.minimize(scaled, y, energy, lower_y, upper_y);
  } catch (const std::exception&) {
    // A line search that cannot make progress (flat or numerically noisy energy) ends the solve; the
    // best point evaluated so far is kept below.
    iterations = param.max_iterations;
  }
  x = objective.best_x().size() == x.size() ? Eigen::VectorXd(objective.best_x().cwiseMax(lower).cwiseMin(upper))
                                            : start;
  return iterations;
}

// Applies a frame's optimised pose increments to its pose.
void ApplyPoseIncrement(const ShapeFrame& frame, const Eigen::VectorXd& x, int offset, Eigen::Matrix3d& R,
                        Eigen::Vector3d& t, double* scale) {
  if (!frame.refine_pose) return;
  R = ExpSO3(x.segment<3>(offset)) * frame.R0;
  t = frame.t0 + x.segment<3>(offset + 3);
  if (frame.refine_scale && scale) *scale = frame.scale0 * std::exp(x[offset + 6]);
}

struct FrameState {
  Pose pose;
  bool has_pose = false;
  Eigen::VectorXd expression;
  LandmarkSelection selection{};
};

void ValidateTarget2D(const Landmarks2D& landmarks, std::string_view what) {
  GOMBF_CHECK(landmarks.allFinite(), "landmark fit: {} has non-finite coordinates", what);
  GOMBF_CHECK(OuterEyeCornerDistance(landmarks) > 1e-6,
              "landmark fit: {} has coinciding outer eye corners (points 37 and 46)", what);
}

}  // namespace

void FitOptions::Validate(const LandmarkBasis& basis) const {
  GOMBF_CHECK(outer_iterations >= 1 && outer_iterations <= 100, "fit options: outer_iterations {} must be in [1, 100]",
              outer_iterations);
  GOMBF_CHECK(std::isfinite(identity_weight) && identity_weight >= 0,
              "fit options: identity_weight (w1) {} must be >= 0", identity_weight);
  GOMBF_CHECK(std::isfinite(expression_weight) && expression_weight >= 0,
              "fit options: expression_weight (w2) {} must be >= 0", expression_weight);
  GOMBF_CHECK(std::isfinite(reference_eye_distance_px) && reference_eye_distance_px >= 0,
              "fit options: reference_eye_distance_px {} must be >= 0 (0: image pixels)", reference_eye_distance_px);
  GOMBF_CHECK(num_identities >= -1 && num_identities <= basis.num_identities(),
              "fit options: num_identities {} must be -1 (all) or in [0, {}]", num_identities, basis.num_identities());
  GOMBF_CHECK(std::isfinite(identity_bound) && identity_bound >= 0, "fit options: identity_bound {} must be >= 0",
              identity_bound);
  GOMBF_CHECK(max_solver_iterations >= 1, "fit options: max_solver_iterations {} must be >= 1", max_solver_iterations);
  GOMBF_CHECK(std::isfinite(solver_tolerance) && solver_tolerance > 0, "fit options: solver_tolerance {} must be > 0",
              solver_tolerance);
  GOMBF_CHECK(basis.num_points() > 0 && basis.num_expressions() > 0, "fit options: the landmark basis is empty");
}

LandmarkFitter::LandmarkFitter(const LandmarkBasis& basis, const Eigen::VectorXd& identity_stddev, FitOptions options)
    : basis_(&basis), identity_stddev_(identity_stddev), options_(options) {
  options_.Validate(basis);
  GOMBF_CHECK(identity_stddev_.size() == basis.num_identities(),
              "landmark fit: {} identity deviations for {} identity modes", identity_stddev_.size(),
              basis.num_identities());
  GOMBF_CHECK(identity_stddev_.allFinite() && (identity_stddev_.array() > 0).all(),
              "landmark fit: identity deviations must be finite and positive");
  num_identities_ = options_.num_identities < 0 ? basis.num_identities() : options_.num_identities;
}

LandmarkFitter::LandmarkFitter(const FaceModel& model, const LandmarkBasis& basis, FitOptions options)
    : LandmarkFitter(basis, model.identity_stddev.cast<double>(), options) {}

namespace {

// The 2D fit for one or more frames; identity shared, fitted when `fit_identity`.
struct Fit2DProblem {
  const LandmarkBasis& basis;
  const Eigen::VectorXd& identity_stddev;
  const FitOptions& options;
  int n_id;  // identity modes fitted (0 when α is fixed)

  JointFit Solve(std::span<const Landmarks2D> targets, const PinholeCamera& camera, Eigen::VectorXd identity,
                 std::span<const MotionVector* const> initial) const {
    const Stopwatch clock;
    const double start_cpu = ThreadCpuSeconds();
    camera.Validate();
    GOMBF_CHECK(!targets.empty(), "landmark fit: no frames to fit");
    const auto indices = LandmarkIndices(options.subset);
    const int F = static_cast<int>(targets.size());
    // The identity prior counts once per frame, like the data: one detector's landmarks of one face err
    // alike on every frame, so F frames are not F times the evidence against the prior. Counted once, a
    // 10-frame fit kept a tenth of the prior and over-fitted α (tracking benchmark: median 0.0426 with
    // --identity-frames 10, 0.0394 so, 0.0386 from the first frame alone). F copies of one frame now fit as
    // that frame alone.
    FitOptions shape_options = options;
    shape_options.identity_weight *= F;
    const int m_exp = basis.num_expressions();
    std::vector<Eigen::Matrix2Xd> target_subset(F);
    std::vector<double> weight(F);
    std::vector<FrameState> state(F);
    for (int f = 0; f < F; ++f) {
      ValidateTarget2D(targets[f], F == 1 ? "the target landmarks" : fmt::format("frame {}'s landmarks", f));
      target_subset[f] = GatherTarget<2>(targets[f], indices);
      const double eye = OuterEyeCornerDistance(targets[f]);
      weight[f] = options.reference_eye_distance_px > 0 ? std::pow(options.reference_eye_distance_px / eye, 2) : 1.0;
      state[f].expression = Eigen::VectorXd::Zero(m_exp);
      state[f].selection = basis.landmark_points();
      if (f < static_cast<int>(initial.size()) && initial[f]) {
        const MotionVector& init = *initial[f];
        GOMBF_CHECK(init.num_expressions() == m_exp && init.AllFinite(),
                    "landmark fit: the initial motion has {} expressions (model: {}) or non-finite values",
                    init.num_expressions(), m_exp);
        state[f].expression = init.expression().cwiseMax(0.0).cwiseMin(1.0);
        state[f].pose.R_cam_from_model = init.R_cam_from_model();
        state[f].pose.t_cm = init.translation_cm();
        state[f].has_pose = init.translation_cm().z() > 0;
      }
    }
    const Eigen::VectorXd inverse_variance = identity_stddev.head(n_id).cwiseAbs2().cwiseInverse();
    JointFit result;
    int solver_iterations = 0;
    Eigen::Matrix3Xd points;

    auto update_pose_and_contour = [&](int f) {
      FrameState& s = state[f];
      points = basis.Points(identity, s.expression);
      s.pose = SolvePose(GatherSelected(points, s.selection, indices), target_subset[f], camera,
                         s.has_pose ? &s.pose : nullptr);
      s.has_pose = true;
      if (!options.reselect_contour) return;
      Eigen::Matrix3Xd in_cam = (s.pose.R_cam_from_model * points).colwise() + s.pose.t_cm;
      const LandmarkSelection reselected = SelectLandmarkPoints(basis, in_cam, s.pose.R_cam_from_model, camera);
      if (reselected != s.selection) {
        s.selection = reselected;
        s.pose = SolvePose(GatherSelected(points, s.selection, indices), target_subset[f], camera, &s.pose);
      }
    };

    for (int round = 0; round < options.outer_iterations; ++round) {
      for (int f = 0; f < F; ++f) update_pose_and_contour(f);
      // α, δ (and, with refine_pose_jointly, pose increments) with the selections fixed.
      const Eigen::VectorXd fixed_points = basis.IdentityPoints(n_id > 0 ? Eigen::VectorXd() : identity);
      std::vector<ShapeFrame> frames;
      frames.reserve(F);
      int parameters = n_id;
      for (int f = 0; f < F; ++f) {
        frames.push_back(BuildShapeFrame(basis, state[f].selection, indices, n_id, fixed_points));
        ShapeFrame& frame = frames.back();
        frame.R0 = state[f].pose.R_cam_from_model;
        frame.t0 = state[f].pose.t_cm;
        frame.refine_pose = options.refine_pose_jointly;
        frame.target = Eigen::Map<const Eigen::VectorXd>(target_subset[f].data(), target_subset[f].size());
        frame.weight = weight[f];
        frame.camera = &camera;
        parameters += m_exp + frame.pose_parameters();
      }
      Eigen::VectorXd x = Eigen::VectorXd::Zero(parameters);
      x.head(n_id) = identity.head(n_id);
      for (int f = 0, offset = n_id; f < F; offset += m_exp + frames[f].pose_parameters(), ++f)
        x.segment(offset, m_exp) = state[f].expression;
      solver_iterations += MinimizeShape(frames, n_id, m_exp, inverse_variance, shape_options, x);
      identity.head(n_id) = x.head(n_id);
      for (int f = 0, offset = n_id; f < F; offset += m_exp + frames[f].pose_parameters(), ++f) {
        state[f].expression = x.segment(offset, m_exp);
        ApplyPoseIncrement(frames[f], x, offset + m_exp, state[f].pose.R_cam_from_model, state[f].pose.t_cm, nullptr);
      }
    }
    // The pose (and contour) for the final shape, then D.
    result.identity = identity;
    const PersonalizedLandmarkBasis personalized(basis, identity);
    double residual_sum = 0, share_sum = 0, landmark_energy = 0;
    for (int f = 0; f < F; ++f) {
      update_pose_and_contour(f);
      LandmarkFit fit;
      fit.identity = identity;
      fit.camera = camera;
      fit.selection = state[f].selection;
      fit.motion = MotionVector(m_exp);
      fit.motion.expression() = state[f].expression;
      fit.motion.rotation() = EulerFromCameraFromModelRotation(state[f].pose.R_cam_from_model).AsVector();
      fit.motion.translation_cm() = state[f].pose.t_cm;
      LandmarkSelection selection = fit.selection;
      fit.projected_px = ProjectModelLandmarks(personalized, fit.motion, camera, &selection, false);
      fit.motion.displacement_px() = targets[f] - fit.projected_px;
      double residual = 0, energy = 0;
      for (int i : indices) {
        const double d2 = fit.motion.displacement_px().col(i).squaredNorm();
        residual += std::sqrt(d2);
        energy += weight[f] * d2;
      }
      fit.summary.residual_px = residual / static_cast<double>(indices.size());
      fit.summary.residual_share = fit.summary.residual_px / OuterEyeCornerDistance(targets[f]);
      fit.summary.landmark_energy = energy;
      fit.summary.energy = energy + options.expression_weight * fit.motion.expression().sum();
      fit.summary.outer_iterations = options.outer_iterations;
      residual_sum += fit.summary.residual_px;
      share_sum += fit.summary.residual_share;
      landmark_energy += energy;
      result.frames.push_back(std::move(fit));
    }
    const double prior =
        n_id > 0 ? shape_options.identity_weight * identity.head(n_id).cwiseAbs2().cwiseProduct(inverse_variance).sum()
                 : 0;
    result.summary.outer_iterations = options.outer_iterations;
    result.summary.solver_iterations = solver_iterations;
    result.summary.landmark_energy = landmark_energy;
    result.summary.energy = prior;
    for (const auto& fit : result.frames) result.summary.energy += fit.summary.energy;
    result.summary.residual_px = residual_sum / F;
    result.summary.residual_share = share_sum / F;
    result.summary.seconds = clock.WallSeconds();
    result.summary.cpu_seconds = ThreadCpuSeconds() - start_cpu;
    for (auto& fit : result.frames) {
      fit.summary.solver_iterations = solver_iterations;
      fit.summary.seconds = result.summary.seconds / F;
      fit.summary.cpu_seconds = result.summary.cpu_seconds / F;
      if (F == 1) fit.summary.energy += prior;
    }
    return result;
  }
};

}  // namespace

LandmarkFit LandmarkFitter::Fit(const Landmarks2D& landmarks_px, const PinholeCamera& camera,
                                const MotionVector* initial) const {
  const Fit2DProblem problem{*basis_, identity_stddev_, options_, num_identities_};
  const MotionVector* initials[1] = {initial};
  JointFit joint = problem.Solve(std::span<const Landmarks2D>(&landmarks_px, 1), camera,
                                 Eigen::VectorXd::Zero(basis_->num_identities()), initials);
  return std::move(joint.frames.front());
}

LandmarkFit LandmarkFitter::FitWithIdentity(const Landmarks2D& landmarks_px, const PinholeCamera& camera,
                                            const Eigen::VectorXd& identity, const MotionVector* initial) const {
  GOMBF_CHECK(identity.size() <= basis_->num_identities() && identity.allFinite(),
              "landmark fit: the fixed identity has {} coefficients (model: {}) or non-finite values", identity.size(),
              basis_->num_identities());
  Eigen::VectorXd full = Eigen::VectorXd::Zero(basis_->num_identities());
  full.head(identity.size()) = identity;
  const Fit2DProblem problem{*basis_, identity_stddev_, options_, 0};
  const MotionVector* initials[1] = {initial};
  JointFit joint = problem.Solve(std::span<const Landmarks2D>(&landmarks_px, 1), camera, full, initials);
  return std::move(joint.frames.front());
}

JointFit LandmarkFitter::FitJointly(std::span<const Landmarks2D> frames_px, const PinholeCamera& camera) const {
  const Fit2DProblem problem{*basis_, identity_stddev_, options_, num_identities_};
  return problem.Solve(frames_px, camera, Eigen::VectorXd::Zero(basis_->num_identities()), {});
}

LandmarkFit LandmarkFitter::Fit3D(const Landmarks3D& landmarks_world, const Landmarks2D& landmarks_px,
                                  const PinholeCamera& camera) const {
  const Stopwatch clock;
  const double start_cpu = ThreadCpuSeconds();
  camera.Validate();
  GOMBF_CHECK(landmarks_world.allFinite(), "landmark fit 3D: the 3D landmarks have non-finite coordinates");
  ValidateTarget2D(landmarks_px, "the 2D landmarks");
  const LandmarkBasis& basis = *basis_;
  const auto indices = LandmarkIndices(options_.subset);
  const int n_id = num_identities_;
  const int m_exp = basis.num_expressions();
  const double eye_world =
      (landmarks_world.col(kRightEyeOuterCorner) - landmarks_world.col(kLeftEyeOuterCorner)).norm();
  GOMBF_CHECK(eye_world > 0, "landmark fit 3D: the 3D outer eye corners coincide");
  const double weight =
      options_.reference_eye_distance_px > 0 ? std::pow(options_.reference_eye_distance_px / eye_world, 2) : 1.0;

  // Handedness: a similarity cannot undo a mirror, so the mirrored reading of the data fits the mean
  // face clearly worse; keep the better one.
  Eigen::Matrix3Xd mean_points =
      basis.Points(Eigen::VectorXd::Zero(basis.num_identities()), Eigen::VectorXd::Zero(m_exp));
  const Eigen::Matrix3Xd mean_selected = GatherSelected(mean_points, basis.landmark_points(), indices);
  const Eigen::Matrix3Xd target = GatherTarget<3>(landmarks_world, indices);
  auto alignment_error = [&](const Eigen::Matrix3Xd& model_points, const Eigen::Matrix3Xd& data) {
    const Eigen::Matrix4d T = Eigen::umeyama(model_points, data, true);
    return ((T.topLeftCorner<3, 3>() * model_points).colwise() + T.topRightCorner<3, 1>() - data).squaredNorm();
  };
  Landmarks3D mirrored_target = landmarks_world;  // all 68, in the frame the fit uses
  {
    Eigen::Matrix3Xd mirrored = target;
    mirrored.row(2) *= -1.0;
    if (alignment_error(mean_selected, mirrored) < alignment_error(mean_selected, target))
      mirrored_target.row(2) *= -1.0;
  }
  const Eigen::VectorXd inverse_variance = identity_stddev_.head(n_id).cwiseAbs2().cwiseInverse();
  // The first round leaves the jaw out: with the mean face, the nearest contour candidates can be the
  // wrong ones, and the shape would lock onto them.
  std::vector<int> inner_indices;
  for (int i : indices)
    if (i >= kNumJawLandmarks) inner_indices.push_back(i);

  Eigen::VectorXd identity = Eigen::VectorXd::Zero(basis.num_identities());
  Eigen::VectorXd expression = Eigen::VectorXd::Zero(m_exp);
  LandmarkSelection selection = basis.landmark_points();
  int solver_iterations = 0;
  double landmark_energy = 0;
  const Eigen::VectorXd no_identity_points = basis.IdentityPoints(Eigen::VectorXd());
  const int rounds = options_.outer_iterations + (options_.reselect_contour ? 1 : 0);
  for (int round = 0; round < rounds; ++round) {
    const std::span<const int> used =
        options_.reselect_contour && round == 0 ? std::span<const int>(inner_indices) : indices;
    const Eigen::Matrix3Xd used_target = GatherTarget<3>(mirrored_target, used);
    const Eigen::Matrix3Xd points = basis.Points(identity, expression);
    Eigen::Matrix4d T = Eigen::umeyama(GatherSelected(points, selection, used), used_target, true);
    double scale = std::cbrt(T.topLeftCorner<3, 3>().determinant());
    Eigen::Matrix3d R = T.topLeftCorner<3, 3>() / scale;
    Eigen::Vector3d t = T.topRightCorner<3, 1>();
    if (options_.reselect_contour && round > 0) {
      // 3D targets carry depth, so each jaw landmark takes the candidate on its contour line nearest to
      // its target in space (the silhouette rule of the 2D fit would pick by the view direction only).
      const Eigen::Matrix3Xd aligned = ((scale * R) * points).colwise() + t;
      for (int j = 0; j < kNumJawLandmarks; ++j) {
        const Eigen::Vector3d goal = mirrored_target.col(j);
        double best = std::numeric_limits<double>::infinity();
        for (int point : basis.contour_points()[j]) {
          const double d2 = (aligned.col(point) - goal).squaredNorm();
          if (d2 < best) {
            best = d2;
            selection[j] = point;
          }
        }
      }
      T = Eigen::umeyama(GatherSelected(points, selection, used), used_target, true);
      scale = std::cbrt(T.topLeftCorner<3, 3>().determinant());
      R = T.topLeftCorner<3, 3>() / scale;
      t = T.topRightCorner<3, 1>();
    }
    std::vector<ShapeFrame> frames;
    frames.push_back(BuildShapeFrame(basis, selection, used, n_id, no_identity_points));
    ShapeFrame& frame = frames.back();
    frame.R0 = R;
    frame.t0 = t;
    frame.scale0 = scale;
    frame.refine_pose = frame.refine_scale = options_.refine_pose_jointly;
    frame.target = Eigen::Map<const Eigen::VectorXd>(used_target.data(), used_target.size());
    frame.weight = weight;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n_id + m_exp + frame.pose_parameters());
    x.head(n_id) = identity.head(n_id);
    x.segment(n_id, m_exp) = expression;
    solver_iterations += MinimizeShape(frames, n_id, m_exp, inverse_variance, options_, x);
    identity.head(n_id) = x.head(n_id);
    expression = x.segment(n_id, m_exp);
    Eigen::VectorXd gradient;
    ShapeObjective objective(frames, n_id, m_exp, inverse_variance, 0.0, 0.0);  // the 3D landmark term alone
    landmark_energy = objective(x, gradient);
  }
  // Pose by PnP against the 2D landmarks with α, δ held, contour re-selected for that pose, then D.
  LandmarkFit fit;
  {
    const Eigen::Matrix3Xd points = basis.Points(identity, expression);
    const Eigen::Matrix2Xd image = GatherTarget<2>(landmarks_px, indices);
    LandmarkSelection image_selection = basis.landmark_points();
    Pose pose = SolvePose(GatherSelected(points, image_selection, indices), image, camera, nullptr);
    for (int round = 0; options_.reselect_contour && round < 2; ++round) {
      const Eigen::Matrix3Xd in_cam = (pose.R_cam_from_model * points).colwise() + pose.t_cm;
      image_selection = SelectLandmarkPoints(basis, in_cam, pose.R_cam_from_model, camera);
      pose = SolvePose(GatherSelected(points, image_selection, indices), image, camera, &pose);
    }
    fit.identity = identity;
    fit.camera = camera;
    fit.selection = image_selection;
    fit.motion = MotionVector(m_exp);
    fit.motion.expression() = expression;
    fit.motion.rotation() = EulerFromCameraFromModelRotation(pose.R_cam_from_model).AsVector();
    fit.motion.translation_cm() = pose.t_cm;
    const PersonalizedLandmarkBasis personalized(basis, identity);
    LandmarkSelection fixed = image_selection;
    fit.projected_px = ProjectModelLandmarks(personalized, fit.motion, camera, &fixed, false);
    fit.motion.displacement_px() = landmarks_px - fit.projected_px;
    double residual = 0;
    for (int i : indices) residual += fit.motion.displacement_px().col(i).norm();
    fit.summary.residual_px = residual / static_cast<double>(indices.size());
    fit.summary.residual_share = fit.summary.residual_px / OuterEyeCornerDistance(landmarks_px);
  }
  fit.summary.outer_iterations = options_.outer_iterations;
  fit.summary.solver_iterations = solver_iterations;
  fit.summary.landmark_energy = landmark_energy;
  fit.summary.energy = landmark_energy +
                       options_.identity_weight * identity.head(n_id).cwiseAbs2().cwiseProduct(inverse_variance).sum() +
                       options_.expression_weight * expression.sum();
  fit.summary.seconds = clock.WallSeconds();
  fit.summary.cpu_seconds = ThreadCpuSeconds() - start_cpu;
  return fit;
}

}  // namespace gombf
