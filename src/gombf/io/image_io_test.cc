#include "gombf/io/image_io.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <vector>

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
            (dir / "empty.jpg").string() + ": image is empty (0 bytes)");
  WriteTextFileAtomically(dir / "text.jpg", "not really a jpeg");
  EXPECT_NE(testing::ErrorMessageOf([&] { ReadImage(dir / "text.jpg"); }).find("text.jpg: cannot decode image"),
            std::string::npos);
  EXPECT_EQ(testing::ErrorMessageOf([&] { ReadImage(dir); }), dir.string() + ": image is a directory, not a file");
  EXPECT_NE(testing::ErrorMessageOf([&] { WriteImage(dir / "x.png", cv::Mat()); }).find("empty image"),
            std::string::npos);
  EXPECT_TRUE(HasImageExtension("a/B.JPG"));
  EXPECT_FALSE(HasImageExtension("a/b.pts"));
}

// A JPEG or PNG cut short decodes partly (libjpeg: a warning only, the missing rows grey), so ReadImage checks the
// file's structure and refuses it naming the file: "<file>: truncated JPEG (...)".
std::vector<uint8_t> Encoded(const std::string& extension, const std::vector<int>& parameters = {}) {
  cv::Mat image(240, 320, CV_8UC3);
  cv::randu(image, 0, 255);
  cv::GaussianBlur(image, image, cv::Size(5, 5), 0);
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(extension, image, bytes, parameters));
  return bytes;
}

void ExpectTruncatedAt(const std::filesystem::path& dir, const std::string& name, const std::vector<uint8_t>& whole,
                       size_t keep, const std::string& kind) {
  const auto file = dir / name;
  WriteFileAtomically(file, std::vector<uint8_t>(whole.begin(), whole.begin() + keep));
  const std::string message = testing::ErrorMessageOf([&] { ReadImage(file); });
  EXPECT_EQ(message.rfind(file.string() + ": truncated " + kind + " (", 0), 0u) << keep << " bytes: " << message;
}

TEST(ImageIo, TruncatedJpegAndPngAreRefusedByName) {
  const auto dir = testing::ScratchDir("image_io_truncated");
  for (const bool progressive : {false, true}) {
    const std::vector<uint8_t> jpeg =
        Encoded(".jpg", {cv::IMWRITE_JPEG_QUALITY, 90, cv::IMWRITE_JPEG_PROGRESSIVE, progressive ? 1 : 0});
    const std::string name = progressive ? "progressive.jpg" : "baseline.jpg";
    // The whole file reads; with bytes after the end-of-image marker (padding, appended data) too.
    WriteFileAtomically(dir / name, jpeg);
    EXPECT_EQ(ReadImage(dir / name).cols, 320);
    std::vector<uint8_t> padded = jpeg;
    padded.insert(padded.end(), {0, 0, 0xFF, 0x12, 0x34});
    WriteFileAtomically(dir / ("padded_" + name), padded);
    EXPECT_EQ(ReadImage(dir / ("padded_" + name)).cols, 320);
    // Cut anywhere: in the headers, in the image data, just before the end-of-image marker.
    for (const size_t keep :
         {size_t(3), size_t(100), jpeg.size() / 3, jpeg.size() / 2, jpeg.size() - 2, jpeg.size() - 1})
      ExpectTruncatedAt(dir, "cut_" + name, jpeg, keep, "JPEG");
  }
  const std::vector<uint8_t> png = Encoded(".png");
  for (const size_t keep : {size_t(12), size_t(40), png.size() / 2, png.size() - 1})
    ExpectTruncatedAt(dir, "cut.png", png, keep, "PNG");
  WriteFileAtomically(dir / "whole.png", png);
  EXPECT_EQ(ReadImage(dir / "whole.png").rows, 240);
}

// A real photograph of the training data, truncated in a temporary folder.
TEST(ImageIo, TruncatedCopyOfARealJpegIsRefused) {
  GOMBF_REQUIRE_SHARED(faces, "data/faces/helen-train");
  std::filesystem::path photo;
  for (const auto& entry : std::filesystem::directory_iterator(faces))
    if (entry.path().extension() == ".jpg" && (photo.empty() || entry.path() < photo)) photo = entry.path();
  ASSERT_FALSE(photo.empty()) << "no .jpg in " << faces;
  const std::vector<uint8_t> bytes = ReadFileBytes(photo);
  const auto dir = testing::ScratchDir("image_io_truncated_real");
  WriteFileAtomically(dir / "whole.jpg", bytes);
  EXPECT_FALSE(ReadImage(dir / "whole.jpg").empty());
  for (const double share : {0.3, 0.6, 0.95})
    ExpectTruncatedAt(dir, "cut.jpg", bytes, size_t(share * bytes.size()), "JPEG");
}

}  // namespace
}  // namespace gombf
