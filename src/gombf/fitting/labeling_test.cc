#include "gombf/fitting/labeling.h"

#include <gtest/gtest.h>

#include <fstream>

#include "gombf/core/error.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "model_fixture.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

// Three real HELEN faces, one with a .pts of 67 points, one whose image is not an image.
fs::path MakeFolder(const fs::path& helen) {
  const fs::path dir = testing::ScratchDir("label_folder");
  const auto listing = ListFaceFolder(helen);
  for (int i = 0; i < 3; ++i) {
    fs::copy_file(listing.faces[i].image, dir / listing.faces[i].image.filename());
    fs::copy_file(listing.faces[i].pts, dir / listing.faces[i].pts.filename());
  }
  fs::copy_file(listing.faces[3].image, dir / "zz_bad_pts.jpg");
  {
    std::ifstream in(listing.faces[3].pts);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(dir / "zz_bad_pts.pts");
    out << text.substr(0, text.rfind('\n', text.rfind('}') - 2) + 1) << "}\n";  // drop the last point
  }
  { std::ofstream(dir / "zz_broken.jpg") << "not a jpeg"; }
  fs::copy_file(listing.faces[4].pts, dir / "zz_broken.pts");
  return dir;
}

TEST(Labeling, LabelsHumanAnnotationsAndSkipsBadFilesByName) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path dir = MakeFolder(helen);
  LabelOptions options;
  options.progress = false;
  options.threads = 2;
  options.overlay_dir = testing::ScratchDir("label_overlay");
  const LabelReport report = LabelImages(model, *testing::TestLandmarkBasis(), dir, options);
  EXPECT_EQ(report.images_considered, 5u);
  ASSERT_EQ(report.set.samples.size(), 3u);
  ASSERT_EQ(report.skipped.size(), 2u);
  EXPECT_EQ(report.skipped[0].image.filename(), "zz_bad_pts.jpg");
  EXPECT_NE(report.skipped[0].reason.find("bad annotation"), std::string::npos) << report.skipped[0].reason;
  EXPECT_EQ(report.skipped[1].image.filename(), "zz_broken.jpg");
  EXPECT_NE(report.skipped[1].reason.find("unreadable image"), std::string::npos) << report.skipped[1].reason;
  EXPECT_EQ(report.set.model_fingerprint, model.Fingerprint());
  for (const auto& sample : report.set.samples) {
    EXPECT_EQ(sample.source, "label_folder");
    EXPECT_GT(sample.camera.width, 0);
    EXPECT_LT(sample.fit_residual, 0.06);
    EXPECT_EQ(sample.identity.size(), model.num_identities());
    EXPECT_TRUE((sample.expression.array() >= 0).all() && (sample.expression.array() <= 1).all());
    EXPECT_GT(sample.translation_cm.z(), 0);
  }
  EXPECT_TRUE(fs::exists(report.contact_sheet));
  EXPECT_NE(FormatLabelReport(report).find("zz_broken.jpg"), std::string::npos);

  // Same labels with one thread: the output does not depend on the thread count.
  options.threads = 1;
  options.overlay_dir.clear();
  const LabelReport serial = LabelImages(model, *testing::TestLandmarkBasis(), dir, options);
  ASSERT_EQ(serial.set.samples.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(serial.set.samples[i].image, report.set.samples[i].image);
    EXPECT_EQ(serial.set.samples[i].expression, report.set.samples[i].expression);
    EXPECT_EQ(serial.set.samples[i].displacement_px, report.set.samples[i].displacement_px);
  }
}

