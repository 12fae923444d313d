#include "gombf/fitting/shape_predictor_training.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>

#include "error_message.h"
#include "gombf/fitting/detail/dlib_conversions.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "gombf/io/training_set.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

// A tiny predictor: a few seconds on 2 cores.
ShapePredictorTrainingOptions TinyOptions(const fs::path& folder) {
  ShapePredictorTrainingOptions options;
  options.face_folders = {folder};
  options.cascade_depth = 6;
  options.num_trees_per_cascade_level = 40;
  options.tree_depth = 3;
  options.oversampling_amount = 5;
  options.feature_pool_size = 200;
  options.num_test_splits = 10;
  options.threads = 2;
  options.progress = false;
  return options;
}

// The first `count` faces of helen-train (image + .pts) copied into a scratch folder, some of them in
// the hold-out, plus one face whose .pts lacks a point and one image that is not an image.
fs::path MakeFolder(const fs::path& helen, size_t count, const std::string& name, bool with_bad_files) {
  const fs::path dir = testing::ScratchDir(name);
  const auto listing = ListFaceFolder(helen);
  for (size_t i = 0; i < count; ++i) {
    fs::copy_file(listing.faces[i].image, dir / listing.faces[i].image.filename());
    fs::copy_file(listing.faces[i].pts, dir / listing.faces[i].pts.filename());
  }
  if (with_bad_files) {
    // Names chosen outside the hold-out, so exclusion does not hide them.
    std::string bad_pts = "zz_bad_pts", broken = "zz_broken";
    while (IsHeldOutImage(bad_pts + ".jpg")) bad_pts += "x";
    while (IsHeldOutImage(broken + ".jpg")) broken += "x";
    fs::copy_file(listing.faces[count].image, dir / (bad_pts + ".jpg"));
    std::ifstream in(listing.faces[count].pts);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(dir / (bad_pts + ".pts")) << text.substr(0, text.rfind('\n', text.rfind('}') - 2) + 1) << "}\n";
    std::ofstream(dir / (broken + ".jpg")) << "not a jpeg";
    fs::copy_file(listing.faces[count].pts, dir / (broken + ".pts"));
  }
  return dir;
}

// The mean shape of the faces in their boxes (what the cascade starts from), placed in each face's box.
std::vector<double> MeanShapeErrors(const std::vector<Landmarks2D>& faces) {
  Landmarks2D mean = Landmarks2D::Zero();
  for (const auto& face : faces) {
    const cv::Rect2d box = DlibBoxFromLandmarks(face);
    mean += ((face.colwise() - Eigen::Vector2d(box.x, box.y)) / box.width);
  }
  mean /= faces.size();
  std::vector<double> errors;
  for (const auto& face : faces) {
    const cv::Rect2d box = DlibBoxFromLandmarks(face);
    const Landmarks2D placed = (mean * box.width).colwise() + Eigen::Vector2d(box.x, box.y);
    errors.push_back(NormalizedLandmarkError(placed, face));
  }
  return errors;
}

double MeanOf(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return sum / values.size();
}

TEST(DlibConversions, PtsPointsAreOneBasedAndDlibPartsZeroBased) {
  // The .pts centre of the top-left pixel is (1, 1); dlib's is (0, 0).
  EXPECT_EQ(detail::DlibPartFromPts({1.0, 1.0}), dlib::point(0, 0));
  EXPECT_EQ(detail::DlibPartFromPts({10.4, 20.6}), dlib::point(9, 20));
  EXPECT_EQ(detail::PtsFromDlibPart(dlib::point(0, 0)), Eigen::Vector2d(1.0, 1.0));
  EXPECT_EQ(detail::PtsFromDlibPart(detail::DlibPartFromPts({57.0, 3.0})), Eigen::Vector2d(57.0, 3.0));
  // Boxes: inclusive integer corners, as LandmarkDetector::Detect has always rounded them.
  const dlib::rectangle box = detail::DlibRectangle(cv::Rect2d(10.2, 20.7, 30, 40));
  EXPECT_EQ(box.left(), 10);
  EXPECT_EQ(box.top(), 21);
  EXPECT_EQ(box.right(), 39);
  EXPECT_EQ(box.bottom(), 60);
}

