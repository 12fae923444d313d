// The hot path's view of the face model: only the vertices that can be landmarks (the 68 landmark
// vertices plus every contour candidate), with their identity and expression sub-bases. Evaluating
// the landmarks for (α, δ) never touches the full mesh.
#pragma once

#include <Eigen/Core>

#include <array>
#include <vector>

#include "gombf/core/landmarks.h"
#include "gombf/model/face_model.h"

namespace gombf {

class LandmarkBasis {
 public:
  LandmarkBasis() = default;
  explicit LandmarkBasis(const FaceModel& model);

  int num_points() const { return static_cast<int>(vertex_ids_.size()); }
  int num_identities() const { return static_cast<int>(identity_basis_.cols()); }
  int num_expressions() const { return static_cast<int>(expression_basis_.cols()); }
  // Full-model vertex id of sub-basis point i.
  const std::vector<int>& vertex_ids() const { return vertex_ids_; }
  // Sub-basis point of each of the 68 landmarks at frontal pose.
  const std::array<int, kNumLandmarks>& landmark_points() const { return landmark_points_; }
  // For jaw landmark j (0..16): its candidate sub-basis points, frontal vertex first.
  const std::vector<std::vector<int>>& contour_points() const { return contour_points_; }
  // +1 for landmarks on the model's +x side (the subject's left, core/landmarks.h), −1 on the −x side, 0 on
  // the midline.
  const std::array<int, kNumLandmarks>& landmark_side() const { return landmark_side_; }

  // 3×S model-frame points (cm) for coefficients α (identity) and δ (expression).
  Eigen::Matrix3Xd Points(const Eigen::VectorXd& identity, const Eigen::VectorXd& expression) const;
  // Neutral + B_id·α for the sub-basis points, 3S×1, for building a PersonalizedLandmarkBasis.
  Eigen::VectorXd IdentityPoints(const Eigen::VectorXd& identity) const;

  const Eigen::VectorXd& neutral() const { return neutral_; }                    // 3S
  const Eigen::MatrixXd& identity_basis() const { return identity_basis_; }      // 3S × m_id
  const Eigen::MatrixXd& expression_basis() const { return expression_basis_; }  // 3S × m_exp

 private:
  std::vector<int> vertex_ids_;
  std::array<int, kNumLandmarks> landmark_points_{};
  std::array<int, kNumLandmarks> landmark_side_{};
  std::vector<std::vector<int>> contour_points_;
  Eigen::VectorXd neutral_;
  Eigen::MatrixXd identity_basis_;
  Eigen::MatrixXd expression_basis_;
};

// The sub-basis with one identity folded in (α is fixed for a tracked person): points for δ cost
// one (3S × m_exp) matrix-vector product.
class PersonalizedLandmarkBasis {
 public:
  PersonalizedLandmarkBasis() = default;
  PersonalizedLandmarkBasis(const LandmarkBasis& basis, const Eigen::VectorXd& identity);

  const LandmarkBasis& basis() const { return *basis_; }
  const Eigen::VectorXd& identity() const { return identity_; }
  // 3×S model-frame points for expression δ.
  Eigen::Matrix3Xd Points(const Eigen::VectorXd& expression) const;
  // Same, into a preallocated 3×S matrix (no allocation: the per-frame path).
  void Points(const Eigen::VectorXd& expression, Eigen::Matrix3Xd& points) const;

 private:
  const LandmarkBasis* basis_ = nullptr;
  Eigen::VectorXd identity_;
  Eigen::VectorXd identity_points_;  // 3S
};

}  // namespace gombf
