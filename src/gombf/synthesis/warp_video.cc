#include "gombf/synthesis/warp_video.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numbers>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"

namespace gombf {

namespace {

// Stream ids for SeedForItem: one per random quantity family.
constexpr uint64_t kPathStream = 0x57a4;
constexpr uint64_t kFaceStream = 0x57a5;

// A smooth signal in [-1, 1]: a weighted sum of three sinusoids with random periods and phases.
class SmoothPath {
 public:
  SmoothPath(Rng& rng, double min_period) {
    double total = 0;
    for (auto& wave : waves_) {
      wave.period = UniformDouble(rng, min_period, 4.0 * min_period);
      wave.phase = UniformDouble(rng, 0.0, 2.0 * std::numbers::pi);
      wave.weight = UniformDouble(rng, 0.3, 1.0);
      total += wave.weight;
    }
    for (auto& wave : waves_) wave.weight /= total;
  }
  double At(double frame) const {
    double value = 0;
    for (const auto& wave : waves_) value += wave.weight * std::sin(2.0 * std::numbers::pi * frame / wave.period + wave.phase);
    return value;
  }

 private:
  struct Wave {
    double period, phase, weight;
  };
  Wave waves_[3];
};

std::string CsvTrajectory(const std::vector<WarpFrameParameters>& frames) {
  std::string csv = "frame,tx_px,ty_px,rotation_deg,scale,brightness_gain,m00,m01,m02,m10,m11,m12\n";
  for (const auto& f : frames) {
    const auto& m = f.frame_from_source;
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", f.number, f.translation_px.x(), f.translation_px.y(),
                       f.rotation_rad * 180.0 / std::numbers::pi, f.scale, f.brightness_gain, m(0, 0), m(0, 1),
                       m(0, 2), m(1, 0), m(1, 1), m(1, 2));
  }
  return csv;
}

}  // namespace

WarpBorder ParseWarpBorder(const std::string& name) {
  if (name == "reflect") return WarpBorder::kReflect;
  if (name == "replicate") return WarpBorder::kReplicate;
  Fail("unknown border mode '{}' (expected reflect or replicate)", name);
}

void WarpVideoOptions::Validate() const {
  GOMBF_CHECK(frames >= 1, "warp video: --frames must be at least 1, got {}", frames);
  GOMBF_CHECK(width >= 16 && height >= 16, "warp video: frame size {}x{} is too small", width, height);
  GOMBF_CHECK(face_share > 0 && face_share <= 1.5, "warp video: face share {} must be in (0, 1.5]", face_share);
  GOMBF_CHECK(max_translation >= 0 && max_translation <= 0.5, "warp video: max translation {} must be in [0, 0.5]",
              max_translation);
  GOMBF_CHECK(max_rotation_deg >= 0 && max_rotation_deg <= 180, "warp video: max rotation {}° must be in [0, 180]",
              max_rotation_deg);
  GOMBF_CHECK(max_scale_change >= 0 && max_scale_change <= 2, "warp video: max scale change {} must be in [0, 2]",
              max_scale_change);
  GOMBF_CHECK(max_brightness_change >= 0 && max_brightness_change < 1,
              "warp video: max brightness change {} must be in [0, 1)", max_brightness_change);
  GOMBF_CHECK(min_period_frames >= 2, "warp video: min period {} frames must be at least 2", min_period_frames);
  GOMBF_CHECK(jpeg_quality >= 1 && jpeg_quality <= 100, "warp video: JPEG quality {} must be in [1, 100]",
              jpeg_quality);
}

std::vector<WarpFrameParameters> MakeWarpTrajectory(const Landmarks2D& source_landmarks_pts,
                                                    const WarpVideoOptions& options) {
  options.Validate();
  GOMBF_CHECK(source_landmarks_pts.allFinite(), "warp video: source landmarks are not finite");
  const Landmarks2D source = source_landmarks_pts.array() - options.pts_origin;
  const Eigen::Vector2d low = source.rowwise().minCoeff(), high = source.rowwise().maxCoeff();
  const Eigen::Vector2d face_centre = 0.5 * (low + high);
  const double face_height = high.y() - low.y();
  GOMBF_CHECK(face_height > 1, "warp video: landmark box is {:.2f} px tall (degenerate annotation)", face_height);
  const double base_scale = options.face_share * options.height / face_height;
  const Eigen::Vector2d frame_centre(0.5 * (options.width - 1), 0.5 * (options.height - 1));

  Rng rng(SeedForItem(options.seed, kPathStream));
  const SmoothPath path_x(rng, options.min_period_frames), path_y(rng, options.min_period_frames),
      path_rotation(rng, options.min_period_frames), path_scale(rng, options.min_period_frames),
      path_gain(rng, options.min_period_frames);
  std::vector<WarpFrameParameters> frames(options.frames);
  for (int i = 0; i < options.frames; ++i) {
    WarpFrameParameters& f = frames[i];
    f.number = i + 1;
    f.translation_px = Eigen::Vector2d(options.max_translation * options.width * path_x.At(i),
                                       options.max_translation * options.height * path_y.At(i));
    f.rotation_rad = options.max_rotation_deg * std::numbers::pi / 180.0 * path_rotation.At(i);
    // Log-symmetric: growing by 1+s and shrinking by 1/(1+s) are equally likely.
    f.scale = std::exp(std::log1p(options.max_scale_change) * path_scale.At(i));
    f.brightness_gain = 1.0 + options.max_brightness_change * path_gain.At(i);
    const double s = base_scale * f.scale, c = std::cos(f.rotation_rad), n = std::sin(f.rotation_rad);
    Eigen::Matrix2d linear;
    linear << s * c, -s * n, s * n, s * c;
    f.frame_from_source.leftCols<2>() = linear;
    f.frame_from_source.col(2) = frame_centre + f.translation_px - linear * face_centre;
  }
  return frames;
}

