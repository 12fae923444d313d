#include "gombf/tracking/expression_neighbours.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "gombf/core/error.h"

namespace gombf {

namespace {

// Exact duplicates after rounding to 1e-6: fitted expressions that are "the same" bit for bit or up to
// solver noise. Anything further apart is a different start.
std::vector<int64_t> RoundedKey(const Eigen::VectorXd& expression) {
  std::vector<int64_t> key(expression.size());
  for (int i = 0; i < expression.size(); ++i) key[i] = static_cast<int64_t>(std::llround(expression[i] * 1e6));
  return key;
}

}  // namespace

ExpressionNeighbourIndex::ExpressionNeighbourIndex(const LandmarkBasis& basis,
                                                   const Eigen::MatrixXd& training_expressions)
    : basis_(&basis) {
  const int m_exp = basis.num_expressions();
  GOMBF_CHECK(training_expressions.cols() > 0, "expression neighbours: the tracker holds no training expressions");
  GOMBF_CHECK(training_expressions.rows() == m_exp,
              "expression neighbours: training expressions have {} coefficients, the face model has {}",
              training_expressions.rows(), m_exp);
  GOMBF_CHECK(training_expressions.allFinite(), "expression neighbours: a training expression is not finite");

  std::map<std::vector<int64_t>, int> seen;
  std::vector<int> kept;
  for (int n = 0; n < training_expressions.cols(); ++n)
    if (seen.emplace(RoundedKey(training_expressions.col(n)), n).second) kept.push_back(n);
  expressions_.resize(m_exp, static_cast<int>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) expressions_.col(k) = training_expressions.col(kept[k]);

  landmark_expression_basis_.resize(3 * kNumLandmarks, m_exp);
  for (int i = 0; i < kNumLandmarks; ++i)
    landmark_expression_basis_.middleRows<3>(3 * i) =
        basis.expression_basis().middleRows<3>(3 * basis.landmark_points()[i]);
  // Allocated (and their pages touched) here, with the tracker, not on a face's first frame.
  x_.setZero(kNumLandmarks, size());
  y_.setZero(kNumLandmarks, size());
  z_.setZero(kNumLandmarks, size());
}

ExpressionNeighbourIndex::ExpressionNeighbourIndex(const PersonalizedLandmarkBasis& basis,
                                                   const Eigen::MatrixXd& training_expressions)
    : ExpressionNeighbourIndex(basis.basis(), training_expressions) {
  SetPerson(basis);
}

void ExpressionNeighbourIndex::SetPerson(const PersonalizedLandmarkBasis& person) {
  GOMBF_CHECK(&person.basis() == basis_, "expression neighbours: the person's basis is not the index's");
  const Eigen::Matrix3Xd identity_points = person.Points(Eigen::VectorXd::Zero(num_expressions()));
  landmark_identity_points_.resize(3 * kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i)
    landmark_identity_points_.segment<3>(3 * i) = identity_points.col(basis_->landmark_points()[i]);
  // The landmarks of a block of expressions per product, in a buffer that stays in cache (one column
  // at a time took 11 ms; all columns at once faulted in 3 MB of fresh pages).
  constexpr int kBlock = 64;
  Eigen::MatrixXd points(3 * kNumLandmarks, kBlock);
  for (int first = 0; first < size(); first += kBlock) {
    const int count = std::min(kBlock, size() - first);
    points.leftCols(count).noalias() = landmark_expression_basis_ * expressions_.middleCols(first, count);
    points.leftCols(count).colwise() += landmark_identity_points_;
    for (int n = 0; n < count; ++n)
      for (int i = 0; i < kNumLandmarks; ++i) {
        x_(i, first + n) = static_cast<float>(points(3 * i, n));
        y_(i, first + n) = static_cast<float>(points(3 * i + 1, n));
        z_(i, first + n) = static_cast<float>(points(3 * i + 2, n));
      }
  }
}

Eigen::VectorXd ExpressionNeighbourIndex::LandmarkPoints(const Eigen::VectorXd& expression) const {
  GOMBF_CHECK(has_person(), "expression neighbours: no person set (SetPerson) before a query");
  GOMBF_CHECK(expression.size() == num_expressions(), "expression neighbours: query has {} coefficients, expected {}",
              expression.size(), num_expressions());
  Eigen::VectorXd points = landmark_identity_points_;
  points.noalias() += landmark_expression_basis_ * expression;
  return points;
}

void ExpressionNeighbourIndex::Nearest(const Eigen::VectorXd& query, int count, std::vector<int>& nearest,
                                       std::vector<float>* distances_cm) const {
  GOMBF_CHECK(size() > 0, "expression neighbours: empty index");
  GOMBF_CHECK(count > 0, "expression neighbours: asked for {} neighbours", count);
  const Eigen::VectorXd points = LandmarkPoints(query);
  Eigen::Array<float, kNumLandmarks, 1> qx, qy, qz;
  for (int i = 0; i < kNumLandmarks; ++i) {
    qx[i] = static_cast<float>(points[3 * i]);
    qy[i] = static_cast<float>(points[3 * i + 1]);
    qz[i] = static_cast<float>(points[3 * i + 2]);
  }
  const int total = size();
  // Sum (not mean) of the 68 distances: same order, one division less per candidate.
  std::vector<float> sums(total);
  for (int n = 0; n < total; ++n)
    sums[n] = ((x_.col(n) - qx).square() + (y_.col(n) - qy).square() + (z_.col(n) - qz).square()).sqrt().sum();
  const int wanted = std::min(count, total);
  nearest.resize(total);
  std::iota(nearest.begin(), nearest.end(), 0);
  auto closer = [&](int a, int b) { return sums[a] < sums[b] || (sums[a] == sums[b] && a < b); };
  std::partial_sort(nearest.begin(), nearest.begin() + wanted, nearest.end(), closer);
  nearest.resize(wanted);
  if (distances_cm) {
    distances_cm->resize(wanted);
    for (int k = 0; k < wanted; ++k) (*distances_cm)[k] = sums[nearest[k]] / kNumLandmarks;
  }
}

double ExpressionNeighbourIndex::Distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
  const Eigen::VectorXd pa = LandmarkPoints(a), pb = LandmarkPoints(b);
  double sum = 0;
  for (int i = 0; i < kNumLandmarks; ++i) sum += (pa.segment<3>(3 * i) - pb.segment<3>(3 * i)).norm();
  return sum / kNumLandmarks;
}

}  // namespace gombf
