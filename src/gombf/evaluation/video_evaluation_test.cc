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
  points.col(kRightEyeOuterCorner) << 150 + frame, 100;
  points.col(kLeftEyeOuterCorner) << 250 + frame, 100;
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
  for (int frame = 1; frame <= 3; ++frame)
    WriteFramePrediction(f.predictions / "a", frame, Shifted(Truth(frame), frame));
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
  EXPECT_NE(testing::ErrorMessageOf([&] {
              EvaluatePredictions(f.predictions / "none", f.predictions, "x");
            }).find("does not exist"),
            std::string::npos);
  EXPECT_NE(
      testing::ErrorMessageOf([&] { EvaluatePredictions(f.predictions, f.predictions, "x"); }).find("no ground truth"),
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

// Issue 13 class 3: predictions numbered from another start (a gap shifted every later frame) are
// reported as not lining up, with the counts, the frame numbers and the likely shift.
TEST(VideoEvaluation, PredictionsThatDoNotLineUpAreDescribed) {
  const auto dir = testing::ScratchDir("video_evaluation_alignment");
  for (int frame = 1; frame <= 10; ++frame)
    WritePts(dir / "gt" / "v" / "annot" / FrameFileName(frame, ".pts"), Truth(frame));
  // Frames 1-5 correct, then a gap in the input numbered the rest one too low: 6..9 hold frames 7..10.
  for (int frame = 1; frame <= 5; ++frame) WriteFramePrediction(dir / "pred" / "v", frame, Truth(frame));
  for (int frame = 7; frame <= 10; ++frame) WriteFramePrediction(dir / "pred" / "v", frame - 1, Truth(frame));
  const MethodEvaluation gap = EvaluatePredictions(dir / "gt", dir / "pred", "gap");
  EXPECT_EQ(gap.matched_frames, 9u);
  ASSERT_EQ(gap.videos.size(), 1u);
  EXPECT_EQ(gap.videos[0].missing_frames, std::vector<int64_t>{10});
  EXPECT_TRUE(gap.videos[0].extra_frames.empty());
  const std::string gap_text = DescribeFrameAlignment(gap);
  EXPECT_NE(gap_text.find("9 of 10 ground-truth frames matched, 1 missing"), std::string::npos) << gap_text;

  // Every prediction 3 frames late (numbered 4..13 for 1..10): 7 match, and the shift is named.
  for (int frame = 1; frame <= 10; ++frame) WriteFramePrediction(dir / "late" / "v", frame + 3, Truth(frame));
  const MethodEvaluation late = EvaluatePredictions(dir / "gt", dir / "late", "late");
  EXPECT_EQ(late.matched_frames, 7u);
  EXPECT_EQ(late.videos[0].missing_frames, (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(late.videos[0].extra_frames, (std::vector<int64_t>{11, 12, 13}));
  EXPECT_EQ(late.videos[0].likely_shift, -3);
  const std::string late_text = DescribeFrameAlignment(late);
  EXPECT_NE(late_text.find("missing 3 (1-3); extra 3 (11-13)"), std::string::npos) << late_text;
  EXPECT_NE(late_text.find("ground-truth frame f-3"), std::string::npos) << late_text;

  // Nothing in common: no frame matched.
  for (int frame = 101; frame <= 105; ++frame) WriteFramePrediction(dir / "far" / "v", frame, Truth(1));
  const MethodEvaluation far = EvaluatePredictions(dir / "gt", dir / "far", "far");
  EXPECT_EQ(far.matched_frames, 0u);
  EXPECT_EQ(far.unmatched_predictions, 5u);
  // Aligned predictions say nothing.
  EXPECT_EQ(DescribeFrameAlignment(EvaluatePredictions(dir / "gt", dir / "gt", "truth")), "");
}

}  // namespace
}  // namespace gombf
