#include "gombf/synthesis/warp_video.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <numbers>

#include "error_message.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/random.h"
#include "gombf/fitting/face_detector.h"
#include "gombf/fitting/face_search.h"
#include "gombf/io/face_folder.h"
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
  for (int i = 0; i < kNumLandmarks; ++i)
    still.points.col(i) << UniformDouble(rng, 60, 140), UniformDouble(rng, 50, 150);
  still.points.col(kRightEyeOuterCorner) << 70, 80;  // 60 px apart
  still.points.col(kLeftEyeOuterCorner) << 130, 80;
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
  options.min_period_frames = 6;                                   // move a lot within a short test video
  options.mean_motion = 0;                                         // at the path's nominal rate
  options.min_eye_distance_px = options.max_eye_distance_px = 58;  // about the source's 60 px
  options.noise_sigma = 0;                                         // pixel checks below are exact up to interpolation
  options.png = true;
  options.seed = 9;
  return options;
}

// The test still written to a fresh scratch folder and warped with TestOptions() into DIR/video.
struct WarpedStill {
  std::filesystem::path dir;
  Still still;
  std::vector<WarpFrameParameters> trajectory;
  std::map<int64_t, Landmarks2D> annotations;  // DIR/video/annot, read back
};
WarpedStill WarpTestStill(const std::string& scratch_name) {
  WarpedStill warped{testing::ScratchDir(scratch_name), MakeStill(), {}, {}};
  const auto image = WriteStill(warped.dir, warped.still, "face");
  warped.trajectory = WriteWarpVideo(image, warped.dir / "face.pts", warped.dir / "video", TestOptions());
  warped.annotations = ReadFrameLandmarks(warped.dir / "video" / "annot");
  return warped;
}

