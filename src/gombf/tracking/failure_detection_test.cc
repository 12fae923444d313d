#include "gombf/tracking/failure_detection.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <limits>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/io/pts.h"
#include "test_support.h"

namespace gombf {
namespace {

// A plausible 68-point shape: eyes 60 px apart around (cx, cy).
Landmarks2D ShapeAt(double cx, double cy, double scale = 1.0) {
  Landmarks2D shape;
  for (int i = 0; i < kNumLandmarks; ++i) {
    const double a = 2.0 * 3.14159265358979 * i / kNumLandmarks;
    shape.col(i) << cx + scale * 45 * std::cos(a), cy + scale * 55 * std::sin(a);
  }
  shape.col(kRightEyeOuterCorner) << cx - scale * 30, cy - scale * 15;
  shape.col(kLeftEyeOuterCorner) << cx + scale * 30, cy - scale * 15;
  return shape;
}

MotionVector FrontalMotion(int m_exp, double tz = 60) {
  MotionVector motion(m_exp);
  motion.translation_cm() << 0, 0, tz;
  return motion;
}

TEST(FailureDetection, StartSpreadIsTheRmsStdInEyeDistances) {
  const Landmarks2D base = ShapeAt(100, 100);
  std::vector<Landmarks2D> same(5, base);
  EXPECT_NEAR(StartSpread(same), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(StartSpread(std::span<const Landmarks2D>(same.data(), 1)), 0.0);
  // Two results ±(3, 4) px from the mean at every point: per-point std 5 px; eye distance 60 px.
  Landmarks2D plus = base, minus = base;
  plus.colwise() += Eigen::Vector2d(3, 4);
  minus.colwise() -= Eigen::Vector2d(3, 4);
  const std::vector<Landmarks2D> two = {plus, minus};
  EXPECT_NEAR(StartSpread(two), 5.0 / 60.0, 1e-12);
}

TEST(FailureDetection, RampAndCombination) {
  EXPECT_DOUBLE_EQ(RampScore(0.5, 0.0, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(RampScore(2.0, 0.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(RampScore(0.05, 0.10, 0.02), 0.625);  // decreasing ramp (spread)
  EXPECT_DOUBLE_EQ(RampScore(std::numeric_limits<double>::quiet_NaN(), 0.0, 1.0), 0.0);
  FailureDetectionOptions options;
  ConfidenceParts parts;
  parts.spread = 0.085;  // halfway between good 0.02 and bad 0.15
  parts.appearance_known = true;
  parts.appearance_ncc = 0.9;
  CombineConfidence(parts, options);
  EXPECT_NEAR(parts.confidence, 0.5, 1e-12);  // the weaker evidence
  parts.appearance_ncc = 0.4;                 // a quarter of the way from 0.30 to 0.70
  CombineConfidence(parts, options);
  EXPECT_NEAR(parts.confidence, 0.25, 1e-12);
  parts.sane = false;
  CombineConfidence(parts, options);
  EXPECT_EQ(parts.confidence, 0.0);
}

TEST(FailureDetection, SanityNamesTheProblem) {
  FailureDetectionOptions options;
  const int m_exp = 3;
  const Landmarks2D inside = ShapeAt(320, 240);
  EXPECT_EQ(SanityProblem(FrontalMotion(m_exp), inside, 640, 480, options), "");
  MotionVector nan = FrontalMotion(m_exp);
  nan.expression()[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(SanityProblem(nan, inside, 640, 480, options).find("non-finite"), std::string::npos);
  EXPECT_NE(SanityProblem(FrontalMotion(m_exp, -5), inside, 640, 480, options).find("behind"), std::string::npos);
  EXPECT_NE(SanityProblem(FrontalMotion(m_exp), ShapeAt(650, 240), 640, 480, options).find("inside"),
            std::string::npos);
  EXPECT_NE(SanityProblem(FrontalMotion(m_exp), ShapeAt(320, 240, 0.1), 640, 480, options).find("small"),
            std::string::npos);
  EXPECT_NE(SanityProblem(FrontalMotion(m_exp), ShapeAt(320, 240, 12), 640, 480, options).find("larger"),
            std::string::npos);
  MotionVector turned = FrontalMotion(m_exp);
  turned.rotation()[0] = Radians(120);
  EXPECT_NE(SanityProblem(turned, inside, 640, 480, options).find("yaw"), std::string::npos);
}

TEST(FailureDetection, OptionsAreValidated) {
  FailureDetectionOptions options;
  options.spread_bad = 0.01;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.patch_size = 4;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.appearance_good = 0.1;
  EXPECT_THROW(AppearanceModel model(options), Error);
}

// Textured background: the same shape placed on its own texture correlates perfectly, a shape moved
// onto other texture does not.
TEST(FailureDetection, AppearanceSeparatesTheLearntPatchFromElsewhere) {
  cv::Mat noise(480, 640, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 4.0);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  AppearanceModel model;
  const Landmarks2D here = ShapeAt(200, 200);
  EXPECT_EQ(model.Correlation(model.CanonicalPatch(noise, here)), 1.0);  // nothing learnt: unknown
  model.Learn(model.CanonicalPatch(noise, here));
  EXPECT_TRUE(model.has_mean());
  EXPECT_NEAR(model.Correlation(model.CanonicalPatch(noise, here)), 1.0, 1e-5);
  // Small similarity changes of the landmarks keep the same patch content.
  Landmarks2D nudged = ShapeAt(201, 199, 1.02);
  EXPECT_GT(model.Correlation(model.CanonicalPatch(noise, nudged)), 0.85);
  const double elsewhere = model.Correlation(model.CanonicalPatch(noise, ShapeAt(450, 300)));
  EXPECT_LT(elsewhere, 0.4);
  // A shape half outside the image sees black border: low correlation too.
  EXPECT_LT(model.Correlation(model.CanonicalPatch(noise, ShapeAt(630, 200))), 0.5);
}

TEST(FailureDetection, AppearanceOnARealFaceVersusItsBackground) {
  GOMBF_REQUIRE_SHARED(dir, "data/faces/helen-train");
  const cv::Mat grey = cv::imread((dir / "100032540_1.jpg").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(grey.empty());
  const Landmarks2D face = ReadPts(dir / "100032540_1.pts");
  AppearanceModel model;
  model.Learn(model.CanonicalPatch(grey, face));
  // The same face, landmarks shifted by 3% of the eye distance: still the face.
  const double eye = OuterEyeCornerDistance(face);
  Landmarks2D shifted = face;
  shifted.colwise() += Eigen::Vector2d(0.03 * eye, 0.02 * eye);
  EXPECT_GT(model.Correlation(model.CanonicalPatch(grey, shifted)), 0.8);
  // Landmarks moved one face width to the side (the crop is 2× the landmark box): background.
  Landmarks2D off = face;
  off.colwise() += Eigen::Vector2d(1.6 * eye, 0);
  EXPECT_LT(model.Correlation(model.CanonicalPatch(grey, off)), 0.4);
}

}  // namespace
}  // namespace gombf
