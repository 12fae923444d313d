// The L training expressions nearest to the previous frame's δ (paper IV.C.2): each frame's starts.
//
// Distance between two expressions = mean Euclidean distance (cm) of their 68 3D landmarks on the
// personalised landmark basis, at the frontal landmark points (the contour choice depends on the pose,
// not on the expression, so it is left out of an expression distance). The distinct expressions and the
// landmark rows of the expression basis are taken once per tracker; the 3D landmarks of every training
// expression are computed once per identity (SetPerson, on the first frame of a face: 1958 expressions
// in 1-2 ms); a query is one pass over a structure-of-arrays table (68 × N floats per coordinate),
// vectorised, followed by a partial sort.
//
// Identical training expressions (many real faces are fitted to the same neutral δ) are merged when
// the index is built: L copies of one start would cost L regressions and fake a zero spread.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "gombf/model/landmark_basis.h"

namespace gombf {

class ExpressionNeighbourIndex {
 public:
  ExpressionNeighbourIndex() = default;
  // `training_expressions`: m_exp × N, one training expression per column. Fails if it is empty,
  // its row count differs from the basis's expressions, or it holds a non-finite value.
  // The same, without a person yet: SetPerson must come before a query.
  ExpressionNeighbourIndex(const LandmarkBasis& basis, const Eigen::MatrixXd& training_expressions);
  ExpressionNeighbourIndex(const PersonalizedLandmarkBasis& basis, const Eigen::MatrixXd& training_expressions);

  // The person the distances are measured on (its basis must be the one the index was built with).
  void SetPerson(const PersonalizedLandmarkBasis& person);
  bool has_person() const { return landmark_identity_points_.size() > 0; }

  // Distinct training expressions kept (after merging duplicates).
  int size() const { return static_cast<int>(expressions_.cols()); }
  int num_expressions() const { return static_cast<int>(expressions_.rows()); }
  // Distinct expression i (m_exp).
  Eigen::VectorXd expression(int i) const { return expressions_.col(i); }
  const Eigen::MatrixXd& expressions() const { return expressions_; }

  // The min(count, size()) distinct expressions nearest to `query`, nearest first; ties broken by index
  // so the result is deterministic. `nearest` is resized; `distances_cm` (optional) gets the distances.
  void Nearest(const Eigen::VectorXd& query, int count, std::vector<int>& nearest,
               std::vector<float>* distances_cm = nullptr) const;

  // The mean-landmark distance (cm) between two expressions, computed directly (for tests and docs).
  double Distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const;

 private:
  // The 68 landmarks (model frame, cm) of an expression, as a 3·68 vector x0,y0,z0,x1,...
  Eigen::VectorXd LandmarkPoints(const Eigen::VectorXd& expression) const;

  Eigen::MatrixXd expressions_;                // m_exp × N distinct
  Eigen::MatrixXd landmark_expression_basis_;  // (3·68) × m_exp: rows x0,y0,z0,x1,... of the 68 landmarks
  Eigen::VectorXd landmark_identity_points_;   // 3·68: neutral + B_id α at the landmarks (empty until SetPerson)
  // Structure of arrays: column n holds the 68 x (y, z) coordinates of expression n.
  Eigen::ArrayXXf x_, y_, z_;
  const LandmarkBasis* basis_ = nullptr;
};

}  // namespace gombf