TEST(WarpVideo, AnnotationsAreTheTransformedOriginal) {
  const auto [dir, still, trajectory, annotations] = WarpTestStill("warp_video_exact");
  const WarpVideoOptions options = TestOptions();
  ASSERT_EQ(trajectory.size(), 12u);
  ASSERT_EQ(annotations.size(), 12u);
  EXPECT_EQ(annotations.begin()->first, 1);
  double max_rotation = 0, max_shift = 0;
  for (const auto& frame : trajectory) {
    // Recompute from the trajectory's parameters (not from frame_from_source): s R (p − o − c) + centre + t + o,
    // with s = the eye distance asked for / the source's (60 px) × the frame's relative scale.
    const Eigen::Vector2d low = (still.points.array() - 1.0).rowwise().minCoeff();
    const Eigen::Vector2d high = (still.points.array() - 1.0).rowwise().maxCoeff();
    const double s = options.min_eye_distance_px / 60.0 * frame.scale;
    Eigen::Matrix2d R;
    R << std::cos(frame.rotation_rad), -std::sin(frame.rotation_rad), std::sin(frame.rotation_rad),
        std::cos(frame.rotation_rad);
    const Eigen::Vector2d centre(0.5 * (options.width - 1), 0.5 * (options.height - 1));
    const Landmarks2D& written = annotations.at(frame.number);
    for (int i = 0; i < kNumLandmarks; ++i) {
      const Eigen::Vector2d p = still.points.col(i).array() - 1.0;
      const Eigen::Vector2d expected =
          s * R * (p - 0.5 * (low + high)) + centre + frame.translation_px + Eigen::Vector2d(1, 1);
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

TEST(WarpVideo, FaceShareWhenNoEyeDistance) {
  const Still still = MakeStill();
  WarpVideoOptions options = TestOptions();
  options.min_eye_distance_px = options.max_eye_distance_px = 0;
  options.face_share = 0.5;
  const double box_height = still.points.row(1).maxCoeff() - still.points.row(1).minCoeff();
  for (const auto& frame : MakeWarpTrajectory(still.points, options)) {
    const Landmarks2D warped = WarpLandmarks(still.points, frame, options);
    const double height = warped.row(1).maxCoeff() - warped.row(1).minCoeff();
    if (std::abs(frame.rotation_rad) < 1e-9) EXPECT_NEAR(height, 0.5 * 240 * frame.scale, 1e-6);
    EXPECT_NEAR(frame.eye_distance_px, 60.0 * 0.5 * 240 / box_height * frame.scale, 1e-9);
  }
}

TEST(WarpVideo, EyeDistanceIsDrawnWithinTheRange) {
  const Still still = MakeStill();
  WarpVideoOptions options;  // the defaults: 55–85 px in 640×480
  options.frames = 30;
  double lowest = 1e9, highest = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    options.seed = seed;
    const auto trajectory = MakeWarpTrajectory(still.points, options);
    const double drawn = trajectory.front().eye_distance_px / trajectory.front().scale;
    EXPECT_GE(drawn, 55.0);
    EXPECT_LE(drawn, 85.0);
    lowest = std::min(lowest, drawn);
    highest = std::max(highest, drawn);
    for (const auto& frame : trajectory) {
      // The recorded eye distance is the one of the written landmarks, and only the ±15% scale moves it.
      EXPECT_NEAR(OuterEyeCornerDistance(WarpLandmarks(still.points, frame, options)), frame.eye_distance_px, 1e-9);
      EXPECT_NEAR(frame.eye_distance_px / drawn, frame.scale, 1e-9);
    }
  }
  EXPECT_LT(lowest, 60.0);  // uniform over the range, not a constant
  EXPECT_GT(highest, 80.0);
}

// Mean over frames 2..N of the mean landmark motion / eye distance, measured on the landmarks alone.
struct MotionStats {
  double mean = 0, max = 0;
};
MotionStats MeasuredMotion(const Still& still, const std::vector<WarpFrameParameters>& trajectory,
                           const WarpVideoOptions& options) {
  MotionStats stats;
  for (size_t i = 1; i < trajectory.size(); ++i) {
    const Landmarks2D a = WarpLandmarks(still.points, trajectory[i - 1], options);
    const Landmarks2D b = WarpLandmarks(still.points, trajectory[i], options);
    const double motion = (b - a).colwise().norm().mean() / OuterEyeCornerDistance(b);
    stats.mean += motion;
    stats.max = std::max(stats.max, motion);
  }
  stats.mean /= static_cast<double>(trajectory.size() - 1);
  return stats;
}

TEST(WarpVideo, LandmarkMotionHasTheRequestedMean) {
  const Still still = MakeStill();
  WarpVideoOptions options;
  options.frames = 120;
  double fast_peak = 0, gentle_peak = 0;
  for (const char* preset : {"gentle", "fast"}) {
    options.mean_motion = MotionPreset(preset);
    for (uint64_t seed = 1; seed <= 12; ++seed) {
      options.seed = seed;
      const auto trajectory = MakeWarpTrajectory(still.points, options);
      const MotionStats measured = MeasuredMotion(still, trajectory, options);
      EXPECT_NEAR(measured.mean, options.mean_motion, 0.01 * options.mean_motion) << preset << " seed " << seed;
      const WarpMotionStatistics recorded = MeasureWarpMotion(trajectory);
      EXPECT_NEAR(recorded.mean, measured.mean, 1e-9);
      EXPECT_NEAR(recorded.max, measured.max, 1e-9);
      EXPECT_EQ(trajectory.front().path_time, 0.0);  // the first frame does not depend on the speed
      (std::string(preset) == "fast" ? fast_peak : gentle_peak) =
          std::max(std::string(preset) == "fast" ? fast_peak : gentle_peak, measured.max);
    }
  }
  // Smooth sinusoids: peaks a few times the mean (fast: up to about 0.2 eye distances per frame).
  EXPECT_GT(fast_peak, 0.12);
  EXPECT_LT(fast_peak, 0.3);
  EXPECT_LT(gentle_peak, 0.07);
  // An explicit target, and the nominal rate when it is 0.
  options.mean_motion = 0.05;
  EXPECT_NEAR(MeasuredMotion(still, MakeWarpTrajectory(still.points, options), options).mean, 0.05, 5e-4);
  options.mean_motion = 0;
  const auto nominal = MakeWarpTrajectory(still.points, options);
  EXPECT_EQ(nominal[7].path_time, 7.0);
}

TEST(WarpVideo, PixelsAtLandmarksMatchTheSource) {
  const auto [dir, still, trajectory, annotations] = WarpTestStill("warp_video_pixels");
  const WarpVideoOptions options = TestOptions();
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

TEST(WarpVideo, NoBlackBorders) {
  const Still still = MakeStill();
  for (const WarpBorder border : {WarpBorder::kFlippedBlur, WarpBorder::kReflect, WarpBorder::kReplicate}) {
    WarpVideoOptions options = TestOptions();
    options.border = border;
    options.min_eye_distance_px = options.max_eye_distance_px = 0;
    options.face_share = 0.3;  // the 200 px photo cannot cover the frame: borders must be filled
    for (const auto& frame : MakeWarpTrajectory(still.points, options)) {
      const cv::Mat warped = WarpFrameImage(still.image, frame, options);
      cv::Mat gray;
      cv::cvtColor(warped, gray, cv::COLOR_BGR2GRAY);
      double min_value = 0;
      cv::minMaxLoc(gray, &min_value);
      EXPECT_GT(min_value, 10.0) << WarpBorderName(border) << " frame "
                                 << frame.number;  // source in [30, 220] × gain ≥ 0.85
    }
  }
}

// Mean |gradient| of the frame where the photo does not reach (its warped footprint, grown by 2 px).
double GradientOutsideThePhoto(const cv::Mat& frame_bgr, const cv::Mat& source, const WarpFrameParameters& frame) {
  cv::Mat matrix(2, 3, CV_64F);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) matrix.at<double>(r, c) = frame.frame_from_source(r, c);
  cv::Mat footprint;
  cv::warpAffine(cv::Mat(source.size(), CV_8U, cv::Scalar(255)), footprint, matrix, frame_bgr.size(), cv::INTER_NEAREST,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::dilate(footprint, footprint, cv::Mat(), cv::Point(-1, -1), 3);
  cv::Mat grey, dx, dy;
  cv::cvtColor(frame_bgr, grey, cv::COLOR_BGR2GRAY);
  cv::Sobel(grey, dx, CV_32F, 1, 0);
  cv::Sobel(grey, dy, CV_32F, 0, 1);
  cv::Mat magnitude = cv::abs(dx) + cv::abs(dy);
  return cv::mean(magnitude, footprint == 0)[0];
}

TEST(WarpVideo, BackgroundIsAnUpsideDownBlurNotAReflection) {
  Still still = MakeStill();
  cv::randu(still.image, 0, 255);  // rich detail: a reflection shows it, the blurred background cannot
  WarpVideoOptions options = TestOptions();
  options.min_eye_distance_px = options.max_eye_distance_px = 30;
  for (const auto& frame : MakeWarpTrajectory(still.points, options)) {
    options.border = WarpBorder::kReflect;
    const double reflected = GradientOutsideThePhoto(WarpFrameImage(still.image, frame, options), still.image, frame);
    options.border = WarpBorder::kFlippedBlur;
    const WarpBackground background = MakeWarpBackground(still.image, options);
    const double blurred =
        GradientOutsideThePhoto(WarpFrameImage(still.image, frame, options, &background), still.image, frame);
    EXPECT_GT(reflected, 100.0) << frame.number;
    EXPECT_LT(blurred, 0.05 * reflected) << frame.number;
  }
  // The background is the photo turned upside down: its top rows hold what the bottom of the photo holds.
  cv::Mat top_dark(200, 200, CV_8UC3, cv::Scalar(200, 200, 200));
  top_dark(cv::Rect(0, 0, 200, 100)).setTo(cv::Scalar(20, 20, 20));
  options.border = WarpBorder::kFlippedBlur;
  const cv::Mat background = MakeWarpBackground(top_dark, options).image;
  EXPECT_GT(cv::mean(background.row(2))[0], 150.0);
  EXPECT_LT(cv::mean(background.row(background.rows - 3))[0], 70.0);
}

TEST(WarpVideo, NoiseHasTheRequestedSigmaAndIsSeeded) {
  const Still still = MakeStill();
  WarpVideoOptions options = TestOptions();
  const auto trajectory = MakeWarpTrajectory(still.points, options);
  const cv::Mat clean = WarpFrameImage(still.image, trajectory[3], options);
  options.noise_sigma = 3;
  const cv::Mat noisy = WarpFrameImage(still.image, trajectory[3], options);
  EXPECT_EQ(cv::norm(noisy, WarpFrameImage(still.image, trajectory[3], options), cv::NORM_INF), 0.0);
  cv::Mat difference;
  cv::subtract(noisy, clean, difference, cv::noArray(), CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(difference.reshape(1), mean, stddev);
  EXPECT_NEAR(stddev[0], 3.0, 0.3);  // (+ the rounding of both images)
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  EXPECT_GT(cv::norm(noisy, WarpFrameImage(still.image, trajectory[4], options), cv::NORM_L1), 0.0);
}

// On real faces: Haar (alt2, as the tracker's initializer uses it) finds (almost) nothing in the
// flipped-blur background, only in the photo: the annotated face and, rarely, another person or a false
// alarm the photo itself holds. The reflected border puts copies of the face into the frame.
struct HaarCounts {
  int frames = 0, on_face = 0, in_background = 0, elsewhere_in_photo = 0, frames_with_two_on_face = 0;
};
HaarCounts CountHaarFaces(const FaceFolderListing& listing, WarpBorder border) {
  FaceDetector detector(FaceSearchOptions{}.detector);  // alt2 on CLAHE, as the face search runs it
  WarpVideoOptions options;                             // the defaults: webcam scale, noise, gentle motion
  options.border = border;
  options.frames = 60;
  HaarCounts counts;
  for (size_t k = 0; k < 12; ++k) {
    const auto& face = listing.faces[k * listing.faces.size() / 12];
    const cv::Mat source = ReadImage(face.image);
    const Landmarks2D points = ReadPts(face.pts);
    options.seed = 100 + k;
    const auto trajectory = MakeWarpTrajectory(points, options);
    const WarpBackground background = MakeWarpBackground(source, options);
    for (size_t f = 0; f < trajectory.size(); f += 20) {
      const cv::Mat image = WarpFrameImage(source, trajectory[f], options, &background);
      const Landmarks2D truth = WarpLandmarks(points, trajectory[f], options);
      // The box Haar gives this face (../shared/NOTES.md: side 1.14 × the landmark box's larger side,
      // centre 0.17 × that side above the landmark box centre).
      const double landmark_side = std::max(truth.row(0).maxCoeff() - truth.row(0).minCoeff(),
                                            truth.row(1).maxCoeff() - truth.row(1).minCoeff());
      const double side = 1.14 * landmark_side;
      const cv::Point2d centre(0.5 * (truth.row(0).maxCoeff() + truth.row(0).minCoeff()),
                               0.5 * (truth.row(1).maxCoeff() + truth.row(1).minCoeff()) - 0.17 * landmark_side);
      const cv::Rect2d expected(centre.x - 0.5 * side, centre.y - 0.5 * side, side, side);
      cv::Mat matrix(2, 3, CV_64F);
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) matrix.at<double>(r, c) = trajectory[f].frame_from_source(r, c);
      cv::Mat footprint;
      cv::warpAffine(cv::Mat(source.size(), CV_8U, cv::Scalar(255)), footprint, matrix, image.size(), cv::INTER_NEAREST,
                     cv::BORDER_CONSTANT, cv::Scalar(0));
      ++counts.frames;
      int on_face = 0;
      for (const cv::Rect& d : detector.Detect(image)) {
        const cv::Rect2d detection(d);
        const double iou = (detection & expected).area() / (detection | expected).area();
        const cv::Rect clipped = d & cv::Rect(0, 0, image.cols, image.rows);
        const double outside = 1.0 - cv::countNonZero(footprint(clipped)) / detection.area();
        if (iou >= 0.3) {
          ++on_face;
        } else if (outside > 0.3 || d.width > 1.5 * side) {
          // Made (partly) of the background, or larger than the face: the background's doing.
          ++counts.in_background;
          if (border == WarpBorder::kFlippedBlur)
            std::printf("  %s frame %lld: a box over the background at %dx%d+%d+%d (the real face near %dx%d+%d+%d)\n",
                        face.image.filename().c_str(), static_cast<long long>(trajectory[f].number), d.width, d.height,
                        d.x, d.y, cv::Rect(expected).width, cv::Rect(expected).height, cv::Rect(expected).x,
                        cv::Rect(expected).y);
        } else {
          ++counts.elsewhere_in_photo;  // another person in the photo, or a false alarm on its content
        }
      }
      counts.on_face += on_face;
      counts.frames_with_two_on_face += on_face > 1;
    }
  }
  return counts;
}

TEST(WarpVideo, HaarFindsNoFaceInTheBackgroundOfSharedFaces) {
  for (const char* set : {"data/faces/helen-train", "data/faces/afw"}) {
    GOMBF_REQUIRE_SHARED(faces, set);
    const FaceFolderListing listing = ListFaceFolder(faces);
    ASSERT_GE(listing.faces.size(), 8u);
    const HaarCounts blurred = CountHaarFaces(listing, WarpBorder::kFlippedBlur);
    // The reflected layout for comparison, on one set (Haar is slow).
    const HaarCounts reflected =
        std::string(set) == "data/faces/helen-train" ? CountHaarFaces(listing, WarpBorder::kReflect) : HaarCounts{};
    std::printf(
        "%s, Haar alt2 on %d webcam-scale frames of 12 faces: flipped-blur: %d on the face, %d in the "
        "background, %d elsewhere in the photo, %d frames with two on the face\n",
        set, blurred.frames, blurred.on_face, blurred.in_background, blurred.elsewhere_in_photo,
        blurred.frames_with_two_on_face);
    if (reflected.frames > 0)
      std::printf(
          "  the same frames with --border reflect: %d on the face, %d in the background, %d elsewhere in the "
          "photo\n",
          reflected.on_face, reflected.in_background, reflected.elsewhere_in_photo);
    // Haar is not perfect on any background: a rare large box partly over the background remains
    // (measured: helen 0, afw 2 of 36 frames), against one or two face copies per frame when reflected.
    EXPECT_LE(blurred.in_background, blurred.frames / 12) << set;
    if (reflected.frames > 0) EXPECT_LE(blurred.in_background * 10, reflected.in_background) << set;
    EXPECT_LE(blurred.frames_with_two_on_face, blurred.frames / 12) << set;
    EXPECT_GT(blurred.on_face, blurred.frames / 3) << set;  // the real face stays detectable
  }
}

TEST(WarpVideo, FolderOfFacesAndBadOptions) {
  const auto dir = testing::ScratchDir("warp_video_folder");
  const Still still = MakeStill();
  for (const char* name : {"x/one", "x/two", "three"}) {
    std::filesystem::create_directories((dir / "faces" / name).parent_path());
    WriteStill(dir / "faces" / std::filesystem::path(name).parent_path(), still,
               std::filesystem::path(name).filename());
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
  EXPECT_EQ(ReadFileBytes(dir / "all" / "x_one" / "trajectory.csv"),
            ReadFileBytes(dir / "out" / "x_one" / "trajectory.csv"));
  options.frames = 0;
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("--frames must be at least 1"),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([] { ParseWarpBorder("black"); }).find("unknown border mode 'black'"),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessageOf([] { MotionPreset("slow"); }).find("unknown motion preset 'slow'"),
            std::string::npos);
  options = TestOptions();
  options.min_eye_distance_px = 90;
  options.max_eye_distance_px = 60;
  EXPECT_NE(testing::ErrorMessageOf([&] { options.Validate(); }).find("--eye-distance 90,60"), std::string::npos);
}

TEST(WarpVideo, TrajectoryCsvAndSourceRecordMotionAndOptions) {
  const auto dir = testing::ScratchDir("warp_video_records");
  const Still still = MakeStill();
  const auto image = WriteStill(dir, still, "face");
  WarpVideoOptions options = TestOptions();
  options.mean_motion = kFastMeanMotion;
  options.noise_sigma = 2.5;
  const auto trajectory = WriteWarpVideo(image, dir / "face.pts", dir / "video", options);
  std::ifstream csv(dir / "video" / "trajectory.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.substr(header.rfind(',') + 1), "motion_eye");
  double sum = 0;
  int rows = 0;
  while (std::getline(csv, line)) {
    sum += std::stod(line.substr(line.rfind(',') + 1));
    ++rows;
  }
  EXPECT_EQ(rows, 12);
  EXPECT_NEAR(sum / 11, kFastMeanMotion, 1e-5);
  const std::string source = [&] {
    std::ifstream in(dir / "video" / "source.txt");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  for (const char* field : {"seed: 9\n", "mean_motion: 0.09\n", "noise_sigma: 2.5\n", "eye_distance_px: 58,58\n",
                            "border: flipped-blur\n", "measured_mean_motion: 0.09", "max_rotation_deg: 30\n"})
    EXPECT_NE(source.find(field), std::string::npos) << field << " in\n" << source;
}

}  // namespace
}  // namespace gombf