TEST(ShapePredictorTraining, ValidateNamesTheOptionAndItsRange) {
  const fs::path folder = testing::ScratchDir("validate");
  auto message = [&](auto change) {
    ShapePredictorTrainingOptions options;
    options.face_folders = {folder};
    change(options);
    return testing::ErrorMessageOf([&] { options.Validate(); });
  };
  EXPECT_EQ(message([](auto&) {}), "(no error)");
  EXPECT_EQ(message([](auto& o) { o.face_folders.clear(); }), "shape predictor training: no face folder given");
  EXPECT_EQ(message([&](auto& o) { o.face_folders = {folder / "nope"}; }),
            "shape predictor training: face folder " + (folder / "nope").string() + " is not a folder");
  EXPECT_EQ(message([](auto& o) { o.cascade_depth = 0; }),
            "shape predictor training: cascade_depth 0 must be in 1..100");
  EXPECT_EQ(message([](auto& o) { o.num_trees_per_cascade_level = 0; }),
            "shape predictor training: num_trees_per_cascade_level 0 must be in 1..100000");
  EXPECT_EQ(message([](auto& o) { o.tree_depth = 13; }), "shape predictor training: tree_depth 13 must be in 1..12");
  EXPECT_EQ(message([](auto& o) { o.nu = 0; }), "shape predictor training: nu 0 must be in (0, 1]");
  EXPECT_EQ(message([](auto& o) { o.nu = 1.5; }), "shape predictor training: nu 1.5 must be in (0, 1]");
  EXPECT_EQ(message([](auto& o) { o.oversampling_amount = 0; }),
            "shape predictor training: oversampling_amount 0 must be in 1..1000");
  EXPECT_EQ(message([](auto& o) { o.feature_pool_size = 1; }),
            "shape predictor training: feature_pool_size 1 must be in 2..100000");
  EXPECT_EQ(message([](auto& o) { o.lambda = -1; }), "shape predictor training: lambda -1 must be positive");
  EXPECT_EQ(message([](auto& o) { o.num_test_splits = 0; }),
            "shape predictor training: num_test_splits 0 must be in 1..100000");
  EXPECT_EQ(message([](auto& o) { o.feature_pool_region_padding = -0.5; }),
            "shape predictor training: feature_pool_region_padding -0.5 must be above -0.5");
  EXPECT_EQ(message([](auto& o) { o.threads = -1; }), "shape predictor training: threads -1 must be in 0..256");
  // TrainShapePredictor validates before it reads anything.
  ShapePredictorTrainingOptions bad;
  bad.face_folders = {folder};
  bad.tree_depth = 0;
  EXPECT_EQ(testing::ErrorMessageOf([&] { TrainShapePredictor(bad, folder / "x.dat"); }),
            "shape predictor training: tree_depth 0 must be in 1..12");
  EXPECT_FALSE(fs::exists(folder / "x.dat"));
}

