#include "gombf/regression/shape_indexed_features.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <limits>

#include "gombf/core/error.h"
#include "testing/procedural_faces.h"

namespace gombf {
namespace {

// A procedural training set's landmark shapes and one of its images.
struct Fixture {
  FaceModel model = testing::ProceduralFaceModel();
  testing::ProceduralSet data = testing::MakeProceduralSet(model, 12, 7, 256, 256);
  std::vector<Landmarks2D> Shapes() const {
    std::vector<Landmarks2D> shapes;
    for (const auto& s : data.set.samples) shapes.push_back(s.landmarks_px);
    return shapes;
  }
};

TEST(FeatureReference, MeanShapeIsNormalisedAndTriangulated) {
  Fixture f;
  const FeatureReference reference = FeatureReference::FromShapes(f.Shapes());
  const Landmarks2D& mean = reference.mean_landmarks;
  EXPECT_NEAR((mean.col(kLeftEyeOuterCorner) - mean.col(kRightEyeOuterCorner)).norm(), 1.0, 1e-9);
  EXPECT_NEAR(mean(1, kLeftEyeOuterCorner) - mean(1, kRightEyeOuterCorner), 0.0, 1e-9);
  EXPECT_LT(mean.rowwise().mean().norm(), 1e-9);
  // A planar triangulation of 68 points in general position has 2n − 2 − h triangles (h: hull points).
  EXPECT_GT(reference.triangles.size(), 100u);
  EXPECT_LT(reference.triangles.size(), 2u * kNumLandmarks);
  // Invariance of the mean to a similarity of every input shape.
  std::vector<Landmarks2D> moved = f.Shapes();
  Eigen::Matrix2d sR;
  sR << 1.3 * std::cos(0.4), -1.3 * std::sin(0.4), 1.3 * std::sin(0.4), 1.3 * std::cos(0.4);
  for (auto& shape : moved) shape = (sR * shape).colwise() + Eigen::Vector2d(40, -7);
  EXPECT_LT((FeatureReference::FromShapes(moved).mean_landmarks - mean).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ShapeIndexedFeatures, SamplingIsSeededAndBarycentric) {
  Fixture f;
  const FeatureReference reference = FeatureReference::FromShapes(f.Shapes());
  const auto a = ShapeIndexedFeatures::Sample(reference, 600, 0.25, 11);
  const auto b = ShapeIndexedFeatures::Sample(reference, 600, 0.25, 11);
  const auto c = ShapeIndexedFeatures::Sample(reference, 600, 0.25, 12);
  ASSERT_EQ(a.size(), 600);
  EXPECT_EQ((a.Positions(reference.mean_landmarks) - b.Positions(reference.mean_landmarks)).norm(), 0.0);
  EXPECT_GT((a.Positions(reference.mean_landmarks) - c.Positions(reference.mean_landmarks)).norm(), 1.0);
  int outside = 0;
  const Eigen::Matrix2Xd positions = a.Positions(reference.mean_landmarks);
  for (int m = 0; m < a.size(); ++m) {
    const auto& point = a.points()[m];
    EXPECT_NEAR(point.weight[0] + point.weight[1] + point.weight[2], 1.0f, 1e-5f);
    if (std::min({point.weight[0], point.weight[1], point.weight[2]}) < -1e-6f) ++outside;
    // Every point lies within the sampling radius of some landmark.
    const double nearest = (reference.mean_landmarks.colwise() - positions.col(m)).colwise().norm().minCoeff();
    EXPECT_LE(nearest, 0.25 + 1e-5);
  }
  // Jaw and brow landmarks are on the hull, so some points fall outside it and keep negative weights.
  EXPECT_GT(outside, 0);
  EXPECT_LT(outside, 300);
}

TEST(ShapeIndexedFeatures, ExtractionIsInvariantToSimilarityTransforms) {
  Fixture f;
  const FeatureReference reference = FeatureReference::FromShapes(f.Shapes());
  const auto features = ShapeIndexedFeatures::Sample(reference, 600, 0.25, 3);
  const Landmarks2D& landmarks = f.data.set.samples[0].landmarks_px;
  // Put the 256² face into the middle of a larger canvas, then rotate by 25°, scale by 1.4, shift.
  cv::Mat canvas(600, 600, CV_8UC1, cv::Scalar(0));
  f.data.grey[0].copyTo(canvas(cv::Rect(172, 172, 256, 256)));
  const Landmarks2D in_canvas = landmarks.colwise() + Eigen::Vector2d(172, 172);
  cv::Mat affine = cv::getRotationMatrix2D(cv::Point2f(300, 300), 25.0, 1.4);
  affine.at<double>(0, 2) += 13.25;
  affine.at<double>(1, 2) -= 9.5;
  cv::Mat warped;
  cv::warpAffine(canvas, warped, affine, canvas.size(), cv::INTER_CUBIC);
  Eigen::Matrix2d A;
  A << affine.at<double>(0, 0), affine.at<double>(0, 1), affine.at<double>(1, 0), affine.at<double>(1, 1);
  const Landmarks2D moved =
      (A * in_canvas).colwise() + Eigen::Vector2d(affine.at<double>(0, 2), affine.at<double>(1, 2));
  std::vector<uint8_t> before(600), after(600);
  features.Extract(canvas, in_canvas, before.data());
  features.Extract(warped, moved, after.data());
  double sum = 0;
  int large = 0;
  for (int m = 0; m < 600; ++m) {
    const int diff = std::abs(int(before[m]) - int(after[m]));
    sum += diff;
    if (diff > 12) ++large;
  }
  // Only interpolation error remains: a few grey levels on average, and few points on sharp edges.
  EXPECT_LT(sum / 600, 3.0);
  EXPECT_LT(large, 20);
  // The positions themselves move exactly with the similarity.
  const Eigen::Matrix2Xd p0 = features.Positions(in_canvas), p1 = features.Positions(moved);
  EXPECT_LT(((A * p0).colwise() + Eigen::Vector2d(affine.at<double>(0, 2), affine.at<double>(1, 2)) - p1)
                .cwiseAbs()
                .maxCoeff(),
            1e-3);
}

TEST(ShapeIndexedFeatures, ExtractClampsToTheImageAndReadsKnownValues) {
  // A horizontal ramp: value = 2x, so bilinear sampling returns 2x exactly.
  cv::Mat ramp(50, 100, CV_8UC1);
  for (int y = 0; y < 50; ++y)
    for (int x = 0; x < 100; ++x) ramp.at<uint8_t>(y, x) = static_cast<uint8_t>(2 * x);
  Landmarks2D landmarks = Landmarks2D::Zero();
  landmarks.col(0) << 10.25, 20;
  landmarks.col(1) << 40.75, 30;
  landmarks.col(2) << -50, 10;  // outside: clamps to x = 0
  landmarks.col(3) << 500, 10;  // outside: clamps to x = 99
  std::vector<ShapeIndexedPoint> points(4);
  for (int k = 0; k < 4; ++k) points[k] = ShapeIndexedPoint{{uint8_t(k), 4, 5}, {1.f, 0.f, 0.f}};
  const ShapeIndexedFeatures features(points);
  uint8_t pixels[4];
  features.Extract(ramp, landmarks, pixels);
  EXPECT_EQ(pixels[0], 21);  // 20.5 rounded
  EXPECT_EQ(pixels[1], 82);  // 81.5 rounded
  EXPECT_EQ(pixels[2], 0);
  EXPECT_EQ(pixels[3], 198);
}

TEST(ShapeIndexedFeatures, EveryVectorLevelGivesTheBaselineBytes) {
  Fixture f;
  const FeatureReference reference = FeatureReference::FromShapes(f.Shapes());
  const auto features = ShapeIndexedFeatures::Sample(reference, 603, 0.4, 5);  // not a multiple of 8 or 16
  cv::Mat image(97, 131, CV_8UC1);
  cv::RNG(7).fill(image, cv::RNG::UNIFORM, 0, 256);
  const cv::Mat region = image(cv::Rect(5, 3, 100, 80));  // rows longer than the region
  const Landmarks2D mean = reference.mean_landmarks;
  // Inside; larger than the image (points beyond every border); pressed into the bottom-right corner
  // (points on the last row and column, where the vector reads would pass the image's end); a NaN.
  std::vector<Landmarks2D> shapes = {(60 * mean).colwise() + Eigen::Vector2d(50, 45),
                                     (400 * mean).colwise() + Eigen::Vector2d(50, 40),
                                     (60 * mean).colwise() + Eigen::Vector2d(125, 92)};
  shapes.push_back(shapes[0]);
  shapes.back()(0, 30) = std::numeric_limits<double>::quiet_NaN();
  for (const cv::Mat& grey : {image, region}) {
    for (size_t k = 0; k < shapes.size(); ++k) {
      std::vector<uint8_t> baseline(features.size()), vector(features.size());
      features.Extract(SimdLevel::kBaseline, grey, shapes[k], baseline.data());
      for (SimdLevel level : {SimdLevel::kAvx2, SimdLevel::kAvx512}) {
        if (!CpuSupports(level)) continue;
        features.Extract(level, grey, shapes[k], vector.data());
        EXPECT_EQ(vector, baseline) << SimdLevelName(level) << ", shape " << k << ", " << grey.cols << " columns";
      }
    }
    // All shapes at once, feature-major (the cascade's batch of starts): 11 shapes, so the last group of
    // 8 lanes is partly padding; the stride leaves room after it.
    std::vector<Landmarks2D> batch;
    for (int n = 0; n < 11; ++n) batch.push_back(shapes[n % shapes.size()]);
    const int stride = 19;
    ShapeIndexedFeatures::BatchScratch scratch;
    for (SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
      if (!CpuSupports(level)) continue;
      std::vector<uint8_t> feature_major(static_cast<size_t>(features.size()) * stride);
      features.ExtractBatch(level, grey, batch, feature_major.data(), stride, scratch);
      for (int n = 0; n < 11; ++n) {
        std::vector<uint8_t> baseline(features.size());
        features.Extract(SimdLevel::kBaseline, grey, batch[n], baseline.data());
        for (int m = 0; m < features.size(); ++m)
          ASSERT_EQ(feature_major[static_cast<size_t>(m) * stride + n], baseline[m])
              << SimdLevelName(level) << " batch, shape " << n << ", point " << m << ", " << grey.cols << " columns";
      }
    }
    std::vector<uint8_t> too_small(static_cast<size_t>(features.size()) * 15);
    try {
      features.ExtractBatch(image, batch, too_small.data(), 15, scratch);
      FAIL() << "a stride below 16 for 11 shapes must fail";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("stride 15 for 11 shapes"), std::string::npos) << e.what();
    }
  }
}

TEST(ShapeIndexedFeatures, SerialisationRoundTripsAndRejectsBadPoints) {
  Fixture f;
  const FeatureReference reference = FeatureReference::FromShapes(f.Shapes());
  const auto features = ShapeIndexedFeatures::Sample(reference, 50, 0.2, 5);
  ByteWriter w;
  features.Serialize(w);
  reference.Serialize(w);
  ByteReader r(w.bytes(), "test");
  const auto back = ShapeIndexedFeatures::Deserialize(r);
  const auto reference_back = FeatureReference::Deserialize(r);
  EXPECT_TRUE(r.AtEnd());
  EXPECT_EQ((back.Positions(reference.mean_landmarks) - features.Positions(reference.mean_landmarks)).norm(), 0.0);
  EXPECT_EQ(reference_back.triangles, reference.triangles);
  // A corner index beyond the 68 landmarks.
  std::vector<uint8_t> bad = w.bytes();
  bad[4] = 200;
  ByteReader rb(bad, "bad.gmbf section FEAT");
  try {
    ShapeIndexedFeatures::Deserialize(rb);
    FAIL() << "accepted a bad corner";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.gmbf section FEAT"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a landmark index"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gombf
