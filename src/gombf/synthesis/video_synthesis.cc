#include "gombf/synthesis/video_synthesis.h"

#include <nlohmann/json.hpp>
#include <omp.h>
#include <opencv2/videoio.hpp>
#include <spdlog/spdlog.h>

#include <cmath>
#include <memory>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"
#include "gombf/io/image_io.h"
#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/render/face_renderer.h"
#include "gombf/render/overlay.h"
#include "gombf/render/scene_spec.h"
#include "gombf/synthesis/scene_prior.h"
#include "gombf/synthesis/skin_albedo.h"

namespace gombf {

namespace {

enum Stream : uint64_t { kMotion = 31, kEvents, kVideoLight, kVideoBackground, kVideoIdentity, kVideoSkin };

// A smooth random signal in about [−1, 1]: three sinusoids with random periods and phases.
struct SmoothSignal {
  double frequency[3], phase[3], weight[3];
  SmoothSignal(Rng& rng, double min_period_s, double max_period_s) {
    double total = 0;
    for (int k = 0; k < 3; ++k) {
      frequency[k] = 1.0 / UniformDouble(rng, min_period_s, max_period_s);
      phase[k] = UniformDouble(rng, 0, 2 * M_PI);
      weight[k] = UniformDouble(rng, 0.3, 1.0);
      total += weight[k];
    }
    for (double& w : weight) w /= total;
  }
  double operator()(double t) const {
    double value = 0;
    for (int k = 0; k < 3; ++k) value += weight[k] * std::sin(2 * M_PI * frequency[k] * t + phase[k]);
    return value * 1.4;  // three incoherent sinusoids rarely align: stretch toward [−1, 1]
  }
};

// Event start times from a renewal process with gaps in [min_gap, max_gap].
std::vector<double> EventTimes(Rng& rng, double duration, double min_gap, double max_gap) {
  std::vector<double> times;
  for (double t = UniformDouble(rng, 0.2, max_gap); t < duration; t += UniformDouble(rng, min_gap, max_gap))
    times.push_back(t);
  return times;
}

// 0 → 1 → 0 over [start, start + length], fast attack and slower release.
double Pulse(double t, double start, double length) {
  const double u = (t - start) / length;
  if (u <= 0 || u >= 1) return 0;
  return u < 0.35 ? std::sin(0.5 * M_PI * u / 0.35) : std::cos(0.5 * M_PI * (u - 0.35) / 0.65);
}

std::string CsvNumber(double value) { return fmt::format("{:.6g}", value); }

}  // namespace

void VideoSynthesisOptions::Validate() const {
  GOMBF_CHECK(style == SynthStyle::kPhong || style == SynthStyle::kIbl, "synth video: style must be phong or ibl");
  GOMBF_CHECK(width >= 32 && height >= 32 && width <= 4096 && height <= 4096,
              "synth video: size {}x{} outside [32, 4096]", width, height);
  GOMBF_CHECK(frames > 0, "synth video: --frames {} must be positive", frames);
  GOMBF_CHECK(std::isfinite(fps) && fps > 0, "synth video: --fps {} must be positive", fps);
  GOMBF_CHECK(!out_dir.empty(), "synth video: --out is required");
  GOMBF_CHECK(threads >= 0, "synth video: --threads {} must be >= 0", threads);
  GOMBF_CHECK(style == SynthStyle::kIbl || backgrounds.empty(), "synth video: --backgrounds applies to --style ibl");
}

std::vector<FaceState> SampleVideoTrajectory(const FaceModel& model, const PinholeCamera& camera,
                                             const VideoSynthesisOptions& options) {
  Rng identity_rng(SeedForItem(options.identity_seed, kVideoIdentity));
  Eigen::VectorXf identity(model.num_identities());
  for (int k = 0; k < model.num_identities(); ++k)
    identity[k] = float(StandardNormal(identity_rng)) * model.identity_stddev[k];
  Rng rng(SeedForItem(options.seed, kMotion));
  const SmoothSignal yaw(rng, 3, 10), pitch(rng, 3, 9), roll(rng, 4, 12), shift_x(rng, 4, 12), shift_y(rng, 4, 12),
      depth(rng, 5, 15), smile(rng, 4, 10);
  const double yaw_amplitude = UniformDouble(rng, 25, 40), pitch_amplitude = UniformDouble(rng, 10, 20),
               roll_amplitude = UniformDouble(rng, 4, 10);
  const double duration = options.frames / options.fps;
  Rng event_rng(SeedForItem(options.seed, kEvents));
  const std::vector<double> blinks = EventTimes(event_rng, duration, 2.0, 5.0);
  const std::vector<double> brow_raises = EventTimes(event_rng, duration, 3.0, 8.0);
  // Talking segments and a syllable rhythm.
  std::vector<std::pair<double, double>> talking;
  for (double t = UniformDouble(event_rng, 0, 1.5); t < duration;) {
    const double length = UniformDouble(event_rng, 2, 5);
    talking.emplace_back(t, t + length);
    t += length + UniformDouble(event_rng, 1, 3);
  }
  const double syllable_rate = UniformDouble(event_rng, 3, 5);
  const SmoothSignal syllable_jitter(event_rng, 0.5, 2), mouth_shape(event_rng, 0.4, 1.2);
  const double base_distance = DistanceForFaceSpan(model, camera, 0.35);
  auto index = [&](const char* name) { return model.ExpressionIndex(name); };
  const int jaw_open = index("jawOpen"), funnel = index("mouthFunnel"), pucker = index("mouthPucker"),
            close = index("mouthClose"), blink_l = index("eyeBlink_L"), blink_r = index("eyeBlink_R"),
            smile_l = index("mouthSmile_L"), smile_r = index("mouthSmile_R"), brow_in_l = index("browInnerUp_L"),
            brow_in_r = index("browInnerUp_R"), brow_out_l = index("browOuterUp_L"),
            brow_out_r = index("browOuterUp_R");
  auto set = [](Eigen::VectorXf& e, int j, double w) {
    if (j >= 0) e[j] = static_cast<float>(std::clamp(std::max<double>(e[j], w), 0.0, 1.0));
  };
  std::vector<FaceState> states(options.frames);
  for (int f = 0; f < options.frames; ++f) {
    const double t = f / options.fps;
    FaceState& s = states[f];
    s.identity = identity;
    s.rotation = {Radians(yaw_amplitude * std::clamp(yaw(t), -1.0, 1.0)),
                  Radians(pitch_amplitude * std::clamp(pitch(t), -1.0, 1.0)),
                  Radians(roll_amplitude * std::clamp(roll(t), -1.0, 1.0))};
    const double distance = base_distance * (1.0 + 0.2 * std::clamp(depth(t), -1.0, 1.0));
    s.translation_cm = TranslationForDistance(model, CameraFromModelRotation(s.rotation), distance);
    s.translation_cm.x() += 3.0 * std::clamp(shift_x(t), -1.0, 1.0);
    s.translation_cm.y() += 2.0 * std::clamp(shift_y(t), -1.0, 1.0);
    s.expression = Eigen::VectorXf::Zero(model.num_expressions());
    double blink = 0, brow = 0;
    for (const double start : blinks) blink = std::max(blink, Pulse(t, start, 0.25));
    for (const double start : brow_raises) brow = std::max(brow, 0.8 * Pulse(t, start, 0.9));
    set(s.expression, blink_l, blink);
    set(s.expression, blink_r, blink);
    set(s.expression, brow_in_l, brow);
    set(s.expression, brow_in_r, brow);
    set(s.expression, brow_out_l, 0.7 * brow);
    set(s.expression, brow_out_r, 0.7 * brow);
    double talk = 0;
    for (const auto& [begin, end] : talking)
      if (t >= begin && t < end) talk = std::min({1.0, (t - begin) / 0.2, (end - t) / 0.2});
    if (talk > 0) {
      const double syllable = 0.5 + 0.5 * std::sin(2 * M_PI * syllable_rate * t + 2.0 * syllable_jitter(t));
      set(s.expression, jaw_open, talk * (0.05 + 0.35 * syllable));
      const double shape = mouth_shape(t);
      set(s.expression, funnel, talk * std::max(0.0, shape) * 0.6);
      set(s.expression, pucker, talk * std::max(0.0, -shape) * 0.5);
      set(s.expression, close, talk * (1 - syllable) * 0.2);
    }
    const double smiling = std::clamp(1.5 * (smile(t) - 0.3), 0.0, 1.0) * (1 - 0.5 * talk);
    set(s.expression, smile_l, smiling);
    set(s.expression, smile_r, smiling);
  }
  return states;
}

OutputFolderLayout SynthVideoOutputLayout() {
  return {
      {"imgs/", "annot/", "preview.mp4", "preview.partial.mp4", "ground_truth.csv", "identity.json", "*.partial.*"}};
}

VideoSynthesisReport SynthesizeVideo(const FaceModel& model, const VideoSynthesisOptions& options) {
  options.Validate();
  const Stopwatch clock;
  const PinholeCamera camera = PinholeCamera::Default(options.width, options.height);
  const std::vector<FaceState> states = SampleVideoTrajectory(model, camera, options);
  const LandmarkBasis basis(model);
  Rng skin_rng(SeedForItem(options.identity_seed, kVideoSkin));
  const Eigen::Matrix3Xf albedo = ProceduralFaceAlbedo(model, SkinAppearance::Sample(skin_rng));
  // One light and one background for the whole clip.
  Rng light_rng(SeedForItem(options.seed, kVideoLight));
  Rng background_rng(SeedForItem(options.seed, kVideoBackground));
  Lighting lighting;
  cv::Mat background;
  if (options.style == SynthStyle::kPhong) {
    const std::vector<PhongLight> table = PhongLightTable(SeedForItem(options.seed, kVideoLight, 1));
    lighting = Lighting::Phong(table[UniformInt(light_rng, 0, static_cast<int>(table.size()) - 1)]);
    background = NoiseBackground(background_rng, options.width, options.height);
  } else {
    lighting = Lighting::Sh(SampleShLighting(light_rng));
    if (!options.backgrounds.empty()) {
      const auto files = ListImages(options.backgrounds, "--backgrounds");
      background = RandomCrop(background_rng, ReadImage(files[UniformInt(background_rng, 0, int(files.size()) - 1)]),
                              options.width, options.height);
    } else {
      background = ProceduralBackground(background_rng, options.width, options.height);
    }
  }
  const std::filesystem::path images_dir = options.out_dir / kFrameImagesFolder;
  const std::filesystem::path annot_dir = options.out_dir / kAnnotationFolder;
  ClearOwnedOutputs(options.out_dir, SynthVideoOutputLayout());  // no frame of an earlier, longer video stays
  std::filesystem::create_directories(images_dir);
  std::filesystem::create_directories(annot_dir);
  const int threads = ResolveThreadCount(options.threads);
  RenderOptions render_options;
  render_options.threads = 1;
  render_options.supersampling = options.supersampling;
  std::vector<std::unique_ptr<FaceRenderer>> renderers;
  for (int k = 0; k < threads; ++k) renderers.push_back(std::make_unique<FaceRenderer>(model, render_options));
  std::unique_ptr<cv::VideoWriter> preview;
  // Written under a temporary name and renamed once closed: a killed run leaves no unplayable preview.mp4.
  const std::filesystem::path preview_file = options.out_dir / "preview.partial.mp4";
  if (options.write_preview) {
    preview = std::make_unique<cv::VideoWriter>(preview_file.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                                                options.fps, cv::Size(options.width, options.height));
    if (!preview->isOpened()) {
      spdlog::warn("synth video: this OpenCV cannot write {} (mp4v); skipping the preview", preview_file.string());
      preview.reset();
    }
  }
  std::vector<Landmarks2D> landmarks(options.frames);
  Progress progress("synth video", options.frames);
  const int chunk = 4 * threads;
  int finished = 0;
  for (int first = 0; first < options.frames && !InterruptRequested(); first += chunk) {
    const int last = std::min(options.frames, first + chunk);
    std::vector<cv::Mat> frames(last - first);
    std::string error;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int f = first; f < last; ++f) {
      try {
        FaceRenderer& renderer = *renderers[omp_get_thread_num()];
        const FaceState& s = states[f];
        FaceRenderRequest request = RenderRequestFor(s);
        request.albedo = &albedo;
        RenderTarget target;
        target.color = background.clone();
        renderer.Render(request, lighting, camera, target);
        WriteImage(images_dir / FrameFileName(f + 1, ".jpg"), target.color, options.jpeg_quality);
        landmarks[f] = ExactLandmarks(basis, s.identity.cast<double>(), s.expression.cast<double>(), s.rotation,
                                      s.translation_cm, camera);
        WritePts(annot_dir / FrameFileName(f + 1, ".pts"), landmarks[f]);
        frames[f - first] = target.color;
        progress.Advance();
      } catch (const std::exception& e) {
#pragma omp critical(synth_video_error)
        if (error.empty()) error = fmt::format("frame {}: {}", f + 1, e.what());
      }
    }
    GOMBF_CHECK(error.empty(), "synth video: {}", error);
    if (preview)
      for (int f = first; f < last; ++f) {
        cv::Mat shown = frames[f - first].clone();
        LandmarkStyle style;
        style.radius_px = 1.5;
        DrawLandmarks(shown, landmarks[f], style);
        preview->write(shown);
      }
    finished = last;
  }
  progress.Finish();
  if (preview) {
    preview->release();
    std::filesystem::rename(preview_file, options.out_dir / "preview.mp4");
  }
  // Ground truth for the frames written.
  std::string csv = "frame,yaw_deg,pitch_deg,roll_deg,tx_cm,ty_cm,tz_cm,focal_px,cx,cy,width,height";
  for (const auto& name : model.expression_names) csv += "," + name;
  csv += "\n";
  for (int f = 0; f < finished; ++f) {
    const FaceState& s = states[f];
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}", f + 1, CsvNumber(Degrees(s.rotation.yaw)),
                       CsvNumber(Degrees(s.rotation.pitch)), CsvNumber(Degrees(s.rotation.roll)),
                       CsvNumber(s.translation_cm.x()), CsvNumber(s.translation_cm.y()),
                       CsvNumber(s.translation_cm.z()), CsvNumber(camera.focal_length_px), CsvNumber(camera.cx),
                       CsvNumber(camera.cy), camera.width, camera.height);
    for (int j = 0; j < model.num_expressions(); ++j) csv += "," + CsvNumber(s.expression[j]);
    csv += "\n";
  }
  WriteTextFileAtomically(options.out_dir / "ground_truth.csv", csv);
  nlohmann::json info;
  info["identity"] =
      std::vector<float>(states[0].identity.data(), states[0].identity.data() + states[0].identity.size());
  info["identity_seed"] = options.identity_seed;
  info["seed"] = options.seed;
  info["style"] = std::string(SynthStyleName(options.style));
  info["frames"] = finished;
  info["complete"] = finished == options.frames;  // false after an interrupt: the frames so far
  info["fps"] = options.fps;
  info["camera"] = {{"focal_length_px", camera.focal_length_px},
                    {"cx", camera.cx},
                    {"cy", camera.cy},
                    {"width", camera.width},
                    {"height", camera.height}};
  info["model_fingerprint"] = fmt::format("{:016x}", model.Fingerprint());
  info["expression_names"] = model.expression_names;
  info["pts_pixel_origin"] = "0-based: (0, 0) is the centre of the top-left pixel (gombf's camera convention)";
  WriteTextFileAtomically(options.out_dir / "identity.json", info.dump(2) + "\n");
  VideoSynthesisReport report;
  report.frames = finished;
  report.seconds = clock.WallSeconds();
  report.frames_per_second = finished / std::max(report.seconds, 1e-9);
  return report;
}

}  // namespace gombf
