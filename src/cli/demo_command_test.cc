// `gombf demo --tiny` and `gombf experiment … --size tiny` end to end: the outputs exist, the errors are
// finite and plausible, the report is well-formed, and a re-run keeps the finished steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_run.h"
#include "gombf/tracking/track_evaluation.h"
#include "model_fixture.h"
#include "test_support.h"

namespace gombf {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The .gfm file behind the test model (the fixture imports it on first use).
fs::path ModelFile() {
  if (const char* env = std::getenv("GOMBF_MODEL"); env && fs::exists(env)) return env;
  return fs::path(GOMBF_BINARY_DIR) / "test-ict-face-model.gfm";
}

TEST(DemoCommand, TinyDemoTracksTheHeldOutVideoAndReports) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const fs::path out = testing::ScratchDir("cli_demo") / "demo";
  const std::string args = "demo --tiny --model " + ModelFile().string() + " --out " + out.string() + " --threads 2";
  const testing::CliResult run = testing::RunGombf(args);
  ASSERT_EQ(run.status, 0) << run.output;
  EXPECT_NE(run.output.find("demo step 6/6"), std::string::npos) << run.output;

  for (const char* file :
       {"overlay.mp4", "tracking.csv", "report.md", "errors.csv", "landmark-error.png", "rotation-error.png",
        "expression-error.png", "ced.png", "convergence.png", "tracker.gmbf", "gallery/contact-sheet.png"}) {
    ASSERT_TRUE(fs::exists(out / file)) << file << "\n" << run.output;
    EXPECT_GT(fs::file_size(out / file), 0u) << file;
  }
  // The errors against the synthetic ground truth: every frame tracked, finite and below loose bounds
  // (a 2-stage cascade on 24 tiny images is coarse, but it must stay on the face).
  const GroundTruthComparison comparison = CompareWithGroundTruth(out, out / "test-video");
  EXPECT_EQ(comparison.summary.frames, 8);
  EXPECT_GE(comparison.summary.tracked, 6);
  EXPECT_TRUE(std::isfinite(comparison.summary.landmark_mean));
  EXPECT_LT(comparison.summary.landmark_mean, 0.25);
  EXPECT_LT(comparison.summary.rotation_mean_deg, 25.0);
  EXPECT_LT(comparison.summary.expression_mae_mean, 0.5);

  const std::string report = ReadText(out / "report.md");
  EXPECT_NE(report.find("## Training convergence"), std::string::npos);
  EXPECT_NE(report.find("## Held-out tracking"), std::string::npos);
  EXPECT_NE(report.find("| test-video | 8 |"), std::string::npos) << report;
  EXPECT_EQ(report.find("nan"), std::string::npos) << report;

  // A re-run keeps every finished stage.
  const testing::CliResult again = testing::RunGombf(args);
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("[train demo] done earlier, kept"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("[test video] done earlier, kept"), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find("] running"), std::string::npos) << again.output;
}

TEST(DemoCommand, RejectsAMissingModel) {
  const fs::path out = testing::ScratchDir("cli_demo_bad");
  const testing::CliResult run =
      testing::RunGombf("demo --tiny --model " + (out / "none.gfm").string() + " --out " + out.string());
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.output.find("none.gfm does not exist"), std::string::npos) << run.output;
}

TEST(ExperimentCommand, TinyGombfVsEsrWritesAWellFormedReport) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  GOMBF_REQUIRE_SHARED(faces, "data/faces/afw");
  const fs::path root = testing::ScratchDir("cli_experiment");
  const fs::path out = root / "gombf-vs-esr";
  const testing::CliResult run =
      testing::RunGombf("experiment gombf-vs-esr --size tiny --threads 2 --model " + ModelFile().string() + " --out " +
                        out.string() + " --faces-root " + faces.parent_path().string());
  ASSERT_EQ(run.status, 0) << run.output;
  const std::string report = ReadText(out / "report.md");
  for (const char* section :
       {"## Convergence per stage", "## Training time", "## Tracking", "## Paper vs this reproduction"})
    EXPECT_NE(report.find(section), std::string::npos) << section << "\n" << report;
  EXPECT_NE(report.find("| GoMBF 4x3 |"), std::string::npos) << report;
  EXPECT_NE(report.find("| ESR 12 |"), std::string::npos) << report;
  EXPECT_EQ(report.find("nan"), std::string::npos) << report;
  for (const char* file : {"convergence.png", "ced.png", "per_video.png", "models/gombf.gmbf", "models/esr.gmbf"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  // The shared data sit beside the experiment's folder, for the other experiments to re-use.
  EXPECT_TRUE(fs::exists(root / "cache" / "labels" / "helen-train-16.gds"));
  EXPECT_TRUE(fs::is_directory(root / "cache" / "test"));

  const testing::CliResult bad = testing::RunGombf("experiment no-such-thing --model " + ModelFile().string());
  EXPECT_NE(bad.status, 0);
}

}  // namespace
}  // namespace gombf
