#include "gombf/regression/training_views.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "gombf/core/landmarks.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/projection/face_projection.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/training_pairs.h"
#include "error_message.h"

namespace gombf {
namespace {

// A scaled view's labels are exact: the model projected with the view's camera, plus the view's D,
// lands on the view's landmarks as it did in the original (to the sub-pixel rounding of the size).
TEST(TrainingViews, ScaledSampleKeepsTheFitExact) {
  const FaceModel model = testing::ProceduralFaceModel();
  const LandmarkBasis basis(model);
  const testing::ProceduralSet data = testing::MakeProceduralSet(model, 3, 4, 200, 160);
  for (double origin : {0.0, 1.0}) {
    TrainingSample sample = data.set.samples[1];
    sample.pixel_origin = origin;  // the procedural labels are exact in either convention's frame
    const TrainingSample view = ScaledSample(sample, 0.4);
    EXPECT_EQ(view.camera.width, 80);
    EXPECT_EQ(view.camera.height, 64);
    EXPECT_DOUBLE_EQ(view.image_scale, 0.4);
    const PersonalizedLandmarkBasis person(basis, view.identity);
    const Landmarks2D original = ProjectLandmarks(person, TruthMotion(sample), sample.camera, nullptr, true);
    const Landmarks2D scaled = ProjectLandmarks(person, TruthMotion(view), view.camera, nullptr, true);
    EXPECT_LT((original - sample.landmarks_px).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT((scaled - view.landmarks_px).cwiseAbs().maxCoeff(), 1e-6) << "origin " << origin;
    EXPECT_NEAR(OuterEyeCornerDistance(view.landmarks_px), 0.4 * OuterEyeCornerDistance(sample.landmarks_px), 1e-9);
  }
}

TEST(TrainingViews, SampleViewFlipsAndResizes) {
  cv::Mat image(40, 60, CV_8UC1, cv::Scalar(0));
  image(cv::Rect(0, 0, 30, 40)).setTo(200);  // the left half bright
  TrainingSample sample;
  sample.camera.width = 60;
  sample.camera.height = 40;
  sample.mirrored = true;
  cv::Mat view = SampleView(image, sample);
  EXPECT_EQ(view.at<uint8_t>(5, 5), 0);
  EXPECT_EQ(view.at<uint8_t>(5, 55), 200);
  sample.camera.width = 30;
  sample.camera.height = 20;
  sample.image_scale = 0.5;
  view = SampleView(image, sample);
  EXPECT_EQ(view.cols, 30);
  EXPECT_EQ(view.rows, 20);
  EXPECT_EQ(view.at<uint8_t>(5, 27), 200);
  sample.image = "face.jpg";
  sample.image_scale = 0.25;  // says 15 px wide, the label 30: inconsistent
  const std::string message = testing::ErrorMessageOf([&] { SampleView(image, sample); });
  EXPECT_NE(message.find("face.jpg"), std::string::npos) << message;
}

// Views are drawn in the eye-distance range, never enlarged, and the same seed gives the same set.
TEST(TrainingViews, ScaledViewsAreSeededAndInRange) {
  const FaceModel model = testing::ProceduralFaceModel();
  const testing::ProceduralSet data = testing::MakeProceduralSet(model, 12, 2, 400, 400);
  ScaledViewOptions options;
  options.copies = 2;
  options.min_eye_px = 20;
  options.max_eye_px = 40;
  const TrainingSet views = AddScaledViews(data.set, options);
  int scaled = 0;
  for (const auto& sample : views.samples) {
    if (sample.image_scale == 1) continue;
    ++scaled;
    const double eye = OuterEyeCornerDistance(sample.landmarks_px);
    EXPECT_GE(eye, 20 * 0.97);
    EXPECT_LE(eye, 40 * 1.03);
  }
  EXPECT_GT(scaled, 0);
  EXPECT_EQ(views.samples.size() - scaled, data.set.samples.size());  // the originals; no view enlarges
  const TrainingSet again = AddScaledViews(data.set, options);
  ASSERT_EQ(again.samples.size(), views.samples.size());
  for (size_t i = 0; i < views.samples.size(); ++i)
    EXPECT_EQ(again.samples[i].landmarks_px, views.samples[i].landmarks_px);
  options.copies = 0;
  EXPECT_EQ(AddScaledViews(data.set, options).samples.size(), data.set.samples.size());
  options.min_eye_px = 50;
  options.max_eye_px = 10;
  EXPECT_NE(testing::ErrorMessageOf([&] { AddScaledViews(data.set, options); }).find("eye distance range"),
            std::string::npos);
}

// A textured grey image: smooth gradients plus a checker, so blur, noise and JPEG all change it.
cv::Mat TexturedGrey() {
  cv::Mat grey(120, 160, CV_8UC1);
  for (int y = 0; y < grey.rows; ++y)
    for (int x = 0; x < grey.cols; ++x)
      grey.at<uint8_t>(y, x) = static_cast<uint8_t>(40 + x + ((x / 8 + y / 8) % 2) * 40);
  return grey;
}

double MeanAbsDifference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat difference;
  cv::absdiff(a, b, difference);
  return cv::mean(difference)[0];
}

TEST(TrainingViews, PhotometricViewsAreSeededAndOnlyTheirShareIsDegraded) {
  const cv::Mat grey = TexturedGrey();
  PhotometricViewOptions options;
  options.share = 0.5;
  int degraded = 0;
  for (int i = 0; i < 200; ++i) {
    const cv::Mat view = PhotometricView(grey, options, i);
    ASSERT_EQ(view.size(), grey.size());
    ASSERT_EQ(view.type(), CV_8UC1);
    EXPECT_EQ(MeanAbsDifference(view, PhotometricView(grey, options, i)), 0.0) << "view " << i << " is not seeded";
    if (MeanAbsDifference(view, grey) > 0) ++degraded;
  }
  EXPECT_GT(degraded, 70);  // binomial(200, 0.5): 100 ± 7
  EXPECT_LT(degraded, 130);
  // Another seed draws other views; share 0 leaves every view alone.
  PhotometricViewOptions other = options;
  other.seed = 2;
  int differ = 0;
  for (int i = 0; i < 50; ++i)
    differ += MeanAbsDifference(PhotometricView(grey, options, i), PhotometricView(grey, other, i)) > 0;
  EXPECT_GT(differ, 10);
  options.share = 0;
  for (int i = 0; i < 20; ++i) EXPECT_EQ(MeanAbsDifference(PhotometricView(grey, options, i), grey), 0.0);
}

// Every view drawn (share 1) with every degradation off: each test turns one on.
PhotometricViewOptions EveryViewUntouched() {
  // clang-format off
  return {.share = 1, .max_contrast_change = 0, .max_blur_sigma = 0, .max_noise_sigma = 0, .min_jpeg_quality = 100};
  // clang-format on
}

// Contrast alone is gain · x + (1 − gain) · mean: the mean grey stays, differences scale by the gain.
TEST(TrainingViews, PhotometricContrastKeepsTheMeanAndScalesDifferences) {
  const cv::Mat grey = TexturedGrey();
  PhotometricViewOptions options = EveryViewUntouched();
  options.max_contrast_change = 0.3;
  for (int i = 0; i < 10; ++i) {
    const cv::Mat view = PhotometricView(grey, options, i);
    EXPECT_NEAR(cv::mean(view)[0], cv::mean(grey)[0], 0.6) << i;
    // The checker's step of 40 grey levels becomes 40 · gain.
    const double step = view.at<uint8_t>(0, 8) - view.at<uint8_t>(0, 7);
    EXPECT_GE(step, 40 * 0.7 - 1.5) << i;
    EXPECT_LE(step, 40 * 1.3 + 1.5) << i;
  }
}

// Noise alone has a σ within the range; blur alone smooths the checker's edges; JPEG alone changes pixels.
TEST(TrainingViews, PhotometricNoiseBlurAndJpegEachDegrade) {
  const cv::Mat grey = TexturedGrey();
  const PhotometricViewOptions none = EveryViewUntouched();
  EXPECT_EQ(MeanAbsDifference(PhotometricView(grey, none, 3), grey), 0.0);
  PhotometricViewOptions noise = none;
  noise.max_noise_sigma = 8;
  double largest_sigma = 0;
  for (int i = 0; i < 20; ++i) {
    cv::Mat difference;
    PhotometricView(grey, noise, i).convertTo(difference, CV_32F);
    cv::Mat original;
    grey.convertTo(original, CV_32F);
    cv::Scalar mean, sigma;
    cv::meanStdDev(difference - original, mean, sigma);
    EXPECT_LE(sigma[0], 8.3) << i;
    EXPECT_NEAR(mean[0], 0, 0.3) << i;
    largest_sigma = std::max(largest_sigma, sigma[0]);
  }
  EXPECT_GT(largest_sigma, 5);  // 20 draws of U[0, 8]
  PhotometricViewOptions blur = none;
  blur.max_blur_sigma = 2;
  int softened = 0;
  for (int i = 0; i < 10; ++i) {
    const cv::Mat view = PhotometricView(grey, blur, i);
    softened += std::abs(view.at<uint8_t>(4, 8) - view.at<uint8_t>(4, 7)) < 38;  // the checker step was 40 + 1
  }
  EXPECT_GE(softened, 7);
  PhotometricViewOptions jpeg = none;
  jpeg.min_jpeg_quality = 40;
  const double changed = MeanAbsDifference(PhotometricView(grey, jpeg, 1), grey);
  EXPECT_GT(changed, 0.2);
  EXPECT_LT(changed, 8);
}

TEST(TrainingViews, BadPhotometricOptionsAreRefusedByName) {
  PhotometricViewOptions options;
  options.share = 1.5;
  EXPECT_EQ(testing::ErrorMessageOf([&] { options.Validate(); }), "photometric views: share 1.5 must be in [0, 1]");
  options = {};
  options.min_jpeg_quality = 97;
  EXPECT_EQ(testing::ErrorMessageOf([&] { options.Validate(); }),
            "photometric views: JPEG quality 97 must be in [1, 95], or 100 for none");
  options = {};
  options.max_noise_sigma = std::nan("");
  EXPECT_EQ(testing::ErrorMessageOf([&] { options.Validate(); }),
            "photometric views: noise σ nan must be in [0, 64] grey levels");
}

}  // namespace
}  // namespace gombf
