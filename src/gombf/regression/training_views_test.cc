#include "gombf/regression/training_views.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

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

}  // namespace
}  // namespace gombf
