#include "gombf/regression/training_views.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gombf/core/error.h"
#include "gombf/core/landmarks.h"
#include "gombf/core/random.h"

namespace gombf {

namespace {
constexpr uint64_t kScaledViewStream = 0x5ca1e;
constexpr uint64_t kPhotometricViewStream = 0x9407;
constexpr int kMaxJpegQuality = 95;
}  // namespace

cv::Mat SampleView(const cv::Mat& file_image, const TrainingSample& sample) {
  cv::Mat view = file_image;
  if (sample.mirrored) {
    view = cv::Mat();  // a new buffer: never flip the caller's image in place
    cv::flip(file_image, view, 1);
  }
  const PinholeCamera& camera = sample.camera;
  const bool resized =
      camera.width > 0 && camera.height > 0 && (view.cols != camera.width || view.rows != camera.height);
  if (!resized) return view;
  const double scale_x = static_cast<double>(camera.width) / view.cols;
  GOMBF_CHECK(std::abs(scale_x - sample.image_scale) <= 1.0 / view.cols + 1e-9,
              "training image {}: the label is for a {}x{} view, the file is {}x{} (image scale {})",
              sample.image.string(), camera.width, camera.height, view.cols, view.rows, sample.image_scale);
  cv::Mat scaled;
  cv::resize(view, scaled, cv::Size(camera.width, camera.height), 0, 0,
             scale_x < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return scaled;
}

TrainingSample ScaledSample(const TrainingSample& sample, double scale) {
  GOMBF_CHECK(std::isfinite(scale) && scale > 0.01 && scale <= 16, "scaled view: scale {} (expected 0.01..16)", scale);
  GOMBF_CHECK(sample.camera.width > 0 && sample.camera.height > 0, "scaled view of {}: the sample has no image size",
              sample.image.string());
  TrainingSample view = sample;
  view.camera.width = std::max(1, static_cast<int>(std::lround(sample.camera.width * scale)));
  view.camera.height = std::max(1, static_cast<int>(std::lround(sample.camera.height * scale)));
  const double kx = static_cast<double>(view.camera.width) / sample.camera.width;
  const double ky = static_cast<double>(view.camera.height) / sample.camera.height;
  const double o = sample.pixel_origin;
  const auto map_x = [&](double x) { return (x - o + 0.5) * kx - 0.5 + o; };
  const auto map_y = [&](double y) { return (y - o + 0.5) * ky - 0.5 + o; };
  for (int i = 0; i < kNumLandmarks; ++i) {
    view.landmarks_px(0, i) = map_x(sample.landmarks_px(0, i));
    view.landmarks_px(1, i) = map_y(sample.landmarks_px(1, i));
    view.displacement_px(0, i) = sample.displacement_px(0, i) * kx;
    view.displacement_px(1, i) = sample.displacement_px(1, i) * ky;
  }
  // Square pixels: one focal length; kx and ky differ by less than one pixel in the view's size.
  view.camera.focal_length_px = sample.camera.focal_length_px * 0.5 * (kx + ky);
  view.camera.cx = map_x(sample.camera.cx);
  view.camera.cy = map_y(sample.camera.cy);
  view.image_scale = sample.image_scale * kx;
  return view;
}

void ScaledViewOptions::Validate() const {
  GOMBF_CHECK(copies >= 0 && copies <= 16, "scaled views: --scale-copies {} (expected 0..16)", copies);
  GOMBF_CHECK(std::isfinite(min_eye_px) && std::isfinite(max_eye_px) && min_eye_px >= 8 && max_eye_px >= min_eye_px &&
                  max_eye_px <= 1000,
              "scaled views: eye distance range {}..{} px (expected 8 <= min <= max <= 1000)", min_eye_px, max_eye_px);
}

TrainingSet AddScaledViews(const TrainingSet& set, const ScaledViewOptions& options) {
  options.Validate();
  TrainingSet out;
  out.model_fingerprint = set.model_fingerprint;
  out.expression_names = set.expression_names;
  out.samples.reserve(set.samples.size() * (options.copies == 0 ? 1 : options.copies + 1));
  const double log_min = std::log(options.min_eye_px), log_max = std::log(options.max_eye_px);
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const TrainingSample& sample = set.samples[i];
    if (options.copies > 0) out.samples.push_back(sample);
    const double eye = OuterEyeCornerDistance(sample.landmarks_px);
    for (int c = 0; c < std::max(options.copies, 1); ++c) {
      Rng rng(SeedForItem(options.seed, kScaledViewStream, i * 17 + c));
      const double wanted = std::exp(UniformDouble(rng, log_min, log_max));
      const double scale = eye > 0 ? wanted / eye : 1.0;
      if (scale >= 1.0) {
        if (options.copies == 0) out.samples.push_back(sample);
        continue;  // never enlarged: that adds no information
      }
      out.samples.push_back(ScaledSample(sample, scale));
    }
  }
  return out;
}

void PhotometricViewOptions::Validate() const {
  GOMBF_CHECK(std::isfinite(share) && share >= 0 && share <= 1, "photometric views: share {} must be in [0, 1]", share);
  GOMBF_CHECK(std::isfinite(max_contrast_change) && max_contrast_change >= 0 && max_contrast_change < 1,
              "photometric views: contrast change {} must be in [0, 1)", max_contrast_change);
  GOMBF_CHECK(std::isfinite(max_blur_sigma) && max_blur_sigma >= 0 && max_blur_sigma <= 10,
              "photometric views: blur σ {} must be in [0, 10] px", max_blur_sigma);
  GOMBF_CHECK(std::isfinite(max_noise_sigma) && max_noise_sigma >= 0 && max_noise_sigma <= 64,
              "photometric views: noise σ {} must be in [0, 64] grey levels", max_noise_sigma);
  GOMBF_CHECK((min_jpeg_quality >= 1 && min_jpeg_quality <= kMaxJpegQuality) || min_jpeg_quality == 100,
              "photometric views: JPEG quality {} must be in [1, {}], or 100 for none", min_jpeg_quality,
              kMaxJpegQuality);
}

cv::Mat PhotometricView(const cv::Mat& grey, const PhotometricViewOptions& options, uint64_t index) {
  GOMBF_CHECK(grey.type() == CV_8UC1, "photometric view: expected an 8-bit grey image");
  Rng rng(SeedForItem(options.seed, kPhotometricViewStream, index));
  if (!(UniformDouble(rng, 0, 1) < options.share)) return grey;
  // Every draw is made whatever the options, so changing one range leaves the others' draws alone.
  const double gain = UniformDouble(rng, 1 - options.max_contrast_change, 1 + options.max_contrast_change);
  const double blur_sigma = UniformDouble(rng, 0, options.max_blur_sigma);
  const double noise_sigma = UniformDouble(rng, 0, options.max_noise_sigma);
  const int quality = UniformInt(rng, std::min(options.min_jpeg_quality, kMaxJpegQuality), kMaxJpegQuality);
  const uint64_t noise_seed = rng();

  cv::Mat view;
  const double mean = cv::mean(grey)[0];
  grey.convertTo(view, CV_32F, gain, (1 - gain) * mean);
  if (blur_sigma > 0.05) cv::GaussianBlur(view, view, cv::Size(0, 0), blur_sigma, blur_sigma, cv::BORDER_REFLECT_101);
  if (noise_sigma > 0) {
    cv::Mat noise(view.size(), CV_32F);
    cv::RNG noise_rng(noise_seed);
    noise_rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
    view += noise;
  }
  cv::Mat degraded;
  view.convertTo(degraded, CV_8U);  // rounds and saturates
  if (options.min_jpeg_quality < 100) {
    std::vector<uint8_t> bytes;
    GOMBF_CHECK(cv::imencode(".jpg", degraded, bytes, {cv::IMWRITE_JPEG_QUALITY, quality}),
                "photometric view: JPEG encoding failed");
    degraded = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  }
  return degraded;
}

}  // namespace gombf
