#include "gombf/io/video_folder.h"

#include <gtest/gtest.h>

#include "error_message.h"
#include "gombf/core/binary_file.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "test_support.h"

namespace gombf {
namespace {

TEST(VideoFolder, FrameFileNames) {
  EXPECT_EQ(FrameFileName(1, ".pts"), "000001.pts");
  EXPECT_EQ(FrameFileName(123456, ".jpg"), "123456.jpg");
  EXPECT_EQ(FrameNumberFromFileName("annot/000731.pts"), 731);
  EXPECT_EQ(FrameNumberFromFileName("imgs/frame1.jpg"), std::nullopt);
  EXPECT_EQ(FrameNumberFromFileName(".pts"), std::nullopt);
}

TEST(VideoFolder, LoadsThe300VWSample) {
  GOMBF_REQUIRE_SHARED(root, "data/300vw-sample");
  const auto videos = ListVideoFolders(root);
  ASSERT_EQ(videos.size(), 2u);
  EXPECT_EQ(videos[0].name, "001");
  EXPECT_EQ(videos[1].name, "401");
  const auto annotations = ReadFrameLandmarks(videos[1].annotations);
  ASSERT_EQ(annotations.size(), 2u);
  EXPECT_EQ(annotations.begin()->first, 731);
  EXPECT_EQ(std::prev(annotations.end())->first, 732);
  // The frames: imgs/, numbered from the file names, the annotations inside them.
  const auto frames = OpenVideoFolderFrames(videos[0]);
  EXPECT_EQ(frames->FrameCount(), 2);
  EXPECT_EQ(frames->FrameSize(), cv::Size(1280, 720));
  const auto truth = ReadFrameLandmarks(videos[0].annotations);
  Frame frame;
  std::vector<int64_t> numbers;
  while (frames->Next(frame)) {
    numbers.push_back(FrameNumber(frame));
    const Landmarks2D& points = truth.at(FrameNumber(frame));
    EXPECT_GE(points.minCoeff(), 0.0);
    EXPECT_LE(points.row(0).maxCoeff(), frame.image_bgr.cols);
    EXPECT_LE(points.row(1).maxCoeff(), frame.image_bgr.rows);
  }
  EXPECT_EQ(numbers, (std::vector<int64_t>{6, 9}));
  EXPECT_EQ(LandmarkFolder(videos[0]), videos[0].annotations);
}

TEST(VideoFolder, WritesPredictionsInTheSameLayout) {
  const auto dir = testing::ScratchDir("video_folder_predictions");
  const Landmarks2D points = Landmarks2D::Constant(7.25);
  WriteFramePrediction(dir / "vid", 1, points);
  WriteFramePrediction(dir / "vid", 12, points);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "vid" / "landmarks" / "000001.pts"));
  const VideoFolder video = OpenVideoFolder(dir / "vid");
  EXPECT_EQ(LandmarkFolder(video), dir / "vid" / "landmarks");
  const auto back = ReadFrameLandmarks(LandmarkFolder(video));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back.at(12), points);
  // A folder of video folders lists them by name; a frame number given twice is refused.
  WriteFramePrediction(dir / "another", 3, points);
  EXPECT_EQ(ListVideoFolders(dir).size(), 2u);
  WritePts(dir / "vid" / "landmarks" / "12.pts", points);
  EXPECT_NE(
      testing::ErrorMessageOf([&] { ReadFrameLandmarks(dir / "vid" / "landmarks"); }).find("two files for frame 12"),
      std::string::npos);
  const auto empty = testing::ScratchDir("video_folder_empty");
  EXPECT_NE(testing::ErrorMessageOf([&] { ListVideoFolders(empty); }).find("no 300VW video folders"),
            std::string::npos);
}

}  // namespace
}  // namespace gombf
