// The figures of `gombf track-vs-dlib`: error summaries (median over all frames, AUC, failures) and the
// lost flag's precision and recall, on hand-made frame lists.
#include "gombf/tracking/track_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "test_support.h"

namespace gombf {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(TrackEvaluation, ErrorFiguresCountMissingFramesAsFailuresAndInTheMedian) {
  const ErrorFigures f = SummariseErrorList({0.02, 0.04, 0.10, kInf});
  EXPECT_EQ(f.frames, 4);
  EXPECT_EQ(f.with_result, 3);
  EXPECT_NEAR(f.mean, (0.02 + 0.04 + 0.10) / 3, 1e-12);
  EXPECT_NEAR(f.median, 0.07, 1e-12);  // of 0.02, 0.04, 0.10, ∞
  EXPECT_NEAR(f.failure_share, 0.5, 1e-12);
  EXPECT_NEAR(f.auc, ((1 - 0.25) + (1 - 0.5)) / 4, 1e-12);
  const ErrorFigures mostly_missing = SummariseErrorList({0.01, kInf, kInf});
  EXPECT_TRUE(std::isinf(mostly_missing.median));
  EXPECT_TRUE(std::isnan(SummariseErrorList({}).mean));
  EXPECT_NEAR(SummariseErrorList({0.0, 0.0}).auc, 1.0, 1e-12);
}

MethodFrames TrackerColumn(const std::vector<std::pair<TrackerFrameState, double>>& frames,
                           const std::vector<double>& held) {
  MethodFrames m;
  m.name = "t";
  m.is_tracker = true;
  for (size_t i = 0; i < frames.size(); ++i) {
    m.states.push_back(frames[i].first);
    m.errors_66.push_back(frames[i].second);
    m.errors_68.push_back(frames[i].second);
    m.held_errors_66.push_back(held[i]);
    // Failure-detection evidence on frames with a result: a confident, tidy frame, appearance not yet known.
    const bool has_result = std::isfinite(frames[i].second);
    m.confidences.push_back(has_result ? 0.9 : std::nan(""));
    m.spreads.push_back(has_result ? 0.01 : std::nan(""));
    m.appearance_nccs.push_back(std::nan(""));
  }
  return m;
}

TEST(TrackEvaluation, LostFlagPrecisionAndRecall) {
  using S = TrackerFrameState;
  // n: not found yet; i: first initialization; t: tracked (one off at 0.3, one off the face at 0.6);
  // l: dropped while the held estimate was off (right); r: re-initialized while it was fine (wrong);
  // l, l: waiting for the detector (not judged).
  const MethodFrames m = TrackerColumn({{S::kNotFound, kInf},
                                        {S::kInitialized, 0.03},
                                        {S::kTracked, 0.04},
                                        {S::kTracked, 0.30},
                                        {S::kLost, kInf},
                                        {S::kLost, kInf},
                                        {S::kReinitialized, 0.02},
                                        {S::kTracked, 0.05},
                                        {S::kReinitialized, 0.02},
                                        {S::kTracked, 0.60}},
                                       {kNaN, kNaN, kNaN, kNaN, 0.35, kNaN, kNaN, kNaN, 0.06, kNaN});
  DlibComparisonOptions options;
  const LostFlagFigures f = EvaluateLostFlag(m, options);
  EXPECT_EQ(f.judged, 6);  // 4 tracked + 2 decision frames
  EXPECT_EQ(f.flagged, 2);
  EXPECT_EQ(f.flagged_off, 1);
  EXPECT_EQ(f.truly_off, 3);  // 0.30, 0.60 tracked, 0.35 held
  EXPECT_NEAR(f.precision, 0.5, 1e-12);
  EXPECT_NEAR(f.recall, 1.0 / 3, 1e-12);
  EXPECT_EQ(f.reported_off_face, 1);
  EXPECT_EQ(f.reinitializations, 2);
  options.off_threshold = 0.5;
  const LostFlagFigures strict = EvaluateLostFlag(m, options);
  EXPECT_EQ(strict.truly_off, 1);
  EXPECT_EQ(strict.flagged_off, 0);
  EXPECT_NEAR(strict.precision, 0.0, 1e-12);
  EXPECT_NEAR(strict.recall, 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(EvaluateLostFlag(TrackerColumn({{S::kTracked, 0.01}}, {kNaN}), options).precision));
}

TEST(TrackEvaluation, PooledTablesJsonAndCsv) {
  using S = TrackerFrameState;
  VideoComparison a, b;
  a.name = "a";
  b.name = "b";
  a.frames = 2;
  b.frames = 1;
  a.frame_numbers = {1, 2};
  b.frame_numbers = {7};
  a.methods.push_back(TrackerColumn({{S::kInitialized, 0.02}, {S::kTracked, 0.04}}, {kNaN, kNaN}));
  b.methods.push_back(TrackerColumn({{S::kNotFound, kInf}}, {kNaN}));
  MethodFrames dlib;
  dlib.name = "dlib";
  dlib.errors_66 = dlib.errors_68 = {0.03, kInf};
  a.methods.push_back(dlib);
  dlib.errors_66 = dlib.errors_68 = {0.2};
  b.methods.push_back(dlib);
  const std::vector<VideoComparison> videos = {a, b};
  const auto pooled = PoolComparison(videos);
  ASSERT_EQ(pooled.size(), 2u);
  EXPECT_EQ(pooled[0].errors_66.size(), 3u);
  const nlohmann::json json = DlibComparisonJson(videos);
  EXPECT_EQ(json["frames"].get<int>(), 3);
  EXPECT_EQ(json["pooled"][0]["name"], "t");
  EXPECT_NEAR(json["pooled"][0]["error_66"]["median"].get<double>(), 0.04, 1e-12);
  EXPECT_NEAR(json["pooled"][1]["error_66"]["failure_share"].get<double>(), 2.0 / 3, 1e-12);
  EXPECT_TRUE(json["pooled"][0]["lost_flag"]["precision"].is_null());
  EXPECT_FALSE(json["pooled"][1].contains("lost_flag"));
  const std::string table = FormatDlibComparison(videos);
  EXPECT_NE(table.find("| t | 3 | 2 | 0.0400 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| b / dlib | 1 | 1 | 0.2000 |"), std::string::npos) << table;
  const auto dir = testing::ScratchDir("track_evaluation_csv");
  WriteDlibComparisonCsv(dir / "errors.csv", videos);
  std::ifstream in(dir / "errors.csv");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(),
            "video,frame,t_66,t_68,t_state,t_confidence,t_spread,t_appearance,dlib_66,dlib_68\n"
            "a,1,0.02000,0.02000,i,0.90000,0.01000,,0.03000,0.03000\n"
            "a,2,0.04000,0.04000,t,0.90000,0.01000,,,\n"
            "b,7,,,n,,,,0.20000,0.20000\n");
}

}  // namespace
}  // namespace gombf
