#include "gombf/io/image_io.h"

#include <gtest/gtest.h>

#include "error_message.h"
#include "gombf/core/binary_file.h"
#include "test_support.h"

namespace gombf {
namespace {

TEST(ImageIo, WritesAndReadsBackPng) {
  const auto dir = testing::ScratchDir("image_io_round_trip");
  cv::Mat image(7, 9, CV_8UC3);
  cv::randu(image, 0, 255);
  WriteImage(dir / "sub" / "a.png", image);
  const cv::Mat back = ReadImage(dir / "sub" / "a.png");
  EXPECT_EQ(cv::norm(image, back, cv::NORM_INF), 0.0);
  EXPECT_EQ(ReadImage(dir / "sub" / "a.png", ImageColor::kGray).type(), CV_8UC1);
}

TEST(ImageIo, ErrorsSayWhatIsWrong) {
  const auto dir = testing::ScratchDir("image_io_errors");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadImage(dir / "missing.jpg"); }),
            (dir / "missing.jpg").string() + ": image does not exist");
  WriteTextFileAtomically(dir / "empty.jpg", "");
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadImage(dir / "empty.jpg"); }),
            (dir / "empty.jpg").string() + ": image file is empty (0 bytes)");
  WriteTextFileAtomically(dir / "text.jpg", "not really a jpeg");
  EXPECT_NE(testing::ErrorMessageOf([&] { ReadImage(dir / "text.jpg"); }).find("text.jpg: cannot decode image"),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([&] { ReadImage(dir); }).find("not a regular file"), std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([&] { WriteImage(dir / "x.png", cv::Mat()); }).find("empty image"),
            std::string::npos);
  EXPECT_TRUE(HasImageExtension("a/B.JPG"));
  EXPECT_FALSE(HasImageExtension("a/b.pts"));
}

}  // namespace
}  // namespace gombf