// A tiny predictor on a few HELEN faces: it loads as a LandmarkDetector, predicts its training faces far
// better than the mean shape, without a pixel shift (an off-by-one between .pts and dlib would show as a
// 1 px bias: measured −0.25 / −0.02 px, 1.30 / 1.17 px with the 1 not subtracted), and is written atomically.
TEST(ShapePredictorTraining, TinyPredictorLearnsItsTrainingFaces) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path folder = MakeFolder(helen, 24, "tiny_faces", false);
  const fs::path out_dir = testing::ScratchDir("tiny_out");
  const fs::path out = out_dir / "tiny.dat";
  ShapePredictorTrainingOptions options = TinyOptions(folder);
  options.exclude_holdout = false;
  options.boxes = TrainingBoxSource::kAnnotation;  // the boxes the checks below predict from
  const ShapePredictorTrainingSummary summary = TrainShapePredictor(options, out);
  EXPECT_EQ(summary.annotation_boxes, 48u);
  EXPECT_EQ(summary.haar_boxes, 0u);
  EXPECT_EQ(summary.faces_listed, 24u);
  EXPECT_EQ(summary.images_used, 24u);
  EXPECT_EQ(summary.samples, 48u);
  EXPECT_EQ(summary.held_out_left_out, 0u);
  EXPECT_TRUE(summary.skipped.empty());
  ASSERT_TRUE(fs::is_regular_file(out));
  for (const auto& entry : fs::directory_iterator(out_dir))
    EXPECT_EQ(entry.path().filename(), "tiny.dat") << "left behind: " << entry.path();

  const LandmarkDetector predictor(out);
  std::vector<Landmarks2D> truths;
  std::vector<double> errors;
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();
  for (const auto& face : ListFaceFolder(folder).faces) {
    const cv::Mat grey = ReadImage(face.image, ImageColor::kGray);
    const Landmarks2D truth = LoadFaceAnnotations({folder, {face}, {}}).front().landmarks_px;
    const Landmarks2D predicted = predictor.Detect(grey, DlibBoxFromLandmarks(truth));
    truths.push_back(truth);
    errors.push_back(NormalizedLandmarkError(predicted, truth));
    bias += (predicted - truth).rowwise().mean();
  }
  bias /= truths.size();
  const double mean_shape = MeanOf(MeanShapeErrors(truths));
  const double trained = MeanOf(errors);
  EXPECT_LT(trained, 0.05);
  EXPECT_LT(trained, 0.6 * mean_shape) << "mean shape " << mean_shape;
  EXPECT_LT(bias.cwiseAbs().maxCoeff(), 0.6) << "bias " << bias.transpose() << " px";
  // The summary's training error is the same measurement over the plain and mirrored samples.
  EXPECT_LT(summary.training_error_mean, 0.05);
  EXPECT_LT(summary.training_error_median, 0.05);
  EXPECT_GT(summary.training_seconds, 0);

  // The still evaluation agrees with the loop above.
  const StillEvaluation still =
      EvaluateShapePredictorOnStills(predictor, {folder}, {.selection = HoldoutSelection::kAll, .threads = 2});
  ASSERT_EQ(still.faces.size(), 24u);
  EXPECT_NEAR(still.mean_66, trained, 0.003);  // the loop above decodes grey directly, the evaluation via BGR
}

