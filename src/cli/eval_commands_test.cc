// `gombf synth warp-video` and `gombf eval` end to end: a pseudo-video from a still, evaluated
// against itself and against a degraded copy.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <sstream>

#include "cli_run.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"
#include "test_support.h"

namespace gombf {
namespace {

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(EvalCommand, WarpVideoThenEvaluateTwoMethods) {
  const auto dir = testing::ScratchDir("cli_eval");
  cv::Mat still(160, 160, CV_8UC3);
  cv::randu(still, 0, 255);
  Landmarks2D points;
  for (int i = 0; i < kNumLandmarks; ++i) points.col(i) << 40 + i, 50 + (i * 37) % 60;
  points.col(kRightEyeOuterCorner) << 50, 60;
  points.col(kLeftEyeOuterCorner) << 110, 60;
  WriteImage(dir / "face.jpg", still);
  WritePts(dir / "face.pts", points);
  const auto warp = testing::RunGombf("synth warp-video --image " + (dir / "face.jpg").string() + " --frames 5 --out " +
                                      (dir / "gt" / "v1").string() + " --seed 3");
  ASSERT_EQ(warp.status, 0) << warp.output;
  EXPECT_NE(warp.output.find("wrote 5 frames"), std::string::npos) << warp.output;
  ASSERT_EQ(ReadFrameLandmarks(dir / "gt" / "v1" / "annot").size(), 5u);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "gt" / "v1" / "imgs" / "000005.jpg"));

  // A "method" whose frame 2 is missing and whose other frames are 3 px off (error 3 / eye distance).
  const auto truth = ReadFrameLandmarks(dir / "gt" / "v1" / "annot");
  for (const auto& [number, landmarks] : truth)
    if (number != 2) WriteFramePrediction(dir / "pred" / "v1", number, (landmarks.array() + 3.0).matrix());
  const auto eval =
      testing::RunGombf("eval --gt " + (dir / "gt").string() + " --pred " + (dir / "pred").string() + " --pred " +
                        (dir / "gt").string() + " --name shifted --name truth --out " + (dir / "report").string());
  ASSERT_EQ(eval.status, 0) << eval.output;
  EXPECT_NE(eval.output.find("shifted: predictions and ground truth do not line up: 4 of 5 ground-truth frames "
                             "matched, 1 missing"),
            std::string::npos)
      << eval.output;
  for (const char* file : {"report.md", "errors.csv", "summary.csv", "ced.png", "per_video.png"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / "report" / file)) << file;
  EXPECT_NE(ReadText(dir / "report" / "summary.csv").find("truth,ALL,5,0,0,0,1,0,"), std::string::npos);
  EXPECT_NE(ReadText(dir / "report" / "errors.csv").find("shifted,v1,2,0,inf,inf"), std::string::npos);

  const auto bad = testing::RunGombf("eval --gt " + (dir / "nothing").string() + " --pred " + (dir / "pred").string());
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.output.find("nothing: folder does not exist"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace gombf
