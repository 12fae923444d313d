#include "gombf/synthesis/warp_video.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "gombf/core/binary_file.h"
#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/io/face_folder.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/training_set.h"
#include "gombf/io/video_folder.h"

namespace gombf {

namespace {

// Stream ids for SeedForItem: one per random quantity family.
constexpr uint64_t kPathStream = 0x57a4;
constexpr uint64_t kFaceStream = 0x57a5;
constexpr uint64_t kSizeStream = 0x57a6;
constexpr uint64_t kNoiseStream = 0x57a7;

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
    for (const auto& wave : waves_)
      value += wave.weight * std::sin(2.0 * std::numbers::pi * frame / wave.period + wave.phase);
    return value;
  }

 private:
  struct Wave {
    double period, phase, weight;
  };
  Wave waves_[3];
};

std::string CsvTrajectory(const std::vector<WarpFrameParameters>& frames) {
  std::string csv =
      "frame,tx_px,ty_px,rotation_deg,scale,brightness_gain,m00,m01,m02,m10,m11,m12,path_time,eye_distance_px,"
      "motion_eye\n";
  for (const auto& f : frames) {
    const auto& m = f.frame_from_source;
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", f.number, f.translation_px.x(),
                       f.translation_px.y(), f.rotation_rad * 180.0 / std::numbers::pi, f.scale, f.brightness_gain,
                       m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), f.path_time, f.eye_distance_px, f.motion);
  }
  return csv;
}

// Value in [0, 1] rising smoothly from the photo's edge over `feather` pixels (0-based pixel centres).
cv::Mat FeatherMask(cv::Size size, double feather) {
  cv::Mat mask(size, CV_32F);
  for (int y = 0; y < size.height; ++y) {
    float* row = mask.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const double edge = std::min({x + 0.5, y + 0.5, size.width - x - 0.5, size.height - y - 0.5});
      const double u = std::clamp(edge / feather, 0.0, 1.0);
      row[x] = static_cast<float>(u * u * (3.0 - 2.0 * u));  // smoothstep
    }
  }
  return mask;
}

cv::Mat AffineMat(const Eigen::Matrix<double, 2, 3>& m) {
  cv::Mat matrix(2, 3, CV_64F);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) matrix.at<double>(r, c) = m(r, c);
  return matrix;
}

}  // namespace

namespace {
constexpr std::array<EnumName<WarpBorder>, 3> kWarpBorderNames{{{WarpBorder::kFlippedBlur, "flipped-blur"},
                                                                {WarpBorder::kReflect, "reflect"},
                                                                {WarpBorder::kReplicate, "replicate"}}};
}  // namespace

WarpBorder ParseWarpBorder(const std::string& name) { return ValueNamed(kWarpBorderNames, name, "border mode"); }
std::string WarpBorderName(WarpBorder border) { return std::string(NameOf(kWarpBorderNames, border)); }

double MotionPreset(const std::string& name) {
  if (name == "gentle") return kGentleMeanMotion;
  if (name == "fast") return kFastMeanMotion;
  Fail("unknown motion preset '{}' (expected gentle or fast)", name);
}

