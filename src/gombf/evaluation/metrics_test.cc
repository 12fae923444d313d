#include "gombf/evaluation/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "error_message.h"

namespace gombf {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Landmarks2D TruthWithEyeDistance(double distance) {
  Landmarks2D truth = Landmarks2D::Zero();
  for (int i = 0; i < kNumLandmarks; ++i) truth.col(i) << i, 2.0 * i;
  truth.col(kRightEyeOuterCorner) << 0, 0;
  truth.col(kLeftEyeOuterCorner) << distance, 0;
  return truth;
}

TEST(Metrics, FrameErrorKnownAnswers) {
  const Landmarks2D truth = TruthWithEyeDistance(50);
  // Every point 5 px off: error 5 / 50 = 0.1 in both subsets.
  Landmarks2D prediction = truth;
  prediction.row(0).array() += 3;
  prediction.row(1).array() += 4;
  EXPECT_NEAR(ComputeFrameError(prediction, truth).error_66, 0.1, 1e-15);
  EXPECT_NEAR(ComputeFrameError(prediction, truth).error_68, 0.1, 1e-15);
  // Only the inner mouth corners off by 34 px: the 66-point error ignores them, the 68-point one is
  // 2 × 34 / 68 / 50 = 0.02.
  prediction = truth;
  prediction(0, kRightInnerMouthCorner) += 34;
  prediction(1, kLeftInnerMouthCorner) -= 34;
  EXPECT_EQ(ComputeFrameError(prediction, truth).error_66, 0.0);
  EXPECT_NEAR(ComputeFrameError(prediction, truth).error_68, 0.02, 1e-15);
  EXPECT_NE(testing::ErrorMessageOf([&] { ComputeFrameError(truth, TruthWithEyeDistance(0)); }).find("coincident"),
            std::string::npos);
  EXPECT_TRUE(std::isinf(MissingFrameError().error_66));
}

TEST(Metrics, AucAndFailureShareKnownAnswers) {
  // AUC@0.08 of {0, 0.04, 0.08, 0.2}: (1 + 0.5 + 0 + 0) / 4 = 0.375.
  const std::vector<double> errors = {0.0, 0.04, 0.08, 0.2};
  EXPECT_NEAR(AreaUnderCed(errors), 0.375, 1e-15);
  const ErrorStatistics stats = SummariseErrors(errors);
  EXPECT_EQ(stats.frames, 4u);
  EXPECT_EQ(stats.missing, 0u);
  EXPECT_NEAR(stats.mean, 0.08, 1e-15);
  EXPECT_NEAR(stats.median, 0.06, 1e-15);
  EXPECT_NEAR(stats.auc, 0.375, 1e-15);
  EXPECT_EQ(stats.failure_share, 0.25);  // 0.08 itself is not a failure
}

TEST(Metrics, MissingFramesAreFailuresButNotInTheMean) {
  const std::vector<double> errors = {0.02, 0.04, kInf, kInf};
  const ErrorStatistics stats = SummariseErrors(errors);
  EXPECT_EQ(stats.missing, 2u);
  EXPECT_NEAR(stats.mean, 0.03, 1e-15);
  EXPECT_TRUE(std::isinf(stats.median));
  EXPECT_EQ(stats.failure_share, 0.5);
  EXPECT_NEAR(stats.auc, (0.75 + 0.5) / 4, 1e-15);
  const ErrorStatistics none = SummariseErrors(std::vector<double>{kInf});
  EXPECT_TRUE(std::isnan(none.mean));
  EXPECT_EQ(none.auc, 0.0);
  EXPECT_TRUE(std::isnan(SummariseErrors({}).auc));
  EXPECT_NE(testing::ErrorMessageOf([] {
              SummariseErrors(std::vector<double>{0.1, NAN});
            }).find("frame 1 is NaN"),
            std::string::npos);
}

TEST(Metrics, CedStepsAndAgreesWithTheExactArea) {
  const std::vector<double> errors = {0.01, 0.03, 0.03, 0.05, 0.07, 0.5, kInf};
  const CedCurve curve = CumulativeErrorDistribution(errors, 0.08, 801);
  ASSERT_EQ(curve.error.size(), 801u);
  EXPECT_EQ(curve.error.front(), 0.0);
  EXPECT_DOUBLE_EQ(curve.error.back(), 0.08);
  EXPECT_EQ(curve.fraction.front(), 0.0);
  EXPECT_NEAR(curve.fraction[300], 3.0 / 7.0, 1e-15);  // e = 0.03: three frames at or below
  EXPECT_NEAR(curve.fraction.back(), 5.0 / 7.0, 1e-15);
  EXPECT_TRUE(std::is_sorted(curve.fraction.begin(), curve.fraction.end()));
  // Trapezoid integration of the sampled curve converges to the closed form.
  double area = 0;
  for (size_t i = 1; i < curve.error.size(); ++i)
    area += 0.5 * (curve.fraction[i] + curve.fraction[i - 1]) * (curve.error[i] - curve.error[i - 1]);
  EXPECT_NEAR(area / 0.08, AreaUnderCed(errors), 1e-3);
}

}  // namespace
}  // namespace gombf