cv::Mat WarpFrameImage(const cv::Mat& source_bgr, const WarpFrameParameters& frame, const WarpVideoOptions& options) {
  GOMBF_CHECK(!source_bgr.empty(), "warp video: empty source image");
  cv::Mat matrix(2, 3, CV_64F);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) matrix.at<double>(r, c) = frame.frame_from_source(r, c);
  cv::Mat warped;
  cv::warpAffine(source_bgr, warped, matrix, cv::Size(options.width, options.height), cv::INTER_LINEAR,
                 options.border == WarpBorder::kReflect ? cv::BORDER_REFLECT_101 : cv::BORDER_REPLICATE);
  if (frame.brightness_gain != 1.0) warped.convertTo(warped, -1, frame.brightness_gain, 0.0);
  return warped;
}

Landmarks2D WarpLandmarks(const Landmarks2D& source_landmarks_pts, const WarpFrameParameters& frame,
                          const WarpVideoOptions& options) {
  const Landmarks2D zero_based = source_landmarks_pts.array() - options.pts_origin;
  Landmarks2D warped = frame.frame_from_source.leftCols<2>() * zero_based;
  warped.colwise() += frame.frame_from_source.col(2);
  return warped.array() + options.pts_origin;
}

std::vector<WarpFrameParameters> WriteWarpVideo(const std::filesystem::path& image, const std::filesystem::path& pts,
                                                const std::filesystem::path& out, const WarpVideoOptions& options) {
  const cv::Mat source = ReadImage(image);
  const Landmarks2D landmarks = ReadPts(pts);
  const auto trajectory = MakeWarpTrajectory(landmarks, options);
  const char* extension = options.png ? ".png" : ".jpg";
  for (const WarpFrameParameters& frame : trajectory) {
    WriteImage(out / kFrameImagesFolder / FrameFileName(frame.number, extension), WarpFrameImage(source, frame, options),
               options.jpeg_quality);
    WritePts(out / kAnnotationFolder / FrameFileName(frame.number, ".pts"), WarpLandmarks(landmarks, frame, options));
  }
  WriteTextFileAtomically(out / "trajectory.csv", CsvTrajectory(trajectory));
  WriteTextFileAtomically(out / "source.txt", fmt::format("image: {}\npts: {}\nseed: {}\n", std::filesystem::absolute(image).string(),
                                                          std::filesystem::absolute(pts).string(), options.seed));
  return trajectory;
}

WarpFolderResult WriteWarpVideos(const std::filesystem::path& faces, const std::filesystem::path& out_root, int count,
                                 const WarpVideoOptions& options) {
  options.Validate();
  GOMBF_CHECK(count >= 0, "warp video: --count must be non-negative, got {}", count);
  const FaceFolderListing listing = ListFaceFolder(faces);
  GOMBF_CHECK(!listing.faces.empty(), "{}: no annotated faces (image + .pts) in the folder", faces.string());
  const size_t total = listing.faces.size();
  const size_t chosen = count == 0 ? total : std::min<size_t>(count, total);
  std::vector<size_t> indices(chosen);
  for (size_t k = 0; k < chosen; ++k) indices[k] = k * total / chosen;  // spread over the sorted listing

  WarpFolderResult result;
  result.skipped_images = listing.images_without_pts;
  std::vector<std::filesystem::path> folders(chosen);
  for (size_t k = 0; k < chosen; ++k) {
    auto name = listing.faces[indices[k]].image.lexically_relative(faces);
    name.replace_extension();
    std::string folder = name.generic_string();
    for (char& c : folder)
      if (c == '/') c = '_';
    folders[k] = out_root / folder;
  }
  Progress progress("warp videos", chosen);
  std::vector<std::string> errors(chosen);
  std::vector<char> written(chosen, 0);
#pragma omp parallel for schedule(dynamic)
  for (long k = 0; k < static_cast<long>(chosen); ++k) {
    if (InterruptRequested()) continue;
    WarpVideoOptions face_options = options;
    face_options.seed = SeedForItem(options.seed, kFaceStream, indices[k]);
    try {
      const auto& face = listing.faces[indices[k]];
      WriteWarpVideo(face.image, face.pts, folders[k], face_options);
      written[k] = 1;
    } catch (const std::exception& e) {
      errors[k] = e.what();
    }
    progress.Advance();
  }
  progress.Finish();
  for (const auto& error : errors) GOMBF_CHECK(error.empty(), "warp video: {}", error);
  for (size_t k = 0; k < chosen; ++k)
    if (written[k]) result.videos.push_back(folders[k]);
  return result;
}

}  // namespace gombf