void WarpVideoOptions::Validate() const {
  GOMBF_CHECK(frames >= 1, "warp video: --frames must be at least 1, got {}", frames);
  GOMBF_CHECK(width >= 16 && height >= 16, "warp video: frame size {}x{} is too small", width, height);
  GOMBF_CHECK(face_share > 0 && face_share <= 1.5, "warp video: face share {} must be in (0, 1.5]", face_share);
  GOMBF_CHECK((min_eye_distance_px == 0 && max_eye_distance_px == 0) ||
                  (min_eye_distance_px >= 4 && min_eye_distance_px <= max_eye_distance_px &&
                   max_eye_distance_px <= std::max(width, height)),
              "warp video: --eye-distance {},{} must be 0 (use --face-share) or 4 ≤ min ≤ max ≤ the frame size",
              min_eye_distance_px, max_eye_distance_px);
  GOMBF_CHECK(max_translation >= 0 && max_translation <= 0.5, "warp video: max translation {} must be in [0, 0.5]",
              max_translation);
  GOMBF_CHECK(max_rotation_deg >= 0 && max_rotation_deg <= 180, "warp video: max rotation {}° must be in [0, 180]",
              max_rotation_deg);
  GOMBF_CHECK(max_scale_change >= 0 && max_scale_change <= 2, "warp video: max scale change {} must be in [0, 2]",
              max_scale_change);
  GOMBF_CHECK(max_brightness_change >= 0 && max_brightness_change < 1,
              "warp video: max brightness change {} must be in [0, 1)", max_brightness_change);
  GOMBF_CHECK(min_period_frames >= 2, "warp video: min period {} frames must be at least 2", min_period_frames);
  GOMBF_CHECK(mean_motion >= 0 && mean_motion <= 1, "warp video: --mean-motion {} must be in [0, 1] eye distances",
              mean_motion);
  GOMBF_CHECK(noise_sigma >= 0 && noise_sigma <= 64, "warp video: --noise-sigma {} must be in [0, 64]", noise_sigma);
  GOMBF_CHECK(photo_extent == 0 || (photo_extent >= 1 && photo_extent <= 10),
              "warp video: --photo-extent {} must be 0 (whole photo) or in [1, 10]", photo_extent);
  GOMBF_CHECK(jpeg_quality >= 1 && jpeg_quality <= 100, "warp video: JPEG quality {} must be in [1, 100]",
              jpeg_quality);
}

WarpVideoOptions WarpVideoOptions::CropScale() {
  WarpVideoOptions options;
  options.min_eye_distance_px = options.max_eye_distance_px = 0;
  options.face_share = 0.4;
  options.max_rotation_deg = 20.0;
  options.mean_motion = 0;
  options.noise_sigma = 0;
  options.border = WarpBorder::kReflect;
  options.jpeg_quality = 95;
  return options;
}

std::string WarpVideoOptions::Describe() const {
  return fmt::format(
      "frames: {}\nwidth: {}\nheight: {}\neye_distance_px: {},{}\nface_share: {}{}\nmax_translation: {}\n"
      "max_rotation_deg: {}\nmax_scale_change: {}\nmax_brightness_change: {}\nmin_period_frames: {}\n"
      "mean_motion: {}{}\nnoise_sigma: {}\nphoto_extent: {}\npts_origin: {}\nborder: {}\nformat: {}\njpeg_quality: "
      "{}\nseed: {}\n",
      frames, width, height, min_eye_distance_px, max_eye_distance_px, face_share,
      uses_eye_distance() ? " (not used: eye distance)" : "", max_translation, max_rotation_deg, max_scale_change,
      max_brightness_change, min_period_frames, mean_motion, mean_motion > 0 ? "" : " (nominal rate)", noise_sigma,
      photo_extent, pts_origin, WarpBorderName(border), png ? "png" : "jpeg", jpeg_quality, seed);
}

