#include "gombf/evaluation/demo_pipeline.h"
#include "gombf/tracking/track_outputs.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/markdown_table.h"
#include "gombf/core/progress.h"
#include "gombf/core/random.h"
#include "gombf/core/stopwatch.h"
#include "gombf/evaluation/metrics.h"
#include "gombf/evaluation/pipeline_steps.h"
#include "gombf/evaluation/plots.h"
#include "gombf/fitting/labeling.h"
#include "gombf/geometry/rotation.h"
#include "gombf/io/image_io.h"
#include "gombf/io/plot.h"
#include "gombf/io/training_set.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "gombf/render/face_renderer.h"
#include "gombf/render/overlay.h"
#include "gombf/regression/cascade_sizes.h"
#include "gombf/render/scene_spec.h"
#include "gombf/synthesis/image_synthesis.h"
#include "gombf/synthesis/video_synthesis.h"
#include "gombf/synthesis/warp_video.h"

namespace gombf {

namespace fs = std::filesystem;

CascadeOptions DemoOptions::DemoCascade() {
  return CascadeWithSizes({.stages = 8,
                           .ferns_per_modality = 60,
                           .features = 400,
                           .expression_starts = 20,
                           .rotation_starts = 6,
                           .translation_starts = 6});
}

DemoOptions DemoOptions::Tiny() {
  return {.gallery_size = 160,
          .full_gallery = false,
          .phong_images = 16,
          .ibl_images = 8,
          .image_size = 200,
          .supersampling = 1,
          .max_real_images = 24,
          .held_out_faces = 1,
          .cascade = CascadeWithSizes({.stages = 2,
                                       .ferns_per_modality = 5,
                                       .depth = 4,
                                       .features = 60,
                                       .expression_starts = 4,
                                       .rotation_starts = 2,
                                       .translation_starts = 2}),
          .video_frames = 8,
          .video_width = 320,
          .video_height = 240,
          .tracker_starts = 4};
}

void DemoOptions::Validate() const {
  GOMBF_CHECK(!model.empty(), "demo: no face model given");
  GOMBF_CHECK(fs::exists(model), "demo: face model {} does not exist (import one with `gombf model import-ict`)",
              model.string());
  GOMBF_CHECK(faces.empty() || fs::is_directory(faces), "demo: --faces {} is not a folder", faces.string());
  GOMBF_CHECK(videos.empty() || !faces.empty(), "demo: --video needs --faces (a tracker trained on real faces)");
  for (const auto& video : videos) GOMBF_CHECK(fs::exists(video), "demo: --video {} does not exist", video.string());
  GOMBF_CHECK(phong_images + ibl_images > 0 || !faces.empty(), "demo: no training images (phong and ibl counts are 0)");
  GOMBF_CHECK(video_frames > 0 && video_width >= 64 && video_height >= 64, "demo: bad test video size");
  GOMBF_CHECK(held_out_faces >= 0, "demo: held_out_faces must be ≥ 0");
  GOMBF_CHECK(cascade.stage.kind == RegressorKind::kGombf, "demo: the demo trains a GoMBF-Cascade, not {}",
              RegressorKindName(cascade.stage.kind));
}

namespace {

struct GalleryShot {
  std::string name;
  std::string expression;  // ParseExpressionSpec syntax
  double yaw_degrees = 0, pitch_degrees = 0;
};

// The face model in a few expressions and poses, each plain and with its wireframe and exact landmarks.
std::vector<fs::path> RenderGallery(const FaceModel& model, const LandmarkBasis& basis, const fs::path& dir, int size,
                                    bool full) {
  std::vector<GalleryShot> shots = {
      {"neutral", "", 0, 0},
      {"jaw-open", "jawOpen=0.8", 0, 0},
      {"surprise-yaw-20",
       "jawOpen=0.5,browInnerUp_L=1,browInnerUp_R=1,browOuterUp_L=0.8,browOuterUp_R=0.8,eyeWide_L=0.6,eyeWide_R=0.6",
       20, -5},
  };
  if (full) {
    shots.insert(shots.end(),
                 {
                     {"smile", "mouthSmile_L=0.9,mouthSmile_R=0.9,cheekSquint_L=0.4,cheekSquint_R=0.4", 0, 0},
                     {"blink", "eyeBlink_L=1,eyeBlink_R=1", 0, 0},
                     {"yaw-plus-30", "", 30, 0},
                     {"yaw-minus-30", "", -30, 0},
                     {"pitch-down-20", "", 0, 20},
                     {"pitch-up-20", "", 0, -20},
                 });
  }
  fs::create_directories(dir);
  const PinholeCamera camera = PinholeCamera::Default(size, size);
  RenderOptions options;
  options.supersampling = full ? 3 : 1;
  options.background_rgb = Eigen::Vector3f::Constant(0.04f);
  FaceRenderer renderer(model, options);
  const Lighting lighting = ParseLightSpec("phong");
  const FaceWireframe wireframe = FaceWireframe::Build(model);
  std::vector<cv::Mat> sheet_images;
  std::vector<std::string> captions;
  std::vector<fs::path> written;
  for (const GalleryShot& shot : shots) {
    const EulerAngles rotation{Radians(shot.yaw_degrees), Radians(shot.pitch_degrees), 0.0};
    FaceRenderRequest request;
    request.identity = Eigen::VectorXf::Zero(model.num_identities());
    request.expression = ParseExpressionSpec(shot.expression, model);
    request.R_cam_from_model = CameraFromModelRotation(rotation);
    request.translation_cm =
        TranslationForDistance(model, request.R_cam_from_model, DistanceForFaceSpan(model, camera, 0.5));
    RenderTarget target;
    renderer.Render(request, lighting, camera, target);
    WriteImage(dir / (shot.name + ".png"), target.color);
    written.push_back(dir / (shot.name + ".png"));
    // The overlay version: visible wireframe and the exact landmarks (contour re-selected).
    cv::Mat overlay = target.color.clone();
    WireframeStyle wire_style;
    wire_style.depth = &target;
    wire_style.color = cv::Scalar(220, 170, 40);
    wireframe.Draw(overlay, renderer.mesh().positions_in_cam, camera, wire_style);
    DrawLandmarks(overlay, ExactLandmarks(basis, request.identity.cast<double>(), request.expression.cast<double>(),
                                          rotation, request.translation_cm, camera));
    WriteImage(dir / (shot.name + "-overlay.png"), overlay);
    written.push_back(dir / (shot.name + "-overlay.png"));
    sheet_images.push_back(target.color);
    captions.push_back(shot.name);
    sheet_images.push_back(overlay);
    captions.push_back(shot.name + " + landmarks");
  }
  const fs::path sheet = dir / "contact-sheet.png";
  WriteImage(sheet, ContactSheet(sheet_images, captions, 6, size / 2, size / 2));
  written.insert(written.begin(), sheet);
  return written;
}

bool AnyFinite(const std::vector<PlotSeries>& series) {
  for (const PlotSeries& s : series)
    for (double y : s.y)
      if (std::isfinite(y)) return true;
  return false;
}

// Returns false (and writes nothing) when no frame has a value: gnuplot refuses an empty plot.
bool PlotPerFrame(const fs::path& png, const std::string& title, const std::string& y_label,
                  const std::vector<PlotSeries>& series) {
  if (!AnyFinite(series)) return false;
  LinePlot plot;
  plot.title = title;
  plot.x_label = "frame";
  plot.y_label = y_label;
  plot.series = series;
  plot.legend = series.size() > 1 ? "top right" : "off";
  WriteLinePlot(png, plot);
  return true;
}

std::vector<PlotSeries> ConvergenceSeries(const TrainingRun& run) {
  PlotSeries train{"training", {}, {}}, validation{"validation", {}, {}};
  for (const StageLog& log : run.logs) {
    train.x.push_back(log.stage);
    train.y.push_back(log.training.landmark_error_mean);
    if (log.validation) {
      validation.x.push_back(log.stage);
      validation.y.push_back(log.validation->landmark_error_mean);
    }
  }
  std::vector<PlotSeries> series = {train};
  if (!validation.x.empty()) series.push_back(validation);
  return series;
}

std::string Join(const std::vector<fs::path>& paths) {
  std::string text;
  for (const auto& p : paths) text += (text.empty() ? "" : ", ") + p.string();
  return text;
}

// The demo's cascade with the demo's seed and threads.
CascadeOptions DemoCascadeOptions(const DemoOptions& options) {
  CascadeOptions cascade = options.cascade;
  cascade.stage.threads = options.threads;
  cascade.seed = options.seed;
  cascade.threads = options.threads;
  cascade.Validate();
  return cascade;
}

}  // namespace

OutputFolderLayout DemoOutputLayout() {
  OutputFolderLayout layout{{".stages/", "gallery/", "train-*/", "labels/", "test-videos/", "test-video/", "tracks/",
                             "clips/", "tracker.gmbf*", "*.png", "report.md", "errors.csv"}};
  for (const std::string& entry : TrackOutputLayout().entries) layout.entries.push_back(entry);
  return layout;
}

DemoResult RunDemo(const DemoOptions& options) {
  options.Validate();
  const Stopwatch demo_clock;
  const fs::path out = options.out;
  std::vector<fs::path> inputs = {options.model, options.faces};
  inputs.insert(inputs.end(), options.videos.begin(), options.videos.end());
  // With overwrite, .stages/ is gone too, so every stage runs again.
  PreparePipelineFolder(out, "--out", options.overwrite, DemoOutputLayout(), inputs);
  StepCache cache(out, options.fresh);
  DemoResult result;
  const bool real = !options.faces.empty();
  int step = 0;
  const int steps = real ? 6 + (options.videos.empty() ? 0 : 1) : 6;
  auto announce = [&](const std::string& what) { spdlog::info("demo step {}/{}: {}", ++step, steps, what); };

  // The fingerprint as the model file stores it: FaceModel::Fingerprint() hashes the 42 MB again on
  // every call (about 50 ms), and the steps below name the model in each cache key.
  uint64_t model_fingerprint = 0;
  const FaceModel model = ReadFaceModel(options.model, &model_fingerprint);
  const LandmarkBasis basis(model);
  spdlog::info("demo: face model {} ({} vertices, {} identities, {} expressions) -> {}", options.model.string(),
               model.num_vertices(), model.num_identities(), model.num_expressions(), out.string());

  // 1. Gallery.
  announce("render the face model in several expressions and poses");
  const fs::path gallery = out / "gallery";
  const std::string gallery_params =
      fmt::format("gallery {} {} {:016x}", options.gallery_size, options.full_gallery, model_fingerprint);
  cache.Run("gallery", gallery_params, {gallery / "contact-sheet.png"},
            [&] { RenderGallery(model, basis, gallery, options.gallery_size, options.full_gallery); });
  result.written.push_back(gallery / "contact-sheet.png");
  ThrowIfInterrupted("the gallery");

  // 2. Training data.
  std::vector<fs::path> training_sets;
  std::vector<fs::path> test_videos;  // 300VW folders with annot/ (pseudo-videos or synthetic)
  fs::path synthetic_test_video;
  if (!real) {
    announce(fmt::format("synthesise training images ({} phong, {} ibl)", options.phong_images, options.ibl_images));
    for (const auto& [style, count] :
         {std::pair{SynthStyle::kPhong, options.phong_images}, std::pair{SynthStyle::kIbl, options.ibl_images}}) {
      if (count <= 0) continue;
      ImageSynthesisOptions synth;
      synth.style = style;
      synth.count = count;
      synth.size = options.image_size;
      synth.seed = options.seed + (style == SynthStyle::kIbl ? 1000 : 0);
      synth.out_dir = out / fmt::format("train-{}", SynthStyleName(style));
      synth.threads = options.threads;
      synth.supersampling = options.supersampling;
      const fs::path gds = synth.out_dir / "train.gds";
      cache.Run(
          fmt::format("synth {}", SynthStyleName(style)),
          fmt::format("{} {} {} {} {} {:016x}", SynthStyleName(style), count, synth.size, synth.seed,
                      synth.supersampling, model_fingerprint),
          {gds}, [&] { SynthesizeImages(model, synth); },
          [&] { return static_cast<int>(ReadTrainingSet(gds).samples.size()) == count; });
      training_sets.push_back(gds);
    }
  } else {
    announce(fmt::format("label the annotated faces in {}", options.faces.string()));
    const fs::path labels = out / "labels" / "faces.gds";
    cache.Run(
        "label faces",
        fmt::format("{} {} {:016x}", fs::absolute(options.faces).string(), options.max_real_images, model_fingerprint),
        {labels}, [&] {
          LabelOptions label;
          label.source = LabelSource::kPts;
          label.threads = options.threads;
          label.limit = options.max_real_images;
          const LabelReport report = LabelImages(model, basis, options.faces, label);
          std::istringstream lines(FormatLabelReport(report));
          for (std::string line; std::getline(lines, line);) spdlog::info("{}", line);
          GOMBF_CHECK(report.set.samples.size() >= 2, "demo: only {} faces in {} could be labelled",
                      report.set.samples.size(), options.faces.string());
          fs::create_directories(labels.parent_path());
          WriteTrainingSet(labels, report.set);
        });
    // Hold out a few faces (spread over the set) as pseudo-videos; train on the rest.
    const TrainingSet all = ReadTrainingSet(labels);
    const int n = static_cast<int>(all.samples.size());
    const int held = std::min(options.held_out_faces, n / 2);
    std::vector<bool> is_held(n, false);
    for (int i = 0; i < held; ++i) is_held[(2 * i + 1) * n / (2 * held)] = true;
    TrainingSet train = all;
    train.samples.clear();
    for (int i = 0; i < n; ++i)
      if (!is_held[i]) train.samples.push_back(all.samples[i]);
    const fs::path train_gds = out / "labels" / "train.gds";
    WriteTrainingSet(train_gds, train);
    training_sets.push_back(train_gds);
    for (int i = 0; i < n; ++i) {
      if (!is_held[i]) continue;
      const TrainingSample& face = all.samples[i];
      fs::path pts = face.image;
      pts.replace_extension(".pts");
      const fs::path video = out / "test-videos" / face.image.stem();
      WarpVideoOptions warp = WarpVideoOptions::CropScale();  // the videos the documented figures used
      warp.frames = options.video_frames;
      warp.width = options.video_width;
      warp.height = options.video_height;
      warp.seed = SeedForItem(options.seed, 77, i);
      cache.Run("pseudo-video " + face.image.stem().string(),
                fmt::format("{} {} {}x{} {}", face.image.string(), warp.frames, warp.width, warp.height, warp.seed),
                {video / "annot"}, [&] { WriteWarpVideo(face.image, pts, video, warp); });
      test_videos.push_back(video);
    }
  }
  ThrowIfInterrupted("the training data");

  // 3. Training.
  announce(fmt::format("train a GoMBF-Cascade: T = {}, 4 × {} ferns of depth {}, M = {}, {} starts per image",
                       options.cascade.stages, options.cascade.stage.ferns_per_modality, options.cascade.stage.depth,
                       options.cascade.num_features, options.cascade.starts_per_image()));
  TrainRequest train;
  train.name = "demo";
  train.training_sets = training_sets;
  train.options = DemoCascadeOptions(options);
  train.out = out / "tracker.gmbf";
  const TrainingRun run = TrainTrackerStep(model, train, cache);
  PlotConvergence(out / "convergence.png", ConvergenceSeries(run), "GoMBF-Cascade training convergence",
                  "landmark error (mean, / outer-eye distance)");
  result.written.push_back(train.out);

  // 4. Held-out test video.
  if (!real) {
    announce(fmt::format("synthesise a held-out test video ({} frames, {}x{}, identity seed {})", options.video_frames,
                         options.video_width, options.video_height, options.test_identity_seed));
    VideoSynthesisOptions video;
    video.style = SynthStyle::kPhong;
    video.width = options.video_width;
    video.height = options.video_height;
    video.frames = options.video_frames;
    video.seed = options.seed + 500;
    video.identity_seed = options.test_identity_seed;
    video.out_dir = out / "test-video";
    video.threads = options.threads;
    video.supersampling = options.supersampling;
    cache.Run("test video",
              fmt::format("{}x{} {} {} {} {} {:016x}", video.width, video.height, video.frames, video.seed,
                          video.identity_seed, video.supersampling, model_fingerprint),
              {video.out_dir / "ground_truth.csv", video.out_dir / "annot"}, [&] { SynthesizeVideo(model, video); });
    synthetic_test_video = video.out_dir;
    test_videos.push_back(video.out_dir);
  } else {
    announce(fmt::format("{} held-out pseudo-videos ready", test_videos.size()));
  }
  ThrowIfInterrupted("the test video");

  // 5. Tracking.
  announce("track the held-out video" + std::string(test_videos.size() > 1 ? "s" : ""));
  TrackingResources resources(model, basis);
  const TrainedTracker& trained = run.tracker;
  struct Tracked {
    fs::path video, dir;
    TrackVideoResult result;
    bool ran = false;
  };
  std::vector<Tracked> tracked;
  for (size_t i = 0; i < test_videos.size(); ++i) {
    // The first (or only) test video is tracked into OUT itself: OUT/tracking.csv, OUT/overlay.mp4.
    const fs::path dir = i == 0 ? out : out / "tracks" / test_videos[i].filename();
    TrackVideoRequest request;
    request.input = test_videos[i];
    request.out = dir;
    request.initializer = InitializerKind::kDetectorOrAnnotation;
    request.tracker.starts = options.tracker_starts;
    request.tracker.threads = options.threads;
    request.overlay_video = true;
    Tracked entry{test_videos[i], dir, {}, false};
    entry.ran = cache.Run("track " + test_videos[i].filename().string(),
                          fmt::format("{} {} {}", test_videos[i].string(), options.tracker_starts,
                                      fs::last_write_time(train.out).time_since_epoch().count()),
                          {dir / "tracking.csv", dir / "summary.json", dir / "overlay.mp4"},
                          [&] { entry.result = TrackVideoStep(resources, trained, request); });
    if (entry.ran)
      spdlog::info(
          "    {}: {} of {} frames tracked, {:.1f} ms per tracked frame (regression), {} detector / {} "
          "annotation initialisations",
          test_videos[i].filename().string(), entry.result.summary.tracked, entry.result.summary.frames,
          entry.result.summary.regression.ms_per_frame(), entry.result.detector_initializations,
          entry.result.annotation_initializations);
    tracked.push_back(entry);
  }
  result.tracking_csv = out / "tracking.csv";
  result.overlay = out / "overlay.mp4";

  // Real clips (no ground truth).
  struct ClipResult {
    fs::path clip;
    TrackingSummary summary;
  };
  std::vector<ClipResult> clips;
  if (!options.videos.empty()) {
    announce(fmt::format("track {} real clip(s)", options.videos.size()));
    for (const auto& clip : options.videos) {
      const fs::path dir = out / "clips" / clip.stem();
      TrackVideoRequest request;
      request.input = clip;
      request.out = dir;
      request.initializer = InitializerKind::kDetector;
      request.tracker.starts = options.tracker_starts;
      request.tracker.threads = options.threads;
      request.overlay_video = true;
      const TrackVideoResult clip_result = TrackVideoStep(resources, trained, request);
      spdlog::info("    {}: {} of {} frames tracked, {:.1f} ms per frame (regression) -> {}", clip.string(),
                   clip_result.summary.tracked, clip_result.summary.frames,
                   clip_result.summary.regression.ms_per_frame(), (dir / "overlay.mp4").string());
      clips.push_back({clip, clip_result.summary});
      ThrowIfInterrupted("tracking the clips");
    }
  }

  // 6. Errors and report.
  announce("score the tracking against the ground truth and write report.md");
  std::string report = "# gombf demo\n\n";
  report += fmt::format(
      "Face model `{}` ({} identities, {} expressions). Training data: {} ({} images). Tracker `{}`: "
      "GoMBF-Cascade, T = {}, 4 × {} ferns of depth {}, M = {} features, {} starts per image; trained in {:.0f} s. "
      "Tracking with L = {} starts; first frame from the face detector (Haar + dlib + fit), falling back to the "
      "annotated landmarks where the detector finds no face.\n\n",
      options.model.filename().string(), model.num_identities(), model.num_expressions(), Join(training_sets),
      run.training_images, train.out.filename().string(), options.cascade.stages,
      options.cascade.stage.ferns_per_modality, options.cascade.stage.depth, options.cascade.num_features,
      options.cascade.starts_per_image(), run.seconds, options.tracker_starts);
  report += "## Training convergence\n\n";
  {
    std::vector<std::vector<std::string>> rows;
    for (const StageLog& log : run.logs)
      rows.push_back({std::to_string(log.stage), FormatValue(log.training.landmark_error_mean),
                      FormatValue(log.training.rmse[1], 2), FormatValue(log.training.rmse[0], 3),
                      log.seconds_regressor > 0 ? FormatValue(log.seconds_regressor, 1) : "–"});
    report += MarkdownTable({"stage", "train error (mean)", "θ RMSE (°)", "δ RMSE", "regressor s"}, rows);
    report += "\n![convergence](convergence.png)\n\n";
  }

  std::vector<MethodErrors> ced;
  std::vector<PlotSeries> landmark_series, rotation_series, expression_series;
  report += "## Held-out tracking\n\n";
  std::vector<std::vector<std::string>> rows;
  for (const Tracked& entry : tracked) {
    const std::string name = entry.video.filename().string();
    const bool synthetic = fs::exists(entry.video / "ground_truth.csv");
    std::vector<double> landmark_errors;
    std::vector<double> rotation_errors, expression_errors;
    if (synthetic) {
      const GroundTruthComparison comparison = CompareWithGroundTruth(entry.dir, entry.video);
      WriteFrameErrorsCsv(entry.dir / "errors.csv", comparison.frames);
      PlotSeries lm{name, {}, {}}, rot{name, {}, {}}, expr{name, {}, {}};
      for (const FrameErrors& frame : comparison.frames) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        landmark_errors.push_back(frame.tracked ? frame.landmark_error : std::numeric_limits<double>::infinity());
        rotation_errors.push_back(frame.tracked ? frame.rotation_deg : nan);
        expression_errors.push_back(frame.tracked ? frame.expression_mae : nan);
        lm.x.push_back(frame.frame);
        lm.y.push_back(frame.tracked ? frame.landmark_error : nan);
        rot.x.push_back(frame.frame);
        rot.y.push_back(rotation_errors.back());
        expr.x.push_back(frame.frame);
        expr.y.push_back(expression_errors.back());
      }
      landmark_series.push_back(lm);
      rotation_series.push_back(rot);
      expression_series.push_back(expr);
      const ErrorSummary& s = comparison.summary;
      rows.push_back({name, std::to_string(s.frames), std::to_string(s.tracked), FormatValue(s.landmark_mean),
                      FormatValue(s.landmark_median), FormatValue(s.failure_share, 3),
                      FormatValue(s.rotation_mean_deg, 2), FormatValue(s.rotation_median_deg, 2),
                      FormatValue(s.translation_mean_cm, 2), FormatValue(s.expression_mae_mean, 4)});
      if (&entry == &tracked.front()) {
        result.landmark_error_mean = s.tracked ? s.landmark_mean : std::numeric_limits<double>::quiet_NaN();
        result.rotation_error_mean_deg = s.tracked ? s.rotation_mean_deg : std::numeric_limits<double>::quiet_NaN();
        result.expression_error_mean = s.tracked ? s.expression_mae_mean : std::numeric_limits<double>::quiet_NaN();
        result.frames = s.frames;
        result.tracked = s.tracked;
      }
    } else {
      landmark_errors = LandmarkErrorsAgainstAnnotation(entry.video, entry.dir);
      PlotSeries lm{name, {}, {}};
      for (size_t f = 0; f < landmark_errors.size(); ++f) {
        lm.x.push_back(static_cast<double>(f + 1));
        lm.y.push_back(std::isfinite(landmark_errors[f]) ? landmark_errors[f]
                                                         : std::numeric_limits<double>::quiet_NaN());
      }
      landmark_series.push_back(lm);
      const ErrorStatistics s = SummariseErrors(landmark_errors);
      const int n_tracked = static_cast<int>(s.frames - s.missing);
      rows.push_back({name, std::to_string(s.frames), std::to_string(n_tracked), FormatValue(s.mean),
                      FormatValue(s.median), FormatValue(s.failure_share, 3), "–", "–", "–", "–"});
      if (&entry == &tracked.front()) {
        result.landmark_error_mean = s.mean;
        result.rotation_error_mean_deg = std::numeric_limits<double>::quiet_NaN();
        result.expression_error_mean = std::numeric_limits<double>::quiet_NaN();
        result.frames = static_cast<int>(s.frames);
        result.tracked = n_tracked;
      }
    }
    ced.push_back({name, landmark_errors});
  }
  report += MarkdownTable({"video", "frames", "tracked", "landmark error mean", "median", "failure share",
                           "rotation error mean (°)", "median (°)", "translation error (cm)", "expression MAE"},
                          rows);
  report +=
      "\nLandmark error: mean distance over the 66 points / ground-truth outer-eye distance; failure: error > "
      "0.08 or frame not tracked. Rotation error: geodesic angle between tracked and true head rotation. "
      "Expression MAE: mean |δ − δ̂| over the model's blendshape weights (in [0, 1]).\n\n";
  if (PlotPerFrame(out / "landmark-error.png", "landmark error per frame", "error / outer-eye distance",
                   landmark_series))
    report += "![landmark error per frame](landmark-error.png)\n\n";
  else
    report += "No frame was tracked, so there are no per-frame plots.\n\n";
  if (PlotPerFrame(out / "rotation-error.png", "head rotation error per frame", "degrees", rotation_series) &&
      PlotPerFrame(out / "expression-error.png", "expression error per frame", "mean |δ − δ̂|", expression_series))
    report +=
        "![rotation error per frame](rotation-error.png)\n\n![expression error per frame](expression-error.png)\n\n";
  PlotCed(out / "ced.png", ced, "cumulative error distribution (held-out video)");
  report += "![CED](ced.png)\n\n";
  if (!clips.empty()) {
    report += "## Real clips (no ground truth)\n\n";
    std::vector<std::vector<std::string>> clip_rows;
    for (const ClipResult& clip : clips)
      clip_rows.push_back({clip.clip.filename().string(), std::to_string(clip.summary.frames),
                           std::to_string(clip.summary.tracked), std::to_string(clip.summary.losses),
                           FormatValue(clip.summary.regression.ms_per_frame(), 1),
                           "clips/" + clip.clip.stem().string() + "/overlay.mp4"});
    report += MarkdownTable({"clip", "frames", "tracked", "losses", "ms per frame (regression)", "overlay"}, clip_rows);
    report += "\n";
  }
  const double seconds = demo_clock.WallSeconds();
  report += fmt::format(
      "## Files\n\n- `overlay.mp4`: the held-out video with the tracked mesh and landmarks\n- `tracking.csv`: "
      "per-frame "
      "pose, expression and landmarks (columns in tracking/track_outputs.h)\n- `errors.csv`: per-frame errors\n- "
      "`tracker.gmbf`: the trained tracker, `tracker.gmbf.log.json`: its per-stage log\n- `gallery/`: renders of the "
      "model\n\nThis run took {:.0f} s (stages finished in earlier runs were kept).\n",
      seconds);
  result.report = out / "report.md";
  WriteTextFileAtomically(result.report, report);
  for (const auto& file :
       {result.report, result.tracking_csv, result.overlay, out / "landmark-error.png", out / "ced.png"})
    if (fs::exists(file)) result.written.push_back(file);
  if (fs::exists(out / "errors.csv")) result.written.push_back(out / "errors.csv");
  return result;
}

}  // namespace gombf
