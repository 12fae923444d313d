#include "gombf/io/frame_source.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "error_message.h"
#include "gombf/core/binary_file.h"
#include "gombf/io/image_io.h"
#include "test_support.h"

namespace gombf {
namespace {

constexpr int kFrames = 24;
constexpr double kFps = 20.0;

// Frame i: noise (so each JPEG frame takes several kilobytes and cutting the file loses frames, not
// just headers) with a flat 32×32 top-left block of level 10 * i that tells which frame it is.
cv::Mat TestFrame(int i) {
  cv::Mat frame(120, 160, CV_8UC3);
  cv::theRNG().state = 1234 + i;
  cv::randu(frame, 0, 255);
  frame(cv::Rect(0, 0, 32, 32)).setTo(cv::Scalar::all(10 * i));
  return frame;
}
double BlockLevel(const cv::Mat& frame) { return cv::mean(frame(cv::Rect(4, 4, 24, 24)))[0]; }

std::filesystem::path WriteTestVideo(const std::filesystem::path& dir) {
  const auto path = dir / "tiny.avi";
  cv::VideoWriter writer(path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), kFps,
                         cv::Size(160, 120));
  EXPECT_TRUE(writer.isOpened());
  for (int i = 0; i < kFrames; ++i) writer.write(TestFrame(i));
  writer.release();
  return path;
}

int64_t ReadAll(FrameSource& source) {
  Frame frame;
  int64_t count = 0;
  while (source.Next(frame)) ++count;
  return count;
}

TEST(FrameSource, ReadsAVideoFileWithIndicesAndTimestamps) {
  const auto dir = testing::ScratchDir("frame_source_video");
  const auto source = OpenVideoFile(WriteTestVideo(dir));
  EXPECT_EQ(source->FrameCount(), kFrames);
  EXPECT_DOUBLE_EQ(source->FramesPerSecond(), kFps);
  EXPECT_EQ(source->FrameSize(), cv::Size(160, 120));
  Frame frame;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(source->Next(frame)) << i;
    EXPECT_EQ(frame.index, i);
    EXPECT_DOUBLE_EQ(frame.timestamp_ms, i * 1000.0 / kFps);
    EXPECT_EQ(frame.image_bgr.type(), CV_8UC3);
    EXPECT_NEAR(BlockLevel(frame.image_bgr), 10.0 * i, 3.0) << i;
  }
  EXPECT_FALSE(source->Next(frame));
}

TEST(FrameSource, TruncatedVideoIsReportedNotSilentlyShortened) {
  const auto dir = testing::ScratchDir("frame_source_truncated");
  const auto bytes = ReadFileBytes(WriteTestVideo(dir));
  // Half the file: the header still announces every frame, the data for the second half is gone.
  WriteFileAtomically(dir / "half.avi", std::span(bytes).first(bytes.size() / 2));
  const std::string message = testing::ErrorMessageOf([&] {
    const auto source = OpenVideoFile(dir / "half.avi");
    ReadAll(*source);
  });
  EXPECT_NE(message.find("half.avi: truncated or damaged video: the container announces 24 frames but only"),
            std::string::npos)
      << message;
}

TEST(FrameSource, UnreadableVideosFailAtOpen) {
  const auto dir = testing::ScratchDir("frame_source_unreadable");
  const auto bytes = ReadFileBytes(WriteTestVideo(dir));
  // Only the headers: no frame can be decoded.
  WriteFileAtomically(dir / "header_only.avi", std::span(bytes).first(1024));
  const std::string header_only = testing::ErrorMessageOf([&] { OpenVideoFile(dir / "header_only.avi"); });
  EXPECT_NE(header_only.find("header_only.avi: "), std::string::npos) << header_only;
  EXPECT_TRUE(header_only.find("first frame cannot be decoded") != std::string::npos ||
              header_only.find("cannot open video") != std::string::npos)
      << header_only;
  WriteTextFileAtomically(dir / "text.avi", "this is not a video");
  EXPECT_NE(testing::ErrorMessageOf([&] { OpenVideoFile(dir / "text.avi"); }).find("text.avi: cannot open video"),
            std::string::npos);
  EXPECT_EQ(testing::ErrorMessageOf([&] { OpenVideoFile(dir / "absent.avi"); }),
            (dir / "absent.avi").string() + ": video does not exist");
}

