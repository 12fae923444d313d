#include "gombf/synthesis/image_synthesis.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/render/face_renderer.h"
#include "gombf/render/scene_spec.h"
#include "gombf/synthesis/face_transfer.h"
#include "gombf/synthesis/video_synthesis.h"
#include "model_fixture.h"

namespace gombf {
namespace {

ImageSynthesisOptions SmallRun(SynthStyle style, const std::filesystem::path& out, int threads) {
  ImageSynthesisOptions options;
  options.style = style;
  options.count = 6;
  options.size = 128;
  options.seed = 42;
  options.out_dir = out;
  options.threads = threads;
  options.show_progress = false;
  return options;
}

// Re-renders a sample from its labels and checks the labels against the render: the landmarks are the
// projections of the posed landmark vertices, and each lies on (or right beside) the drawn face.
void ExpectLabelsMatchRender(const FaceModel& model, const TrainingSample& sample) {
  const LandmarkBasis* basis = testing::TestLandmarkBasis();
  const PinholeCamera camera = sample.camera;
  const EulerAngles rotation = sample.rotation;
  LandmarkSelection selection;
  const Landmarks2D exact =
      ExactLandmarks(*basis, sample.identity, sample.expression, rotation, sample.translation_cm, camera, &selection);
  EXPECT_LT((exact - sample.landmarks_px).cwiseAbs().maxCoeff(), 1e-9) << sample.image;
  FaceRenderer renderer(model);
  FaceRenderRequest request;
  request.identity = sample.identity.cast<float>();
  request.expression = sample.expression.cast<float>();
  request.R_cam_from_model = CameraFromModelRotation(rotation);
  request.translation_cm = sample.translation_cm;
  RenderTarget target;
  renderer.Render(request, Lighting::Unlit(), camera, target);
  for (int i = 0; i < kNumLandmarks; ++i) {
    const Eigen::Vector3f p = renderer.mesh().positions_in_cam.col(basis->vertex_ids()[selection[i]]);
    const Eigen::Vector2d projected = camera.Project(Eigen::Vector3d(p.cast<double>()));
    EXPECT_LT((projected - sample.landmarks_px.col(i)).norm(), 0.02) << "landmark " << i + 1 << " of " << sample.image;
    const int x = static_cast<int>(std::lround(projected.x())), y = static_cast<int>(std::lround(projected.y()));
    if (x < 1 || y < 1 || x >= camera.width - 1 || y >= camera.height - 1) continue;
    bool covered = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) covered |= target.Covered(x + dx, y + dy);
    EXPECT_TRUE(covered) << "landmark " << i + 1 << " of " << sample.image << " is off the face";
  }
}

TEST(ImageSynthesis, SameSeedGivesIdenticalBytesForAnyThreadCount) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const auto one = testing::ScratchDir("synth-phong-1");
  const auto two = testing::ScratchDir("synth-phong-2");
  const ImageSynthesisReport a = SynthesizeImages(model, SmallRun(SynthStyle::kPhong, one, 1));
  const ImageSynthesisReport b = SynthesizeImages(model, SmallRun(SynthStyle::kPhong, two, 2));
  ASSERT_EQ(a.images, 6);
  ASSERT_EQ(b.images, 6);
  const TrainingSet set_a = ReadTrainingSet(a.training_set), set_b = ReadTrainingSet(b.training_set);
  ASSERT_EQ(set_a.samples.size(), set_b.samples.size());
  EXPECT_EQ(set_a.model_fingerprint, model.Fingerprint());
  for (size_t i = 0; i < set_a.samples.size(); ++i) {
    EXPECT_EQ(ReadFileBytes(set_a.samples[i].image), ReadFileBytes(set_b.samples[i].image)) << "image " << i;
    EXPECT_EQ(set_a.samples[i].landmarks_px, set_b.samples[i].landmarks_px);
    EXPECT_EQ(set_a.samples[i].source, "synth-phong");
    EXPECT_EQ(set_a.samples[i].fit_residual, 0.0);
    EXPECT_EQ(set_a.samples[i].displacement_px, Landmarks2D::Zero());
  }
  // A different seed gives different images.
  ImageSynthesisOptions other = SmallRun(SynthStyle::kPhong, testing::ScratchDir("synth-phong-3"), 2);
  other.seed = 43;
  other.count = 1;
  const ImageSynthesisReport c = SynthesizeImages(model, other);
  EXPECT_NE(ReadFileBytes(ReadTrainingSet(c.training_set).samples[0].image), ReadFileBytes(set_a.samples[0].image));
}

TEST(ImageSynthesis, PhongAndIblLabelsAgreeWithTheRenderedFace) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  for (SynthStyle style : {SynthStyle::kPhong, SynthStyle::kIbl}) {
    const auto out = testing::ScratchDir(std::string("synth-labels-") + std::string(SynthStyleName(style)));
    ImageSynthesisOptions options = SmallRun(style, out, 2);
    options.count = 4;
    options.size = 160;
    const ImageSynthesisReport report = SynthesizeImages(model, options);
    const TrainingSet set = ReadTrainingSet(report.training_set);
    ASSERT_EQ(set.samples.size(), 4u);
    EXPECT_TRUE(std::filesystem::exists(report.contact_sheet));
    for (const TrainingSample& sample : set.samples) {
      const cv::Mat image = ReadImage(sample.image);
      EXPECT_EQ(image.cols, 160);
      ExpectLabelsMatchRender(model, sample);
    }
  }
}