// --mirror: each image gets a second sample fitted to its mirrored annotation; the mirrored labels are
// the flipped image's (x → W + 1 − x for .pts, partners swapped), and the head turns the other way.
TEST(Labeling, MirrorAddsTheFlippedFace) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path dir = testing::ScratchDir("label_mirror");
  const auto listing = ListFaceFolder(helen);
  for (int i = 0; i < 2; ++i) {
    fs::copy_file(listing.faces[i].image, dir / listing.faces[i].image.filename());
    fs::copy_file(listing.faces[i].pts, dir / listing.faces[i].pts.filename());
  }
  LabelOptions options;
  options.progress = false;
  options.mirror = true;
  const LabelReport report = LabelImages(model, *testing::TestLandmarkBasis(), dir, options);
  ASSERT_EQ(report.set.samples.size(), 4u);
  for (int i = 0; i < 2; ++i) {
    const TrainingSample& plain = report.set.samples[2 * i];
    const TrainingSample& mirrored = report.set.samples[2 * i + 1];
    EXPECT_FALSE(plain.mirrored);
    EXPECT_TRUE(mirrored.mirrored);
    EXPECT_EQ(mirrored.image, plain.image);
    EXPECT_EQ(mirrored.pixel_origin, 1.0);
    // Outer eye corners swap places: the subject's right corner (37) lands where the flipped left one was.
    EXPECT_DOUBLE_EQ(mirrored.landmarks_px(0, kRightEyeOuterCorner),
                     plain.camera.width + 1 - plain.landmarks_px(0, kLeftEyeOuterCorner));
    EXPECT_DOUBLE_EQ(mirrored.landmarks_px(1, kRightEyeOuterCorner), plain.landmarks_px(1, kLeftEyeOuterCorner));
    EXPECT_NEAR(mirrored.rotation.yaw, -plain.rotation.yaw, 0.06);  // radians (±3.5°)
    EXPECT_NEAR(mirrored.rotation.roll, -plain.rotation.roll, 0.06);
    EXPECT_LT(mirrored.fit_residual, 0.06);
  }
}

TEST(Labeling, DetectionModeReportsNoFaceAndMeasuresTheDetector) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  if (!fs::exists(DefaultShapePredictorPath())) GTEST_SKIP() << "missing " << DefaultShapePredictorPath();
  const fs::path dir = testing::ScratchDir("label_detect");
  const auto listing = ListFaceFolder(helen);
  fs::copy_file(listing.faces[0].image, dir / "a.jpg");
  fs::copy_file(listing.faces[0].pts, dir / "a.pts");
  WriteImage(dir / "b_blank.png", cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128)));
  LabelOptions options;
  options.source = LabelSource::kDetect;
  options.progress = false;
  const LabelReport report = LabelImages(model, *testing::TestLandmarkBasis(), dir, options);
  ASSERT_EQ(report.set.samples.size(), 1u);
  ASSERT_EQ(report.skipped.size(), 1u);
  EXPECT_EQ(report.skipped[0].image.filename(), "b_blank.png");
  EXPECT_EQ(report.skipped[0].reason, "no face found");
  EXPECT_EQ(report.annotated_images, 1u);
  EXPECT_EQ(report.annotated_faces_found, 1u);
  EXPECT_LT(report.detection_error.mean, 0.08);  // dlib on a frontal HELEN face
}

TEST(Labeling, ThreeDimensionalMatLabels) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(aflw, "data/aflw2000-sample");
  LabelOptions options;
  options.source = LabelSource::kMat;
  options.progress = false;
  const LabelReport report = LabelImages(model, *testing::TestLandmarkBasis(), aflw, options);
  EXPECT_EQ(report.images_considered, 4u);
  ASSERT_EQ(report.set.samples.size(), 4u) << FormatLabelReport(report);
  for (const auto& sample : report.set.samples) {
    EXPECT_EQ(sample.camera.width, 450);
    // Measured 0.04–0.05 on the three near-frontal faces and 0.135 on the 55° profile (image00251).
    EXPECT_LT(sample.fit_residual, 0.16) << sample.image;
  }
}

TEST(Labeling, RejectsBadOptions) {
  LabelOptions options;
  options.threads = -1;
  EXPECT_THROW(options.Validate(), Error);
  options = {};
  options.source = LabelSource::kDetect;
  options.detector.cascade = "no_such_cascade.xml";
  try {
    options.Validate();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_cascade.xml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gombf
