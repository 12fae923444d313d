#include "gombf/synthesis/warp_video.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <numbers>

#include "error_message.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/random.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"
#include "test_support.h"

namespace gombf {
namespace {

// A smooth, textured 200×200 source (blurred noise: bilinear sampling is accurate on it) and 68
// landmarks spread over its middle, in the iBUG 1-based convention.
struct Still {
  cv::Mat image;
  Landmarks2D points;
};

Still MakeStill() {
  Still still;
  still.image = cv::Mat(200, 200, CV_8UC3);
  cv::theRNG().state = 77;
  cv::randu(still.image, 0, 255);
  cv::GaussianBlur(still.image, still.image, cv::Size(0, 0), 4.0);
  cv::normalize(still.image, still.image, 30, 220, cv::NORM_MINMAX);
  Rng rng(5);
  for (int i = 0; i < kNumLandmarks; ++i) still.points.col(i) << UniformDouble(rng, 60, 140), UniformDouble(rng, 50, 150);
  return still;
}

std::filesystem::path WriteStill(const std::filesystem::path& dir, const Still& still, const std::string& name) {
  WriteImage(dir / (name + ".png"), still.image);
  WritePts(dir / (name + ".pts"), still.points);
  return dir / (name + ".png");
}

// Bilinear colour at a 0-based position.
cv::Vec3d Sample(const cv::Mat& image, double x, double y) {
  cv::Mat patch;
  cv::getRectSubPix(image, cv::Size(1, 1), cv::Point2f(static_cast<float>(x), static_cast<float>(y)), patch, CV_32F);
  const cv::Vec3f v = patch.at<cv::Vec3f>(0, 0);
  return {v[0], v[1], v[2]};
}

WarpVideoOptions TestOptions() {
  WarpVideoOptions options;
  options.frames = 12;
  options.width = 320;
  options.height = 240;
  options.max_rotation_deg = 30;
  options.min_period_frames = 6;  // move a lot within a short test video
  options.png = true;
  options.seed = 9;
  return options;
}

TEST(WarpVideo, AnnotationsAreTheTransformedOriginal) {
  const auto dir = testing::ScratchDir("warp_video_exact");
  const Still still = MakeStill();
  const auto image = WriteStill(dir, still, "face");
  const WarpVideoOptions options = TestOptions();
  const auto trajectory = WriteWarpVideo(image, dir / "face.pts", dir / "video", options);
  ASSERT_EQ(trajectory.size(), 12u);
  const auto annotations = ReadFrameLandmarks(dir / "video" / "annot");
  ASSERT_EQ(annotations.size(), 12u);
  EXPECT_EQ(annotations.begin()->first, 1);
  double max_rotation = 0, max_shift = 0;
  for (const auto& frame : trajectory) {
    // Recompute from the trajectory's parameters (not from frame_from_source): s R (p − o − c) + centre + t + o.
    const Eigen::Vector2d low = (still.points.array() - 1.0).rowwise().minCoeff();
    const Eigen::Vector2d high = (still.points.array() - 1.0).rowwise().maxCoeff();
    const double s = options.face_share * options.height / (high.y() - low.y()) * frame.scale;
    Eigen::Matrix2d R;
    R << std::cos(frame.rotation_rad), -std::sin(frame.rotation_rad), std::sin(frame.rotation_rad),
        std::cos(frame.rotation_rad);
    const Eigen::Vector2d centre(0.5 * (options.width - 1), 0.5 * (options.height - 1));
    const Landmarks2D& written = annotations.at(frame.number);
    for (int i = 0; i < kNumLandmarks; ++i) {
      const Eigen::Vector2d p = still.points.col(i).array() - 1.0;
      const Eigen::Vector2d expected = s * R * (p - 0.5 * (low + high)) + centre + frame.translation_px + Eigen::Vector2d(1, 1);
      EXPECT_LT((written.col(i) - expected).norm(), 1e-6) << "frame " << frame.number << " point " << i;
    }
    max_rotation = std::max(max_rotation, std::abs(frame.rotation_rad));
    max_shift = std::max(max_shift, frame.translation_px.norm());
    EXPECT_LE(std::abs(frame.rotation_rad), options.max_rotation_deg * std::numbers::pi / 180 + 1e-12);
    EXPECT_LE(std::abs(frame.brightness_gain - 1), options.max_brightness_change + 1e-12);
  }
  // The face really moves.
  EXPECT_GT(max_rotation, 5 * std::numbers::pi / 180);
  EXPECT_GT(max_shift, 5.0);
}

TEST(WarpVideo, PixelsAtLandmarksMatchTheSource) {
  const auto dir = testing::ScratchDir("warp_video_pixels");
  const Still still = MakeStill();
  const auto image = WriteStill(dir, still, "face");
  const WarpVideoOptions options = TestOptions();
  const auto trajectory = WriteWarpVideo(image, dir / "face.pts", dir / "video", options);
  const auto annotations = ReadFrameLandmarks(dir / "video" / "annot");
  for (const auto& frame : trajectory) {
    const cv::Mat warped = ReadImage(dir / "video" / "imgs" / FrameFileName(frame.number, ".png"));
    ASSERT_EQ(warped.size(), cv::Size(320, 240));
    for (int i = 0; i < kNumLandmarks; i += 7) {
      const cv::Vec3d source = Sample(still.image, still.points(0, i) - 1, still.points(1, i) - 1);
      const Eigen::Vector2d at = annotations.at(frame.number).col(i).array() - 1.0;
      const cv::Vec3d target = Sample(warped, at.x(), at.y());
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(target[c] / frame.brightness_gain, source[c], 3.0) << "frame " << frame.number << " point " << i;
    }
  }
}

TEST(WarpVideo, SameSeedSameFilesOtherSeedOtherPath) {
  const auto dir = testing::ScratchDir("warp_video_seed");
  const Still still = MakeStill();
  const auto image = WriteStill(dir, still, "face");
  WarpVideoOptions options = TestOptions();
  options.png = false;  // the JPEG encoder is deterministic too
  WriteWarpVideo(image, dir / "face.pts", dir / "a", options);
  WriteWarpVideo(image, dir / "face.pts", dir / "b", options);
  int compared = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir / "a")) {
    if (!entry.is_regular_file() || entry.path().filename() == "source.txt") continue;
    const auto twin = dir / "b" / entry.path().lexically_relative(dir / "a");
    EXPECT_EQ(ReadFileBytes(entry.path()), ReadFileBytes(twin)) << twin;
    ++compared;
  }
  EXPECT_EQ(compared, 12 * 2 + 1);
  options.seed = 10;
  const auto other = MakeWarpTrajectory(still.points, options);
  EXPECT_NE(other[5].translation_px, MakeWarpTrajectory(still.points, TestOptions())[5].translation_px);
}

