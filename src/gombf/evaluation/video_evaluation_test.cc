#include "gombf/evaluation/video_evaluation.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "error_message.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"
#include "test_support.h"

namespace gombf {
namespace {

// Eye corners 100 px apart; every point shifted by `offset_px` gives error offset_px / 100.
Landmarks2D Truth(int frame) {
  Landmarks2D points;
  for (int i = 0; i < kNumLandmarks; ++i) points.col(i) << 200 + 3 * i + frame, 150 + 2 * i;
  points.col(kLeftOuterEyeCorner) << 150 + frame, 100;
  points.col(kRightOuterEyeCorner) << 250 + frame, 100;
  return points;
}

Landmarks2D Shifted(const Landmarks2D& points, double offset_px) {
  Landmarks2D shifted = points;
  shifted.row(0).array() += offset_px;
  return shifted;
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// Ground truth: videos a (frames 1–4) and b (frames 1–2). Predictions: a with errors 0.01 … 0.04
// except frame 4 missing plus an extra frame 9; b with error 0.1 on both frames (failures).
struct Fixture {
  std::filesystem::path truth, predictions;
};

Fixture MakeFolders(const std::string& name) {
  const auto dir = testing::ScratchDir(name);
  Fixture f{dir / "gt", dir / "pred"};
  for (int frame = 1; frame <= 4; ++frame)
    WritePts(f.truth / "a" / "annot" / FrameFileName(frame, ".pts"), Truth(frame));
  for (int frame = 1; frame <= 2; ++frame)
    WritePts(f.truth / "b" / "annot" / FrameFileName(frame, ".pts"), Truth(frame));
  for (int frame = 1; frame <= 3; ++frame) WriteFramePrediction(f.predictions / "a", frame, Shifted(Truth(frame), frame));
  WriteFramePrediction(f.predictions / "a", 9, Truth(9));
  for (int frame = 1; frame <= 2; ++frame)
    WritePts(f.predictions / "b" / "annot" / FrameFileName(frame, ".pts"), Shifted(Truth(frame), 10));
  return f;
}

TEST(VideoEvaluation, KnownErrorsMissingFramesAndExtraPredictions) {
  const Fixture f = MakeFolders("video_evaluation_known");
  const MethodEvaluation m = EvaluatePredictions(f.truth, f.predictions, "test");
  ASSERT_EQ(m.frames.size(), 6u);
  EXPECT_EQ(m.frames[0].video, "a");
  EXPECT_NEAR(m.frames[2].error.error_66, 0.03, 1e-12);
  EXPECT_NEAR(m.frames[2].error.error_68, 0.03, 1e-12);
  EXPECT_FALSE(m.frames[3].predicted);
  EXPECT_TRUE(std::isinf(m.frames[3].error.error_66));
  EXPECT_EQ(m.unmatched_predictions, 1u);
  EXPECT_EQ(m.missing_videos, 0u);
  ASSERT_EQ(m.videos.size(), 2u);
  EXPECT_NEAR(m.videos[0].stats_66.mean, 0.02, 1e-12);
  EXPECT_EQ(m.videos[0].stats_66.missing, 1u);
  EXPECT_NEAR(m.videos[1].stats_66.mean, 0.1, 1e-12);
  EXPECT_EQ(m.videos[1].stats_66.failure_share, 1.0);
  // Overall: errors {0.01, 0.02, 0.03, inf, 0.1, 0.1}.
  EXPECT_EQ(m.overall_66.frames, 6u);
  EXPECT_EQ(m.overall_66.missing, 1u);
  EXPECT_NEAR(m.overall_66.mean, 0.26 / 5, 1e-12);
  EXPECT_NEAR(m.overall_66.failure_share, 0.5, 1e-12);
  EXPECT_NEAR(m.overall_66.auc, (0.875 + 0.75 + 0.625) / 6, 1e-12);
}

TEST(VideoEvaluation, MissingVideoFolderCountsEveryFrameAsFailure) {
  const Fixture f = MakeFolders("video_evaluation_missing_video");
  std::filesystem::remove_all(f.predictions / "b");
  const MethodEvaluation m = EvaluatePredictions(f.truth, f.predictions, "test");
  EXPECT_EQ(m.missing_videos, 1u);
  EXPECT_EQ(m.overall_66.missing, 3u);
  EXPECT_NE(testing::ErrorMessageOf([&] { EvaluatePredictions(f.predictions / "none", f.predictions, "x"); })
                .find("does not exist"),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([&] { EvaluatePredictions(f.predictions, f.predictions, "x"); })
                .find("no ground truth"),
            std::string::npos);
}

TEST(VideoEvaluation, SingleVideoFoldersCorrespondDirectly) {
  const Fixture f = MakeFolders("video_evaluation_single");
  const MethodEvaluation m = EvaluatePredictions(f.truth / "b", f.predictions / "b", "single");
  EXPECT_EQ(m.overall_66.frames, 2u);
  EXPECT_NEAR(m.overall_66.mean, 0.1, 1e-12);
}

TEST(VideoEvaluation, WritesReportCsvAndPlots) {
  const Fixture f = MakeFolders("video_evaluation_report");
  const std::vector<MethodEvaluation> methods = {EvaluatePredictions(f.truth, f.predictions, "ours"),
                                                 EvaluatePredictions(f.truth, f.truth, "oracle")};
  const auto out = f.truth.parent_path() / "report";
  WriteEvaluationReport(out, f.truth, methods);
  for (const char* file : {"report.md", "errors.csv", "summary.csv", "ced.png", "ced_68.png", "per_video.png"})
    EXPECT_TRUE(std::filesystem::is_regular_file(out / file)) << file;
  const std::string errors = ReadText(out / "errors.csv");
  EXPECT_NE(errors.find("ours,a,4,0,inf,inf\n"), std::string::npos) << errors;
  EXPECT_NE(errors.find("oracle,b,2,1,0,0\n"), std::string::npos) << errors;
  const std::string summary = ReadText(out / "summary.csv");
  EXPECT_NE(summary.find("oracle,ALL,6,0,0,0,1,0,0,0,1,0\n"), std::string::npos) << summary;
  EXPECT_NE(summary.find("ours,b,2,0,0.1"), std::string::npos) << summary;
  const std::string report = ReadText(out / "report.md");
  EXPECT_NE(report.find("| ours | 6 | 1 |"), std::string::npos) << report;
  EXPECT_EQ(ReadImage(out / "ced.png").cols, 900);
  EXPECT_NE(FormatEvaluationSummary(methods).find("oracle"), std::string::npos);
}

TEST(VideoEvaluation, The300VWSampleAgainstItselfIsPerfect) {
  GOMBF_REQUIRE_SHARED(root, "data/300vw-sample");
  const MethodEvaluation m = EvaluatePredictions(root, root, "identity");
  EXPECT_EQ(m.overall_66.frames, 4u);
  EXPECT_EQ(m.overall_66.mean, 0.0);
  EXPECT_EQ(m.overall_66.auc, 1.0);
  EXPECT_EQ(m.videos.size(), 2u);
}

}  // namespace
}  // namespace gombf
