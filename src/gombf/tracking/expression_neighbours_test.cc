#include "gombf/tracking/expression_neighbours.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "gombf/core/error.h"
#include "gombf/core/random.h"
#include "testing/stand_in_face_models.h"

namespace gombf {
namespace {

Eigen::MatrixXd RandomExpressions(int m_exp, int count, uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd e(m_exp, count);
  for (int i = 0; i < e.size(); ++i) e.data()[i] = UniformDouble(rng);
  return e;
}

// The tracker builds the index once and sets each new person on it: the same answers as an index built
// for that person, and no answer before a person is set.
TEST(ExpressionNeighbours, APersonSetLaterGivesTheIndexBuiltForThatPerson) {
  const FaceModel model = testing::TinyTestFaceModel();
  const LandmarkBasis basis(model);
  const Eigen::MatrixXd training = RandomExpressions(model.num_expressions(), 150, 4);
  const Eigen::VectorXd query = RandomExpressions(model.num_expressions(), 1, 98).col(0);
  ExpressionNeighbourIndex index(basis, training);
  EXPECT_FALSE(index.has_person());
  std::vector<int> nearest;
  EXPECT_THROW(index.Nearest(query, 5, nearest), Error);
  for (double alpha : {0.5, -1.5}) {
    const PersonalizedLandmarkBasis person(basis, Eigen::VectorXd::Constant(model.num_identities(), alpha));
    index.SetPerson(person);
    const ExpressionNeighbourIndex built_for_person(person, training);
    std::vector<int> expected;
    std::vector<float> distances, expected_distances;
    index.Nearest(query, 20, nearest, &distances);
    built_for_person.Nearest(query, 20, expected, &expected_distances);
    EXPECT_EQ(nearest, expected) << "alpha " << alpha;
    EXPECT_EQ(distances, expected_distances) << "alpha " << alpha;
  }
  const LandmarkBasis other_basis(model);
  EXPECT_THROW(index.SetPerson(PersonalizedLandmarkBasis(other_basis, Eigen::VectorXd::Zero(model.num_identities()))),
               Error);
}

TEST(ExpressionNeighbours, MatchesBruteForceOrderAndDistances) {
  const FaceModel model = testing::TinyTestFaceModel();
  const LandmarkBasis basis(model);
  const PersonalizedLandmarkBasis person(basis, Eigen::VectorXd::Constant(model.num_identities(), 0.5));
  const Eigen::MatrixXd training = RandomExpressions(model.num_expressions(), 300, 3);
  const ExpressionNeighbourIndex index(person, training);
  ASSERT_EQ(index.size(), 300);

  const Eigen::VectorXd query = RandomExpressions(model.num_expressions(), 1, 99).col(0);
  std::vector<double> truth(300);
  for (int n = 0; n < 300; ++n) {
    // Brute force from the personalised basis itself: mean distance of the 68 landmark points.
    const Eigen::Matrix3Xd a = person.Points(query), b = person.Points(training.col(n));
    double sum = 0;
    for (int i = 0; i < kNumLandmarks; ++i) {
      const int p = basis.landmark_points()[i];
      sum += (a.col(p) - b.col(p)).norm();
    }
    truth[n] = sum / kNumLandmarks;
  }
  std::vector<int> order(300);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return truth[a] < truth[b]; });

  std::vector<int> nearest;
  std::vector<float> distances;
  index.Nearest(query, 20, nearest, &distances);
  ASSERT_EQ(nearest.size(), 20u);
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(nearest[k], order[k]) << "rank " << k;
    EXPECT_NEAR(distances[k], truth[order[k]], 1e-4 * (1 + truth[order[k]]));
    EXPECT_NEAR(index.Distance(query, training.col(order[k])), truth[order[k]], 1e-9);
  }
  // A training expression is its own nearest neighbour at distance 0.
  index.Nearest(training.col(123), 1, nearest, &distances);
  EXPECT_EQ(nearest[0], 123);
  EXPECT_NEAR(distances[0], 0.0, 1e-5);
}

TEST(ExpressionNeighbours, MergesDuplicatesAndCapsTheCount) {
  const FaceModel model = testing::TinyTestFaceModel();
  const LandmarkBasis basis(model);
  const PersonalizedLandmarkBasis person(basis, Eigen::VectorXd::Zero(model.num_identities()));
  Eigen::MatrixXd training = Eigen::MatrixXd::Zero(model.num_expressions(), 5);
  training(0, 3) = 0.7;  // columns 0, 1, 2, 4 are the same neutral expression
  const ExpressionNeighbourIndex index(person, training);
  EXPECT_EQ(index.size(), 2);
  std::vector<int> nearest;
  index.Nearest(Eigen::VectorXd::Zero(model.num_expressions()), 20, nearest);
  ASSERT_EQ(nearest.size(), 2u);
  EXPECT_DOUBLE_EQ(index.expression(nearest[0]).norm(), 0.0);
  EXPECT_DOUBLE_EQ(index.expression(nearest[1])[0], 0.7);
}

TEST(ExpressionNeighbours, RejectsBadInput) {
  const FaceModel model = testing::TinyTestFaceModel();
  const LandmarkBasis basis(model);
  const PersonalizedLandmarkBasis person(basis, Eigen::VectorXd::Zero(model.num_identities()));
  EXPECT_THROW(ExpressionNeighbourIndex(person, Eigen::MatrixXd(model.num_expressions(), 0)), Error);
  try {
    ExpressionNeighbourIndex(person, Eigen::MatrixXd::Zero(model.num_expressions() + 1, 3));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("coefficients"), std::string::npos) << e.what();
  }
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(model.num_expressions(), 3);
  bad(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ExpressionNeighbourIndex(person, bad), Error);
  const ExpressionNeighbourIndex index(person, Eigen::MatrixXd::Zero(model.num_expressions(), 1));
  std::vector<int> nearest;
  EXPECT_THROW(index.Nearest(Eigen::VectorXd::Zero(2), 1, nearest), Error);
  EXPECT_THROW(index.Nearest(Eigen::VectorXd::Zero(model.num_expressions()), 0, nearest), Error);
}

}  // namespace
}  // namespace gombf
