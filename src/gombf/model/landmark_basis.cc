#include "gombf/model/landmark_basis.h"

#include <map>

#include "gombf/core/error.h"

namespace gombf {

LandmarkBasis::LandmarkBasis(const FaceModel& model) {
  std::map<int, int> point_of_vertex;
  auto add = [&](int vertex) {
    auto [it, inserted] = point_of_vertex.emplace(vertex, static_cast<int>(vertex_ids_.size()));
    if (inserted) vertex_ids_.push_back(vertex);
    return it->second;
  };
  for (int i = 0; i < kNumLandmarks; ++i) landmark_points_[i] = add(model.landmark_vertex_ids[i]);
  contour_points_.assign(kNumJawLandmarks, {});
  for (int j = 0; j < kNumJawLandmarks; ++j) contour_points_[j] = {landmark_points_[j]};
  for (const auto& line : model.contour_lines) {
    auto& points = contour_points_[line.landmark];
    points.clear();
    points.push_back(landmark_points_[line.landmark]);
    for (int v : line.vertex_ids)
      if (v != model.landmark_vertex_ids[line.landmark]) points.push_back(add(v));
  }
  const int S = num_points();
  neutral_.resize(3 * S);
  identity_basis_.resize(3 * S, model.num_identities());
  expression_basis_.resize(3 * S, model.num_expressions());
  for (int i = 0; i < S; ++i) {
    const int v = vertex_ids_[i];
    neutral_.segment<3>(3 * i) = model.neutral_vertices.col(v).cast<double>();
    identity_basis_.middleRows<3>(3 * i) = model.identity_basis.middleRows<3>(3 * v).cast<double>();
    expression_basis_.middleRows<3>(3 * i) = model.expression_basis.middleRows<3>(3 * v).cast<double>();
  }
  // Side of the face: by the frontal x coordinate relative to the midline (mean of nose bridge points).
  const double midline_x = neutral_[3 * landmark_points_[27]];
  const double eye_distance = std::abs(neutral_[3 * landmark_points_[kLeftEyeOuterCorner]] -
                                       neutral_[3 * landmark_points_[kRightEyeOuterCorner]]);
  for (int i = 0; i < kNumLandmarks; ++i) {
    const double dx = neutral_[3 * landmark_points_[i]] - midline_x;
    landmark_side_[i] = std::abs(dx) < 0.02 * eye_distance ? 0 : (dx > 0 ? 1 : -1);
  }
}

Eigen::VectorXd LandmarkBasis::IdentityPoints(const Eigen::VectorXd& identity) const {
  GOMBF_CHECK(identity.size() <= num_identities(), "landmark basis: {} identity coefficients, model has {}",
              identity.size(), num_identities());
  Eigen::VectorXd points = neutral_;
  if (identity.size() > 0) points.noalias() += identity_basis_.leftCols(identity.size()) * identity;
  return points;
}

Eigen::Matrix3Xd LandmarkBasis::Points(const Eigen::VectorXd& identity, const Eigen::VectorXd& expression) const {
  GOMBF_CHECK(expression.size() == num_expressions(), "landmark basis: {} expression weights, model has {}",
              expression.size(), num_expressions());
  Eigen::VectorXd flat = IdentityPoints(identity);
  flat.noalias() += expression_basis_ * expression;
  return Eigen::Map<const Eigen::Matrix3Xd>(flat.data(), 3, num_points());
}

PersonalizedLandmarkBasis::PersonalizedLandmarkBasis(const LandmarkBasis& basis, const Eigen::VectorXd& identity)
    : basis_(&basis), identity_(identity), identity_points_(basis.IdentityPoints(identity)) {}

Eigen::Matrix3Xd PersonalizedLandmarkBasis::Points(const Eigen::VectorXd& expression) const {
  Eigen::Matrix3Xd points(3, basis_->num_points());
  Points(expression, points);
  return points;
}

void PersonalizedLandmarkBasis::Points(const Eigen::VectorXd& expression, Eigen::Matrix3Xd& points) const {
  GOMBF_CHECK(expression.size() == basis_->num_expressions(), "landmark basis: {} expression weights, model has {}",
              expression.size(), basis_->num_expressions());
  points.resize(3, basis_->num_points());
  Eigen::Map<Eigen::VectorXd> flat(points.data(), points.size());
  flat = identity_points_;
  flat.noalias() += basis_->expression_basis() * expression;
}

}  // namespace gombf
