// `gombf fit` and `gombf label` end to end: JSON output, the .gds written, and clear non-zero errors for
// an unreadable image, a .pts with the wrong point count and an image without a face.
#include <gtest/gtest.h>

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
  const auto short_pts = testing::RunGombf("fit " + face.image.string() + " --pts " + (dir / "short.pts").string() + model_arg);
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
                                     " --out " + (dir / "set.gds").string() + " --limit 4 --threads 2 -q");
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("labelled: 4"), std::string::npos) << run.output;
  const TrainingSet set = ReadTrainingSet(dir / "set.gds");
  ASSERT_EQ(set.samples.size(), 4u);
  EXPECT_EQ(set.model_fingerprint, model.Fingerprint());
  EXPECT_EQ(set.samples[0].source, "helen-train");
}

}  // namespace
}  // namespace gombf