TEST(ImageSynthesis, TransferMovesALabelledFaceWithExactLabels) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  // Sources: a small phong set (labelled images of this model).
  ImageSynthesisOptions source_options = SmallRun(SynthStyle::kPhong, testing::ScratchDir("synth-transfer-src"), 2);
  source_options.count = 2;
  source_options.size = 160;
  const ImageSynthesisReport sources = SynthesizeImages(model, source_options);
  ImageSynthesisOptions options = SmallRun(SynthStyle::kTransfer, testing::ScratchDir("synth-transfer"), 2);
  options.count = 3;
  options.source = sources.training_set;
  const ImageSynthesisReport report = SynthesizeImages(model, options);
  const TrainingSet set = ReadTrainingSet(report.training_set);
  const TrainingSet source_set = ReadTrainingSet(sources.training_set);
  ASSERT_EQ(set.samples.size(), 3u);
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const TrainingSample& sample = set.samples[i];
    const TrainingSample& source = source_set.samples[i % source_set.samples.size()];
    EXPECT_EQ(sample.source, "synth-transfer");
    EXPECT_EQ(sample.camera.width, source.camera.width);
    EXPECT_EQ(sample.identity, source.identity);  // same person, new pose and expression
    EXPECT_GT((sample.rotation.AsVector() - source.rotation.AsVector()).norm(), 1e-6);
    ExpectLabelsMatchRender(model, sample);
  }
  options.source = testing::ScratchDir("synth-transfer-missing") / "none.gds";
  EXPECT_THROW(SynthesizeImages(model, options), Error);
}

TEST(PiecewiseAffineWarp, IdentityAndTranslation) {
  cv::Mat image(80, 100, CV_8UC3, cv::Scalar::all(0));
  cv::rectangle(image, cv::Rect(40, 30, 10, 10), cv::Scalar(255, 255, 255), cv::FILLED);
  const std::vector<cv::Point2f> points = {{35, 25}, {55, 25}, {55, 45}, {35, 45}, {45, 35}};
  const cv::Mat same = PiecewiseAffineWarp(image, points, points);
  EXPECT_EQ(cv::norm(same, image, cv::NORM_INF), 0.0);
  std::vector<cv::Point2f> moved = points;
  for (auto& p : moved) p += cv::Point2f(6, 4);
  const cv::Mat warped = PiecewiseAffineWarp(image, points, moved);
  EXPECT_EQ(warped.at<cv::Vec3b>(37, 51), cv::Vec3b(255, 255, 255));  // (45, 33) moved by (6, 4)
  EXPECT_EQ(warped.at<cv::Vec3b>(5, 5), cv::Vec3b(0, 0, 0));          // the border stays
}

TEST(VideoSynthesis, WritesThe300VwLayoutWithExactLabelsAndSmoothMotion) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  VideoSynthesisOptions options;
  options.width = 160;
  options.height = 120;
  options.frames = 8;
  options.out_dir = testing::ScratchDir("synth-video");
  options.threads = 2;
  const VideoSynthesisReport report = SynthesizeVideo(model, options);
  EXPECT_EQ(report.frames, 8);
  const PinholeCamera camera = PinholeCamera::Default(160, 120);
  const std::vector<FaceState> states = SampleVideoTrajectory(model, camera, options);
  for (int f = 0; f < 8; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d", f + 1);
    EXPECT_TRUE(std::filesystem::exists(options.out_dir / "imgs" / (std::string(name) + ".jpg")));
    const Landmarks2D pts = ReadPts(options.out_dir / "annot" / (std::string(name) + ".pts"));
    const Landmarks2D exact =
        ExactLandmarks(*testing::TestLandmarkBasis(), states[f].identity.cast<double>(),
                       states[f].expression.cast<double>(), states[f].rotation, states[f].translation_cm, camera);
    EXPECT_LT((pts - exact).cwiseAbs().maxCoeff(), 1e-9);
    if (f > 0) {
      // 25 fps: the head turns by at most a few degrees per frame.
      EXPECT_LT(std::abs(Degrees(states[f].rotation.yaw - states[f - 1].rotation.yaw)), 3.0);
    }
  }
  std::ifstream csv(options.out_dir / "ground_truth.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 9);
  std::ifstream json_file(options.out_dir / "identity.json");
  const nlohmann::json info = nlohmann::json::parse(json_file);
  EXPECT_EQ(info["identity"].size(), static_cast<size_t>(model.num_identities()));
  EXPECT_EQ(info["frames"], 8);
  // A held-out identity: another identity seed gives another person.
  VideoSynthesisOptions other = options;
  other.identity_seed += 1;
  EXPECT_NE(SampleVideoTrajectory(model, camera, other)[0].identity, states[0].identity);
}

}  // namespace
}  // namespace gombf