TEST(FrameSource, ImageFolderInNameOrder) {
  const auto dir = testing::ScratchDir("frame_source_folder");
  // Written out of order and with a non-image file between them.
  for (int i : {3, 1, 2}) WriteImage(dir / ("frame_" + std::to_string(i) + ".png"), TestFrame(i));
  WriteTextFileAtomically(dir / "notes.txt", "not a frame");
  const auto source = OpenImageFolder(dir, 10.0);
  EXPECT_EQ(source->FrameCount(), 3);
  Frame frame;
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE(source->Next(frame));
    EXPECT_EQ(frame.index, i - 1);
    EXPECT_EQ(frame.file.filename(), "frame_" + std::to_string(i) + ".png");
    EXPECT_DOUBLE_EQ(frame.timestamp_ms, (i - 1) * 100.0);
    EXPECT_EQ(BlockLevel(frame.image_bgr), 10.0 * i);
  }
  EXPECT_FALSE(source->Next(frame));
  const auto empty = testing::ScratchDir("frame_source_empty_folder");
  EXPECT_NE(testing::ErrorMessageOf([&] { OpenImageFolder(empty); }).find("no images"), std::string::npos);
}

TEST(FrameSource, SpecSelectsTheKindOfSource) {
  const auto dir = testing::ScratchDir("frame_source_spec");
  const auto video = WriteTestVideo(dir);
  EXPECT_EQ(OpenFrameSource(video.string())->Description(), "video " + video.string());
  std::filesystem::create_directories(dir / "vw" / "imgs");
  WriteImage(dir / "vw" / "imgs" / "000001.jpg", TestFrame(5));
  EXPECT_EQ(OpenFrameSource((dir / "vw").string())->Description(), "image folder " + (dir / "vw" / "imgs").string());
  // Camera 97 does not exist on any test machine.
  EXPECT_NE(testing::ErrorMessageOf([] { OpenFrameSource("97"); }).find("camera 97: cannot be opened"),
            std::string::npos);
}

// Issue 13 class 3: a folder of numbered images (the 300VW layout) keeps each frame's own number, in
// number order, gaps included; other names are numbered by position; two files for one number fail.
TEST(FrameSource, ImageFolderFramesAreNumberedByTheirNames) {
  const auto dir = testing::ScratchDir("frame_source_numbers");
  for (int number : {3, 4, 10, 123})
    WriteImage(dir / "numbered" / fmt::format("{:06d}.jpg", number), TestFrame(number % 20));
  WriteImage(dir / "numbered" / "9.jpg", TestFrame(9));  // unpadded: sorted by number, not by name
  auto source = OpenImageFolder(dir / "numbered");
  std::vector<int64_t> numbers;
  Frame frame;
  while (source->Next(frame)) numbers.push_back(frame.number);
  EXPECT_EQ(numbers, (std::vector<int64_t>{3, 4, 9, 10, 123}));

  WriteImage(dir / "named" / "b.jpg", TestFrame(1));
  WriteImage(dir / "named" / "000005.jpg", TestFrame(2));
  auto named = OpenImageFolder(dir / "named");
  numbers.clear();
  while (named->Next(frame)) numbers.push_back(frame.number);
  EXPECT_EQ(numbers, (std::vector<int64_t>{1, 2}));  // not all numbers: by position

  WriteImage(dir / "twice" / "000007.jpg", TestFrame(1));
  WriteImage(dir / "twice" / "7.png", TestFrame(2));
  const std::string message = testing::ErrorMessageOf([&] { OpenImageFolder(dir / "twice"); });
  EXPECT_NE(message.find("two images for frame 7: 000007.jpg and 7.png"), std::string::npos) << message;
}

}  // namespace
}  // namespace gombf
