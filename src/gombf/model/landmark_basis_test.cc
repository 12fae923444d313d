#include "gombf/model/landmark_basis.h"

#include <gtest/gtest.h>

#include "gombf/core/error.h"
#include "gombf/core/random.h"
#include "model_fixture.h"

namespace gombf {
namespace {

Eigen::VectorXd RandomVector(Rng& rng, int size, double low, double high) {
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) v[i] = UniformDouble(rng, low, high);
  return v;
}

TEST(LandmarkBasis, PointsEqualTheFullMeshAtTheirVertices) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  EXPECT_EQ(basis.num_identities(), model.num_identities());
  EXPECT_EQ(basis.num_expressions(), model.num_expressions());
  // The 68 landmark vertices plus the contour candidates, each once.
  EXPECT_GT(basis.num_points(), kNumLandmarks);
  Rng rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd identity = 2.0 * RandomVector(rng, model.num_identities(), -1, 1);
    const Eigen::VectorXd expression = RandomVector(rng, model.num_expressions(), 0, 1);
    const Eigen::Matrix3Xf mesh = model.Vertices(identity.cast<float>(), expression.cast<float>());
    const Eigen::Matrix3Xd points = basis.Points(identity, expression);
    const PersonalizedLandmarkBasis personal(basis, identity);
    const Eigen::Matrix3Xd personal_points = personal.Points(expression);
    for (int i = 0; i < basis.num_points(); ++i) {
      const Eigen::Vector3d expected = mesh.col(basis.vertex_ids()[i]).cast<double>();
      EXPECT_LT((points.col(i) - expected).norm(), 1e-4) << "point " << i;
      EXPECT_LT((personal_points.col(i) - points.col(i)).norm(), 1e-9) << "point " << i;
    }
    // A shorter identity vector means the remaining coefficients are zero.
    const Eigen::VectorXd few = identity.head(10);
    Eigen::VectorXd padded = Eigen::VectorXd::Zero(model.num_identities());
    padded.head(10) = few;
    EXPECT_LT((basis.Points(few, expression) - basis.Points(padded, expression)).norm(), 1e-9);
  }
  for (int i = 0; i < kNumLandmarks; ++i)
    EXPECT_EQ(basis.vertex_ids()[basis.landmark_points()[i]], model.landmark_vertex_ids[i]);
  for (int j = 0; j < kNumJawLandmarks; ++j) {
    ASSERT_FALSE(basis.contour_points()[j].empty());
    EXPECT_EQ(basis.contour_points()[j][0], basis.landmark_points()[j]);
    EXPECT_EQ(basis.contour_points()[j].size(), model.contour_lines[j].vertex_ids.size());
  }
}

TEST(LandmarkBasis, SidesFollowTheModelX) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const auto& side = testing::TestLandmarkBasis()->landmark_side();
  for (int j = 0; j < kChin; ++j) EXPECT_EQ(side[j], -1) << j;  // iBUG 1..8: subject's right, model −x
  EXPECT_EQ(side[kChin], 0);
  for (int j = kChin + 1; j < kNumJawLandmarks; ++j) EXPECT_EQ(side[j], 1) << j;
  EXPECT_EQ(side[kRightEyeOuterCorner], -1);
  EXPECT_EQ(side[kLeftEyeOuterCorner], 1);
  for (int i : {27, 28, 29, 30, 33, 51, 57, 62, 66}) EXPECT_EQ(side[i], 0) << i;
  const auto& mirror = MirroredLandmarkIndex();
  for (int i = 0; i < kNumLandmarks; ++i) EXPECT_EQ(side[i], -side[mirror[i]]) << i;
}

TEST(LandmarkBasis, WrongCoefficientCountsAreRejected) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis& basis = *testing::TestLandmarkBasis();
  EXPECT_THROW(basis.Points(Eigen::VectorXd::Zero(101), Eigen::VectorXd::Zero(53)), Error);
  EXPECT_THROW(basis.Points(Eigen::VectorXd::Zero(100), Eigen::VectorXd::Zero(52)), Error);
  const PersonalizedLandmarkBasis personal(basis, Eigen::VectorXd::Zero(100));
  EXPECT_THROW(personal.Points(Eigen::VectorXd::Zero(54)), Error);
}

}  // namespace
}  // namespace gombf