WarpMotionStatistics MeasureWarpMotion(const std::vector<WarpFrameParameters>& frames) {
  WarpMotionStatistics stats;
  if (frames.size() < 2) return stats;
  for (size_t i = 1; i < frames.size(); ++i) {
    stats.mean += frames[i].motion;
    stats.max = std::max(stats.max, frames[i].motion);
  }
  stats.mean /= static_cast<double>(frames.size() - 1);
  return stats;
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
  const double source_eye = OuterEyeCornerDistance(source);
  double base_scale = options.face_share * options.height / face_height;
  if (options.uses_eye_distance()) {
    GOMBF_CHECK(source_eye > 1,
                "warp video: outer eye corners (points 37, 46) are {:.2f} px apart (degenerate "
                "annotation)",
                source_eye);
    Rng size_rng(SeedForItem(options.seed, kSizeStream));
    const double eye = options.min_eye_distance_px == options.max_eye_distance_px
                           ? options.min_eye_distance_px
                           : UniformDouble(size_rng, options.min_eye_distance_px, options.max_eye_distance_px);
    base_scale = eye / source_eye;
  }
  const Eigen::Vector2d frame_centre(0.5 * (options.width - 1), 0.5 * (options.height - 1));

  Rng rng(SeedForItem(options.seed, kPathStream));
  const SmoothPath path_x(rng, options.min_period_frames), path_y(rng, options.min_period_frames),
      path_rotation(rng, options.min_period_frames), path_scale(rng, options.min_period_frames),
      path_gain(rng, options.min_period_frames);
  auto frame_at = [&](double time, int64_t number) {
    WarpFrameParameters f;
    f.number = number;
    f.path_time = time;
    f.translation_px = Eigen::Vector2d(options.max_translation * options.width * path_x.At(time),
                                       options.max_translation * options.height * path_y.At(time));
    f.rotation_rad = options.max_rotation_deg * std::numbers::pi / 180.0 * path_rotation.At(time);
    // Log-symmetric: growing by 1+s and shrinking by 1/(1+s) are equally likely.
    f.scale = std::exp(std::log1p(options.max_scale_change) * path_scale.At(time));
    f.brightness_gain = 1.0 + options.max_brightness_change * path_gain.At(time);
    const double s = base_scale * f.scale, c = std::cos(f.rotation_rad), n = std::sin(f.rotation_rad);
    Eigen::Matrix2d linear;
    linear << s * c, -s * n, s * n, s * c;
    f.frame_from_source.leftCols<2>() = linear;
    f.frame_from_source.col(2) = frame_centre + f.translation_px - linear * face_centre;
    f.eye_distance_px = source_eye * s;
    return f;
  };
  // The path sampled every `step` nominal frames, with each frame's landmark motion.
  auto sample = [&](double step) {
    std::vector<WarpFrameParameters> frames(options.frames);
    Landmarks2D previous;
    for (int i = 0; i < options.frames; ++i) {
      frames[i] = frame_at(step * i, i + 1);
      Landmarks2D points = frames[i].frame_from_source.leftCols<2>() * source;
      points.colwise() += frames[i].frame_from_source.col(2);
      if (i > 0) frames[i].motion = (points - previous).colwise().norm().mean() / frames[i].eye_distance_px;
      previous = points;
    }
    return frames;
  };
  std::vector<WarpFrameParameters> frames = sample(1.0);
  if (options.mean_motion > 0 && options.frames >= 2) {
    // Rescale the time axis: find the step k (nominal frames per frame) whose mean motion is the target.
    // The motion is 0 at k = 0 and continuous in k, but not proportional to it (a larger k also covers
    // a longer stretch of the path), so bracket the target and bisect.
    const double nominal = MeasureWarpMotion(frames).mean;
    GOMBF_CHECK(nominal > 0,
                "warp video: the path does not move (all motion limits are 0): --mean-motion {} cannot "
                "be reached",
                options.mean_motion);
    auto motion_at = [&](double step) { return MeasureWarpMotion(sample(step)).mean; };
    double low = 0, high = options.mean_motion / nominal;
    for (int grow = 0; motion_at(high) < options.mean_motion; ++grow) {
      GOMBF_CHECK(grow < 60, "warp video: the path never reaches a mean motion of {}", options.mean_motion);
      low = high;
      high *= 2;
    }
    double step = high, mean = motion_at(high);
    for (int iteration = 0; iteration < 200 && std::abs(mean - options.mean_motion) > 1e-12 * options.mean_motion;
         ++iteration) {
      step = 0.5 * (low + high);
      mean = motion_at(step);
      (mean < options.mean_motion ? low : high) = step;
    }
    GOMBF_CHECK(std::abs(mean - options.mean_motion) <= 1e-9 * options.mean_motion,
                "warp video: could not time-scale the path to a mean motion of {} (reached {})", options.mean_motion,
                mean);
    frames = sample(step);
  }
  return frames;
}