TEST(WarpVideo, NoBlackBordersWithReflection) {
  const Still still = MakeStill();
  WarpVideoOptions options = TestOptions();
  options.face_share = 0.9;  // the 200 px photo cannot cover the frame: borders must be filled
  for (const auto& frame : MakeWarpTrajectory(still.points, options)) {
    const cv::Mat warped = WarpFrameImage(still.image, frame, options);
    cv::Mat gray;
    cv::cvtColor(warped, gray, cv::COLOR_BGR2GRAY);
    double min_value = 0;
    cv::minMaxLoc(gray, &min_value);
    EXPECT_GT(min_value, 10.0) << frame.number;  // the source is in [30, 220] times a gain ≥ 0.85
  }
}

TEST(WarpVideo, FolderOfFacesAndBadOptions) {
  const auto dir = testing::ScratchDir("warp_video_folder");
  const Still still = MakeStill();
  for (const char* name : {"x/one", "x/two", "three"}) {
    std::filesystem::create_directories((dir / "faces" / name).parent_path());
    WriteStill(dir / "faces" / std::filesystem::path(name).parent_path(), still, std::filesystem::path(name).filename());
  }
  WarpVideoOptions options = TestOptions();
  options.frames = 3;
  const WarpFolderResult result = WriteWarpVideos(dir / "faces", dir / "out", 2, options);
  ASSERT_EQ(result.videos.size(), 2u);
  EXPECT_EQ(result.videos[0], dir / "out" / "three");
  EXPECT_EQ(result.videos[1], dir / "out" / "x_one");
  EXPECT_EQ(ReadFrameLandmarks(dir / "out" / "x_one" / "annot").size(), 3u);
  // A face's video does not depend on how many were asked for.
  WriteWarpVideos(dir / "faces", dir / "all", 0, options);
  EXPECT_EQ(ReadFileBytes(dir / "all" / "x_one" / "trajectory.csv"), ReadFileBytes(dir / "out" / "x_one" / "trajectory.csv"));
  options.frames = 0;
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("--frames must be at least 1"), std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([] { ParseWarpBorder("black"); }).find("unknown border mode 'black'"),
            std::string::npos);
}

}  // namespace
}  // namespace gombf