// Mirroring doubles the samples; the hold-out leaves out exactly the IsHeldOutImage files; bad faces are
// skipped by name; the evaluation's hold-out selection is the complement of training's.
TEST(ShapePredictorTraining, MirrorHoldoutAndSkippedFaces) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path folder = MakeFolder(helen, 20, "holdout_faces", true);
  std::vector<fs::path> expected_held_out;
  size_t listed = 0;
  for (const auto& face : ListFaceFolder(folder).faces) {
    ++listed;
    if (IsHeldOutImage(face.image)) expected_held_out.push_back(face.image);
  }
  ASSERT_GE(expected_held_out.size(), 2u) << "the first 20 helen faces should hold some of the hold-out";
  const fs::path out = testing::ScratchDir("holdout_out") / "p.dat";
  ShapePredictorTrainingOptions options = TinyOptions(folder);
  options.cascade_depth = 1;
  options.num_trees_per_cascade_level = 2;
  options.oversampling_amount = 1;
  options.evaluate_training_error = false;

  const ShapePredictorTrainingSummary mirrored = TrainShapePredictor(options, out);
  EXPECT_EQ(mirrored.faces_listed, listed);
  EXPECT_EQ(mirrored.held_out, expected_held_out);
  EXPECT_EQ(mirrored.held_out_left_out, expected_held_out.size());
  ASSERT_EQ(mirrored.skipped.size(), 2u);
  EXPECT_EQ(mirrored.skipped[0].image.stem().string().substr(0, 9), "zz_bad_pt");
  EXPECT_NE(mirrored.skipped[0].reason.find("bad annotation"), std::string::npos) << mirrored.skipped[0].reason;
  EXPECT_EQ(mirrored.skipped[1].image.stem().string().substr(0, 9), "zz_broken");
  EXPECT_NE(mirrored.skipped[1].reason.find("unreadable image"), std::string::npos) << mirrored.skipped[1].reason;
  EXPECT_EQ(mirrored.images_used, listed - expected_held_out.size() - 2);
  EXPECT_EQ(mirrored.samples, 2 * mirrored.images_used);
  // Haar finds most of these frontal HELEN faces, plain and mirrored; the rest keep the annotation's box.
  EXPECT_EQ(mirrored.haar_boxes + mirrored.annotation_boxes, mirrored.samples);
  EXPECT_GE(mirrored.haar_boxes, mirrored.samples / 2);
  EXPECT_TRUE(std::isnan(mirrored.training_error_mean));
  EXPECT_NE(FormatTrainingSummary(mirrored).find("zz_broken"), std::string::npos);

  options.mirror = false;
  options.boxes = TrainingBoxSource::kAnnotation;  // no Haar pass: faster, and the boxes were checked above
  const ShapePredictorTrainingSummary plain = TrainShapePredictor(options, out);
  EXPECT_EQ(plain.images_used, mirrored.images_used);
  EXPECT_EQ(plain.samples, plain.images_used);

  options.exclude_holdout = false;
  const ShapePredictorTrainingSummary all = TrainShapePredictor(options, out);
  EXPECT_EQ(all.held_out_left_out, 0u);
  EXPECT_EQ(all.images_used, listed - 2);

  const LandmarkDetector predictor(out);
  const StillEvaluation held =
      EvaluateShapePredictorOnStills(predictor, {folder}, {.selection = HoldoutSelection::kHoldoutOnly, .threads = 1});
  ASSERT_EQ(held.faces.size(), expected_held_out.size());
  for (size_t i = 0; i < held.faces.size(); ++i) EXPECT_EQ(held.faces[i].image, expected_held_out[i]);
  EXPECT_TRUE(held.skipped.empty());
  const StillEvaluation rest =
      EvaluateShapePredictorOnStills(predictor, {folder}, {.selection = HoldoutSelection::kTrainingOnly, .threads = 2});
  EXPECT_EQ(rest.faces.size(), listed - expected_held_out.size() - 2);
  EXPECT_EQ(rest.skipped.size(), 2u);
}

// The shipped model on 20 HELEN stills from the Haar-convention box (it has seen them all in training:
// a low error; measured mean 0.03).
TEST(ShapePredictorTraining, EvaluatesTheShippedModelOnStills) {
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  if (!fs::exists(DefaultShapePredictorPath())) GTEST_SKIP() << "missing " << DefaultShapePredictorPath();
  const fs::path folder = MakeFolder(helen, 20, "shipped_faces", false);
  const LandmarkDetector shipped;
  const StillEvaluation all = EvaluateShapePredictorOnStills(shipped, {folder}, {.selection = HoldoutSelection::kAll});
  ASSERT_EQ(all.faces.size(), 20u);
  EXPECT_LT(all.median_66, 0.05);
  EXPECT_LT(all.mean_66, 0.06);
  const StillEvaluation held = EvaluateShapePredictorOnStills(shipped, {folder});
  EXPECT_LT(held.faces.size(), all.faces.size());
  // From the Haar detection (faces Haar misses are reported, not scored) and at webcam scale: still low.
  const StillEvaluation haar =
      EvaluateShapePredictorOnStills(shipped, {folder}, {.selection = HoldoutSelection::kAll, .box = StillBox::kHaar});
  EXPECT_EQ(haar.faces.size() + haar.haar_misses, 20u);
  EXPECT_EQ(haar.skipped.size(), haar.haar_misses);
  EXPECT_GE(haar.faces.size(), 15u);
  EXPECT_LT(haar.median_66, 0.05);
  const StillEvaluation small =
      EvaluateShapePredictorOnStills(shipped, {folder}, {.selection = HoldoutSelection::kAll, .eye_distance_px = 70});
  ASSERT_EQ(small.faces.size(), 20u);
  EXPECT_LT(small.median_66, 0.05);
  EXPECT_EQ(testing::ErrorMessageOf([&] { EvaluateShapePredictorOnStills(shipped, {folder}, {.eye_distance_px = 5}); }),
            "shape predictor evaluation: eye distance 5 px must be 0 (as is) or in 10..1000");
}

}  // namespace
}  // namespace gombf