WarpBackground MakeWarpBackground(const cv::Mat& source_bgr, const WarpVideoOptions& options,
                                  const Landmarks2D* source_landmarks_pts) {
  if (options.border != WarpBorder::kFlippedBlur) return {};
  GOMBF_CHECK(!source_bgr.empty(), "warp video: empty source image");
  // Upside down: a detector for upright faces finds no face in it, even before the blur.
  cv::Mat flipped;
  cv::rotate(source_bgr, flipped, cv::ROTATE_180);
  // Enlarged to cover the frame (centred), blurred at 1/8 of the frame size (the same as a very wide
  // blur at full size, and cheap), then brought back up.
  const cv::Size small((options.width + 7) / 8, (options.height + 7) / 8);
  const double cover =
      std::max(static_cast<double>(small.width) / flipped.cols, static_cast<double>(small.height) / flipped.rows);
  cv::Mat enlarged;
  cv::resize(flipped, enlarged, cv::Size(), cover, cover, cv::INTER_AREA);
  const int x0 = std::max(0, (enlarged.cols - small.width) / 2), y0 = std::max(0, (enlarged.rows - small.height) / 2);
  cv::Mat covered =
      enlarged(cv::Rect(x0, y0, std::min(small.width, enlarged.cols - x0), std::min(small.height, enlarged.rows - y0)))
          .clone();
  if (covered.size() != small) cv::resize(covered, covered, small, 0, 0, cv::INTER_LINEAR);
  // σ = 10% of the frame diagonal (80 px at 640×480), and the contrast halved around the mean colour:
  // the upside-down face leaves no pattern Haar takes for a face. (With σ = 5% and full contrast, boxes
  // larger than the photo, centred on it, were found on some afw faces; cutting the contrast to 30% made
  // the photo's edge stand out and gave other false boxes. Rarely, a box about twice the face's size
  // over the face and the background above it remains: 1 of 36 afw frames in the test.)
  const double sigma = 0.10 * std::hypot(small.width, small.height);
  cv::GaussianBlur(covered, covered, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT_101);
  const cv::Scalar mean_colour = cv::mean(covered);
  cv::addWeighted(covered, 0.5, cv::Mat(covered.size(), covered.type(), mean_colour), 0.5, 0.0, covered);
  WarpBackground background;
  cv::resize(covered, background.image, cv::Size(options.width, options.height), 0, 0, cv::INTER_LINEAR);
  // Feather over 6% of the photo's smaller side, at least 2 px: far from the face on the shared crops
  // (2× the landmark box), and no hard photo edge in the frame.
  background.feather_mask =
      FeatherMask(source_bgr.size(), std::max(2.0, 0.06 * std::min(source_bgr.cols, source_bgr.rows)));
  if (source_landmarks_pts && options.photo_extent > 0) {
    const Landmarks2D face = source_landmarks_pts->array() - options.pts_origin;
    const Eigen::Vector2d low = face.rowwise().minCoeff(), high = face.rowwise().maxCoeff();
    const Eigen::Vector2d half = 0.5 * options.photo_extent * (high - low);
    const Eigen::Vector2d centre(0.5 * (low.x() + high.x()), 0.5 * (low.y() + high.y()) - 0.15 * (high.y() - low.y()));
    const double feather = 0.25;  // of the radius: a soft edge, no outline Haar could take for a face
    for (int y = 0; y < source_bgr.rows; ++y) {
      float* row = background.feather_mask.ptr<float>(y);
      for (int x = 0; x < source_bgr.cols; ++x) {
        const double r = std::hypot((x - centre.x()) / half.x(), (y - centre.y()) / half.y());
        const double u = std::clamp((1.0 - r) / feather, 0.0, 1.0);
        row[x] *= static_cast<float>(u * u * (3.0 - 2.0 * u));
      }
    }
  }
  return background;
}

