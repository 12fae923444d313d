// `gombf fit` and `gombf label` end to end: JSON output, the .gds written, and clear non-zero errors for
// an unreadable image, a .pts with the wrong point count and an image without a face.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_run.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "gombf/io/training_set.h"
#include "model_fixture.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

fs::path ModelFile() {
  if (const char* env = std::getenv("GOMBF_MODEL"); env && fs::exists(env)) return env;
  return fs::path(GOMBF_BINARY_DIR) / "test-ict-face-model.gfm";
}

TEST(FitCommand, WritesJsonAndFailsClearlyOnBadInput) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const auto face = ListFaceFolder(helen).faces.front();
  const fs::path dir = testing::ScratchDir("cli_fit");
  const std::string model_arg = " --model " + ModelFile().string();

  const auto ok = testing::RunGombf("fit " + face.image.string() + " --pts " + face.pts.string() + model_arg +
                                    " --out " + (dir / "fit.json").string());
  ASSERT_EQ(ok.status, 0) << ok.output;
  std::ifstream in(dir / "fit.json");
  const nlohmann::json result = nlohmann::json::parse(in);
  EXPECT_EQ(result["expression"].size(), static_cast<size_t>(model.num_expressions()));
  EXPECT_EQ(result["displacement_px"].size(), 136u);
  EXPECT_LT(result["residual_share_of_eye_distance"].get<double>(), 0.06);

  // The user's camera: recorded as given, and the fitted depth follows the focal length (the face keeps its
  // size in pixels, so z ∝ f for a fixed shape; the identity fit absorbs a little of the scale, hence 5%).
  const double default_focal = result["camera"]["focal_length_px"].get<double>();
  const double default_depth = result["translation_cm"][2].get<double>();
  const double focal = 0.7 * default_focal;
  const auto own = testing::RunGombf(fmt::format("fit {} --pts {}{} --focal {} --principal-point 100,90 --out {}",
                                                 face.image.string(), face.pts.string(), model_arg, focal,
                                                 (dir / "own.json").string()));
  ASSERT_EQ(own.status, 0) << own.output;
  std::ifstream own_in(dir / "own.json");
  const nlohmann::json own_result = nlohmann::json::parse(own_in);
  EXPECT_DOUBLE_EQ(own_result["camera"]["focal_length_px"].get<double>(), focal);
  EXPECT_DOUBLE_EQ(own_result["camera"]["cx"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(own_result["camera"]["cy"].get<double>(), 90.0);
  EXPECT_NEAR(own_result["translation_cm"][2].get<double>() / default_depth, 0.7, 0.05);
  const auto bad_camera = testing::RunGombf("fit " + face.image.string() + model_arg + " --principal-point 3");
  EXPECT_NE(bad_camera.status, 0);  // refused while parsing (cli/option_ranges.h)
  EXPECT_NE(bad_camera.output.find("--principal-point: '3' has 1 item(s), not 2"), std::string::npos)
      << bad_camera.output;

  { std::ofstream(dir / "broken.jpg") << "not an image"; }
  const auto unreadable = testing::RunGombf("fit " + (dir / "broken.jpg").string() + model_arg);
  EXPECT_EQ(unreadable.status, 1);
  EXPECT_NE(unreadable.output.find("broken.jpg"), std::string::npos) << unreadable.output;

  {
    std::ifstream pts(face.pts);
    std::ofstream out(dir / "short.pts");
    std::string line;
    int points = 0;
    while (std::getline(pts, line)) {
      const bool is_point = !line.empty() && (std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-');
      if (is_point && ++points == 68) continue;  // drop the last point
      out << line << "\n";
    }
  }
  const auto short_pts =
      testing::RunGombf("fit " + face.image.string() + " --pts " + (dir / "short.pts").string() + model_arg);
  EXPECT_EQ(short_pts.status, 1);
  EXPECT_NE(short_pts.output.find("68"), std::string::npos) << short_pts.output;

  WriteImage(dir / "blank.png", cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128)));
  const auto no_face = testing::RunGombf("fit " + (dir / "blank.png").string() + model_arg);
  EXPECT_EQ(no_face.status, 1);
  EXPECT_NE(no_face.output.find("no face found in"), std::string::npos) << no_face.output;
}

TEST(LabelCommand, LabelsAFolderIntoATrainingSet) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path dir = testing::ScratchDir("cli_label");
  const auto run = testing::RunGombf("label --model " + ModelFile().string() + " --images " + helen.string() +
                                     " --out " + (dir / "set.gds").string() + " --limit 4 --threads 2 -q --focal 800");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("labelled: 4"), std::string::npos) << run.output;
  const TrainingSet set = ReadTrainingSet(dir / "set.gds");
  ASSERT_EQ(set.samples.size(), 4u);
  EXPECT_EQ(set.model_fingerprint, model.Fingerprint());
  EXPECT_EQ(set.samples[0].source, "helen-train");
  for (const TrainingSample& sample : set.samples) {  // --focal is used for every image; the centre stays
    EXPECT_DOUBLE_EQ(sample.camera.focal_length_px, 800.0);
    EXPECT_DOUBLE_EQ(sample.camera.cx, 0.5 * sample.camera.width);
    EXPECT_DOUBLE_EQ(sample.camera.cy, 0.5 * sample.camera.height);
  }
}

// A truncated JPEG (OpenCV would decode it partly, with only a libjpeg warning) is skipped by name like an
// unreadable image, and the other images are labelled.
TEST(LabelCommand, SkipsATruncatedJpegByName) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(helen, "data/faces/helen-train");
  const fs::path dir = testing::ScratchDir("cli_label_truncated");
  const fs::path images = dir / "images";
  fs::create_directories(images);
  const auto faces = ListFaceFolder(helen).faces;
  ASSERT_GE(faces.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const std::string stem = i == 0 ? "a_whole" : "b_cut";
    fs::copy_file(faces[i].image, images / (stem + ".jpg"));
    fs::copy_file(faces[i].pts, images / (stem + ".pts"));
  }
  fs::resize_file(images / "b_cut.jpg", fs::file_size(images / "b_cut.jpg") / 2);
  const auto run = testing::RunGombf("label --model " + ModelFile().string() + " --images " + images.string() +
                                     " --out " + (dir / "set.gds").string() + " --threads 1 -q");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("labelled: 1"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("skipped " + (images / "b_cut.jpg").string()), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("truncated JPEG"), std::string::npos) << run.output;
  const TrainingSet set = ReadTrainingSet(dir / "set.gds");
  ASSERT_EQ(set.samples.size(), 1u);
  EXPECT_EQ(set.samples[0].image.filename(), "a_whole.jpg");
}

}  // namespace
}  // namespace gombf