cv::Mat WarpFrameImage(const cv::Mat& source_bgr, const WarpFrameParameters& frame, const WarpVideoOptions& options,
                       const WarpBackground* background) {
  GOMBF_CHECK(!source_bgr.empty(), "warp video: empty source image");
  const cv::Mat matrix = AffineMat(frame.frame_from_source);
  const cv::Size size(options.width, options.height);
  cv::Mat warped;
  if (options.border == WarpBorder::kFlippedBlur) {
    WarpBackground own_background;
    if (background == nullptr || background->image.empty()) {
      own_background = MakeWarpBackground(source_bgr, options);
      background = &own_background;
    }
    GOMBF_CHECK(background->image.size() == size && background->image.type() == source_bgr.type() &&
                    background->feather_mask.size() == source_bgr.size(),
                "warp video: background is {}x{} for a {}x{} frame (made for another source or size?)",
                background->image.cols, background->image.rows, size.width, size.height);
    cv::Mat photo;
    cv::warpAffine(source_bgr, photo, matrix, size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    cv::Mat mask;
    cv::warpAffine(background->feather_mask, mask, matrix, size, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    const int channels = source_bgr.channels();
    GOMBF_CHECK(channels == 1 || channels == 3, "warp video: source has {} channels (expected 1 or 3)", channels);
    cv::Mat photo_f, background_f, mask3 = mask;
    photo.convertTo(photo_f, CV_32F);
    background->image.convertTo(background_f, CV_32F);
    if (channels == 3) {
      const cv::Mat planes[] = {mask, mask, mask};
      cv::merge(planes, 3, mask3);
    }
    cv::Mat composite = background_f + mask3.mul(photo_f - background_f);
    warped = composite;  // float until the end: one rounding
  } else {
    cv::warpAffine(source_bgr, warped, matrix, size, cv::INTER_LINEAR,
                   options.border == WarpBorder::kReflect ? cv::BORDER_REFLECT_101 : cv::BORDER_REPLICATE);
    if (frame.brightness_gain == 1.0 && options.noise_sigma == 0) return warped;
    warped.convertTo(warped, CV_32F);
  }
  warped *= frame.brightness_gain;
  if (options.noise_sigma > 0) {
    cv::Mat noise(warped.size(), warped.type());
    cv::RNG rng(SeedForItem(options.seed, kNoiseStream, static_cast<uint64_t>(frame.number)));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options.noise_sigma);
    warped += noise;
  }
  cv::Mat out;
  warped.convertTo(out, source_bgr.type());  // rounds and saturates to [0, 255]
  return out;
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
  const WarpBackground background = MakeWarpBackground(source, options, &landmarks);
  const char* extension = options.png ? ".png" : ".jpg";
  ClearOwnedOutputs(out, WarpVideoOutputLayout());  // no frame of an earlier, longer video stays
  for (const WarpFrameParameters& frame : trajectory) {
    WriteImage(out / kFrameImagesFolder / FrameFileName(frame.number, extension),
               WarpFrameImage(source, frame, options, &background), options.jpeg_quality);
    WritePts(out / kAnnotationFolder / FrameFileName(frame.number, ".pts"), WarpLandmarks(landmarks, frame, options));
  }
  WriteTextFileAtomically(out / "trajectory.csv", CsvTrajectory(trajectory));
  const WarpMotionStatistics motion = MeasureWarpMotion(trajectory);
  const double eye_at_scale_1 = trajectory.front().eye_distance_px / trajectory.front().scale;
  const double time_scale = trajectory.size() > 1 ? trajectory[1].path_time : 1.0;
  WriteTextFileAtomically(
      out / "source.txt",
      fmt::format("image: {}\npts: {}\n{}drawn_eye_distance_px: {:.4f}\ntime_scale: {:.6f}\n"
                  "measured_mean_motion: {:.6f}\nmeasured_max_motion: {:.6f}\n",
                  std::filesystem::absolute(image).string(), std::filesystem::absolute(pts).string(),
                  options.Describe(), eye_at_scale_1, time_scale, motion.mean, motion.max));
  return trajectory;
}

OutputFolderLayout WarpVideoOutputLayout() {
  return {{std::string(kFrameImagesFolder) + "/", std::string(kAnnotationFolder) + "/", "trajectory.csv", "source.txt",
           "*.partial.*"}};
}

OutputFolderLayout WarpVideosOutputLayout() {
  OutputFolderLayout layout;
  layout.owns_child = [](const std::filesystem::path& child) {
    std::error_code error;
    return std::filesystem::is_regular_file(child / "source.txt", error) &&
           std::filesystem::is_regular_file(child / "trajectory.csv", error);
  };
  return layout;
}

WarpFolderResult WriteWarpVideos(const std::filesystem::path& faces, const std::filesystem::path& out_root, int count,
                                 const WarpVideoOptions& options) {
  options.Validate();
  GOMBF_CHECK(count >= 0, "warp video: --count must be non-negative, got {}", count);
  FaceFolderListing listing = ListFaceFolder(faces);
  GOMBF_CHECK(!listing.faces.empty(), "{}: no annotated faces (image + .pts) in the folder", faces.string());
  if (options.holdout_only) {
    // Only faces of the fixed hold-out (io/training_set.h): a benchmark of faces no default training saw.
    std::erase_if(listing.faces, [](const auto& face) { return !IsHeldOutImage(face.image); });
    GOMBF_CHECK(!listing.faces.empty(), "{}: no face of the hold-out in the folder", faces.string());
  }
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
  ClearOwnedOutputs(out_root, WarpVideosOutputLayout());  // no video of an earlier, larger run stays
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
