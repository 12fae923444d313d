// `gombf track`: 3D facial tracking of a video file, an image folder or a live camera.
//
// Exit codes: 0 at least one frame tracked; 1 an error (bad option, unreadable or truncated input,
// camera that cannot be opened — outputs up to the last good frame are kept); 3 the input was read
// to the end but no frame had a usable face (tracking.csv lists every frame with success = 0);
// 130 interrupted (Ctrl-C: the current frame is finished and every file closed).
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "cli/camera_options.h"
#include "cli/tracker_options.h"
#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/stream_options.h"
#include "cli/list_options.h"
#include "cli/output_options.h"
#include "gombf/core/error.h"
#include "gombf/evaluation/plots.h"
#include "gombf/core/progress.h"
#include "gombf/fitting/initializer.h"
#include "gombf/io/frame_source.h"
#include "gombf/model/model_file.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/stopwatch.h"
#include "gombf/io/video_folder.h"
#include "gombf/tracking/neutral_calibration.h"
#include "gombf/tracking/track_evaluation.h"
#include "gombf/tracking/track_session.h"
#include "gombf/tracking/tracker.h"
#include "gombf/tracking/tracking_resources.h"
#include "gombf/tracking/undistorted_frames.h"

namespace gombf::cli {

namespace {

constexpr int kExitNoFaceTracked = 3;

struct TrackArgs {
  std::string input;
  int camera = -1;
  std::string camera_size = "640x480";
  std::string model, tracker, out;
  bool overlay = false, show = false, no_pts = false, quiet = false, init_from_annotations = false;
  bool overwrite = false;
  int obj_every = 0;
  std::string obj_frame = "camera";
  int64_t max_frames = -1;
  TrackerOptions tracker_options;
  FaceSearchOptions search_options;
  CameraArgs camera_args;
  StreamArgs streams;
  bool smooth = false;
  OutputSmoothingOptions smoothing;
  int neutral_frames = 0;
  std::string neutral_file, neutral_save;
  int opencv_threads = 0;
  std::string init_landmarks = DefaultShapePredictorPath().string();
};

// The dlib shape predictor the initializer's 68 landmarks come from (gombf track and track-vs-dlib).
void AddInitLandmarksOption(CLI::App* command, std::string& path) {
  command
      ->add_option("--init-landmarks", path,
                   "dlib shape predictor (.dat) that places the 68 landmarks the first frame's model fit and every "
                   "re-initialisation start from, e.g. one from gombf train-dlib")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
}

// For evaluation: initialize from the video folder's own annotations (annot/NNNNNN.pts of the frame)
// instead of the face detector, so an error measures the tracker alone. Frames without an annotation
// count as "no face found".
NumberedFrameInitializer MakeAnnotationInitializer(const LandmarkFitter& fitter,
                                                   const std::filesystem::path& annot_dir) {
  auto annotations = std::make_shared<std::map<int64_t, Landmarks2D>>(ReadFrameLandmarks(annot_dir));
  GOMBF_CHECK(!annotations->empty(), "track: --init-from-annotations: no NNNNNN.pts in {}", annot_dir.string());
  return [annotations, &fitter](const cv::Mat&, const cv::Mat&, const PinholeCamera& camera,
                                const Eigen::VectorXd* identity, int64_t frame) -> std::optional<Initialization> {
    const auto it = annotations->find(frame);
    if (it == annotations->end()) return std::nullopt;
    Initialization init;
    init.detected_px = it->second;
    init.fit = identity ? fitter.FitWithIdentity(it->second, camera, *identity) : fitter.Fit(it->second, camera);
    return init;
  };
}

// The paper's Figs. 4–5 for a comparison: ced.png (the CED of every method over all frames, AUC and
// failure share in the legend) and per_video.png (each method's median error per video).
void WriteComparisonPlots(const std::filesystem::path& out, const std::vector<VideoComparison>& results) {
  if (results.empty()) return;
  std::vector<MethodErrors> pooled(results.front().methods.size());
  std::vector<std::string> videos, methods;
  std::vector<std::vector<double>> medians(pooled.size());
  for (size_t m = 0; m < pooled.size(); ++m) {
    pooled[m].name = results.front().methods[m].name;
    methods.push_back(pooled[m].name);
  }
  for (const VideoComparison& video : results) {
    videos.push_back(video.name);
    for (size_t m = 0; m < pooled.size(); ++m) {
      const auto& errors = video.methods[m].errors_66;
      pooled[m].errors.insert(pooled[m].errors.end(), errors.begin(), errors.end());
      std::vector<double> sorted = errors;
      std::sort(sorted.begin(), sorted.end());
      // Capped so a video lost throughout stays on the chart.
      medians[m].push_back(sorted.empty() ? std::nan("") : std::min(sorted[sorted.size() / 2], 0.3));
    }
  }
  PlotCed(out / "ced.png", pooled, "Tracking vs dlib per frame: CED over all frames (66 points)");
  PlotPerVideo(out / "per_video.png", videos, methods, medians, "Median error per video (capped at 0.3)",
               "median error / outer-eye distance");
}

// Everything a FaceTracker needs, loaded once (model, tracker file, fitter, dlib's predictor and HOG
// detector; the independent parts in parallel: tracking/tracking_resources.h, `gombf bench startup`).
struct TrackerResources : TrackingResources {
  using TrackingResources::TrackingResources;
  std::unique_ptr<FaceTracker> MakeTracker(const TrackerOptions& options, const FaceSearchOptions& search_options,
                                           const std::filesystem::path& init_annotations = {}) const {
    if (init_annotations.empty()) return TrackingResources::MakeTracker(options, search_options);
    // The mirrored track would be started from annotations of the unflipped frames.
    GOMBF_CHECK(!options.mirror_track,
                "--mirror-track needs the face search's initialisation: --init-from-annotations gives the landmarks "
                "of the unflipped frames, not of the mirrored track's");
    auto tracker = std::make_unique<FaceTracker>(
        model, basis, trained, MakeAnnotationInitializer(*fitter, init_annotations), options, fitter.get());
    // The face search serves only the track's face checks (verify_every) here.
    auto search = std::make_shared<FaceInitializer>(*fitter, *landmark_detector, search_options);
    tracker->SetVerifier(
        [search](const cv::Mat& grey, const FaceSearchHint& hint) { return search->FaceNearHint(grey, hint); });
    tracker->SetLandmarkObserver(MakeLandmarkObserver(*landmark_detector));
    return tracker;
  }
};

int RunTrack(const TrackArgs& args) {
  GOMBF_CHECK(args.input.empty() != (args.camera < 0),
              "track: give either an INPUT (video file or image folder) or --camera N, not {}",
              args.input.empty() ? "neither" : "both");
  TrackSessionOptions session;
  session.outputs.dir = args.out;
  session.outputs.write_pts = !args.no_pts;
  session.outputs.obj_every = args.obj_every;
  session.outputs.obj_frame = ParseMeshFrame(args.obj_frame);
  session.overlay_video = args.overlay;
  session.show = args.show;
  session.max_frames = args.max_frames;
  session.tracker_file = args.tracker;
  session.quiet = args.quiet;
  if (args.smooth) session.smoothing = args.smoothing;
  session.neutral_frames = args.neutral_frames;
  session.neutral_save = args.neutral_save;
  // A bad rest-face file fails before anything slow is loaded; its names are checked against the model below.
  if (!args.neutral_file.empty()) session.neutral = ReadNeutralFaceFile(args.neutral_file);
  session.Validate();
  TrackerOptions tracker_options = args.tracker_options;
  tracker_options.camera = args.camera_args.Spec();
  tracker_options.Validate();
  args.search_options.Validate();
  if (args.show) CheckDisplayAvailable();  // before anything slow is loaded
  CheckStreamDestinations(args.streams);   // so is a stream host that does not resolve
  const auto inputs = InputPaths({{args.input, args.model, args.tracker, args.camera_args.calibration}});
  CheckOutputFolder(args.out, "--out", args.overwrite, TrackOutputLayout(), inputs);

  // The input first: a missing file or camera fails before seconds of model loading.
  std::unique_ptr<FrameSource> source;
  if (args.camera >= 0) {
    int width = 0, height = 0;
    char tail = 0;
    GOMBF_CHECK(
        std::sscanf(args.camera_size.c_str(), "%dx%d%c", &width, &height, &tail) == 2 && width > 0 && height > 0,
        "track: --camera-size must look like 640x480, not '{}'", args.camera_size);
    source = OpenCamera(args.camera, {.width = width, .height = height});
    session.prefetch_frames = 1;  // a live camera: never more than one frame behind
  } else {
    source = OpenFrameSource(args.input);
  }
  // A calibration for another aspect ratio fails here, before any output is written.
  if (const cv::Size size = source->FrameSize(); size.width > 0 && size.height > 0)
    tracker_options.camera.ForImage(size.width, size.height);
  if (args.camera_args.undistort) source = UndistortFrames(std::move(source), tracker_options.camera);
  const Stopwatch load_clock;
  const TrackerResources resources(args.model, args.tracker, {.shape_predictor = args.init_landmarks});
  std::filesystem::path init_annotations;
  if (args.init_from_annotations) {
    GOMBF_CHECK(!args.input.empty() && IsVideoFolder(args.input),
                "track: --init-from-annotations needs a video folder with annot/ as INPUT");
    init_annotations = LandmarkFolder(OpenVideoFolder(args.input));
  }
  const std::unique_ptr<FaceTracker> tracker =
      resources.MakeTracker(tracker_options, args.search_options, init_annotations);
  if (session.neutral) session.neutral->CheckNames(resources.model.expression_names, args.neutral_file);

  session.input_description = source->Description();
  session.outputs.model_fingerprint = resources.stored_model_fingerprint();
  spdlog::info("tracking {} ({}×{}, {} frames announced) with {} ({} stages, L = {}); loaded in {:.2f} s",
               source->Description(), source->FrameSize().width, source->FrameSize().height, source->FrameCount(),
               args.tracker, resources.trained.cascade.num_stages(), tracker_options.starts, load_clock.WallSeconds());

  const std::vector<std::unique_ptr<FrameSink>> streams = MakeStreams(args.streams, resources.model.expression_names);
  for (const auto& stream : streams) session.sinks.push_back(stream.get());
  PrepareOutputFolder(args.out, "--out", args.overwrite, TrackOutputLayout(), inputs);
  const TrackingSummary summary = RunTrackSession(*source, *tracker, resources.model, session);
  std::fputs(FormatSummary(summary).c_str(), stdout);
  // Its parts are inside the "mirror" line above; what they are made of, for --mirror-track users.
  if (const FaceTracker* mirrored = tracker->mirrored_track())
    std::fputs(("mirrored track (--mirror-track): " + FormatSummary(mirrored->summary())).c_str(), stdout);
  std::fflush(stdout);
  if (summary.tracked == 0 && !summary.interrupted) {
    std::fprintf(stderr,
                 "gombf: no face was tracked in any of the %lld frames of %s (tracking.csv marks them all "
                 "success = 0)\n",
                 static_cast<long long>(summary.frames), source->Description().c_str());
    return kExitNoFaceTracked;
  }
  return 0;
}

const CommandRegistration registration(60, [](CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand(
      "track",
      "Track a face in a video file, an image folder (name order) or a live camera; writes tracking.csv, "
      "landmarks/NNNNNN.pts, identity.json, summary.json (exit 3: no face in any frame)");
  cmd->add_option("input", args->input, "Video file, image folder, or 300VW video folder");
  cmd->add_option("--camera", args->camera, "Live camera index instead of INPUT")->check(IntegerIn(0, 99));
  cmd->add_option("--camera-size", args->camera_size, "Camera frame size WxH")
      ->capture_default_str()
      ->check(SizeIn(32, 8192));
  cmd->add_option("--model", args->model, "Face model (.gfm)")->required();
  cmd->add_option("--tracker", args->tracker, "Trained tracker (.gmbf)")->required();
  cmd->add_option("--out", args->out, "Output folder (empty or new, or see --overwrite)")->required();
  AddOverwriteFlag(cmd, args->overwrite);
  cmd->add_flag("--overlay", args->overlay, "Write overlay.mp4: the video with the tracked mesh and landmarks");
  cmd->add_option("--obj-every", args->obj_every, "Write meshes/NNNNNN.obj every N tracked frames (0: never)")
      ->capture_default_str()
      ->check(IntegerIn(0, 1000000000));
  cmd->add_option("--obj-frame", args->obj_frame, "OBJ vertices in the 'camera' frame (posed) or the 'model' frame")
      ->check(CLI::IsMember({"camera", "model"}))
      ->capture_default_str();
  cmd->add_flag("--show", args->show, "Show the overlay and the fps in a window (needs a display; q/Esc stops)");
  AddTrackerOptions(cmd, args->tracker_options);
  AddFaceSearchOptions(cmd, args->search_options);
  cmd->add_option("--max-frames", args->max_frames, "Stop after N frames (-1: all)")
      ->check(IntegerInOr(-1, 1, 1000000000000LL));
  AddCameraOptions(cmd, args->camera_args, true);
  AddStreamOptions(cmd, args->streams);
  AddSmoothingOptions(cmd, args->smooth, args->smoothing);
  CLI::Option* neutral_frames =
      cmd->add_option(
             "--neutral-frames", args->neutral_frames,
             "Record the rest face over the first N frames with a face (look relaxed at the camera) and report "
             "blendshapes relative to it, rescaled to still reach 1 (0: no calibration)")
          ->capture_default_str()
          ->check(IntegerIn(0, 1000000));
  cmd->add_option("--neutral-save", args->neutral_save,
                  "Write the rest face recorded by --neutral-frames to FILE (JSON)")
      ->needs(neutral_frames);
  cmd->add_option("--neutral", args->neutral_file,
                  "Report blendshapes relative to the rest face in FILE (from --neutral-save)")
      ->excludes(neutral_frames);
  cmd->add_option("--opencv-threads", args->opencv_threads,
                  "OpenCV's threads (the face search's Haar passes, resizes and warps); 1 keeps the tracking loop "
                  "on one core beside the frame reader; 0: OpenCV's default, every core")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxThreads));
  AddInitLandmarksOption(cmd, args->init_landmarks);
  cmd->add_flag("--no-pts", args->no_pts, "Do not write landmarks/NNNNNN.pts");
  cmd->add_flag("--quiet", args->quiet, "No progress bar");
  cmd->add_flag("--init-from-annotations", args->init_from_annotations,
                "Evaluation: (re-)initialise from INPUT's annot/NNNNNN.pts instead of the face detector");
  cmd->callback([args] {
    const ScopedOpenCvThreads opencv_threads(args->opencv_threads);
    const int code = RunTrack(*args);
    if (code != 0) std::exit(code);  // every file is closed by now
  });
});

const CommandRegistration evaluation_registration(61, [](CLI::App& app) {
  struct Args {
    std::string track, truth, csv;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("track-eval",
                         "Errors of a `gombf track` run against a synthetic ground-truth video (`gombf synth video`): "
                         "landmarks, rotation (degrees), translation (cm), expression weights");
  cmd->add_option("--track", args->track, "Output folder of gombf track (holds tracking.csv)")->required();
  cmd->add_option("--truth", args->truth, "The synthetic video folder (annot/, ground_truth.csv)")->required();
  cmd->add_option("--csv", args->csv, "Write the per-frame errors here");
  cmd->callback([args] {
    if (!args->csv.empty())
      CheckOutputFile(args->csv, "--csv",
                      {args->track, args->truth, std::filesystem::path(args->track) / "tracking.csv",
                       std::filesystem::path(args->truth) / "ground_truth.csv"});
    const GroundTruthComparison comparison = CompareWithGroundTruth(args->track, args->truth);
    std::fputs(FormatErrorSummary(comparison.summary).c_str(), stdout);
    if (!args->csv.empty()) WriteFrameErrorsCsv(args->csv, comparison.frames);
  });

  struct CompareArgs {
    std::vector<std::string> videos, trackers, dlib_predictors;
    std::string model, out;
    std::string init_landmarks = DefaultShapePredictorPath().string();
    bool init_from_annotations = false, no_dlib = false, overwrite = false;
    bool smooth = false;
    OutputSmoothingOptions smoothing;
    std::vector<std::string> smoothing_variants;
    DlibComparisonOptions comparison;
    TrackerOptions tracker_options;
    FaceSearchOptions search_options;
  };
  auto compare = std::make_shared<CompareArgs>();
  CLI::App* vs = app.add_subcommand(
      "track-vs-dlib",
      "One or more trackers and dlib's detector (Haar box, else the previous landmarks' box) on the same frames of "
      "annotated videos (300VW layout, e.g. gombf synth warp-video): per video and pooled median, mean, failure "
      "share and AUC@0.08 (66 and 68 points), and the quality of each tracker's lost flag");
  vs->add_option("videos", compare->videos, "Video folders (imgs/ or vid.avi + annot/), or folders of them")
      ->required();
  vs->add_option("--model", compare->model, "Face model (.gfm)")->required();
  vs->add_option("--tracker", compare->trackers, "Trained tracker(s) (.gmbf): A.gmbf,B.gmbf or the option repeated")
      ->required();
  vs->add_option(
        "--out", compare->out,
        "Writes comparison.md, comparison.json, pooled.csv, errors.csv, ced.png and per_video.png here (empty or "
        "new, or see --overwrite)")
      ->required();
  AddOverwriteFlag(vs, compare->overwrite);
  vs->add_option("--max-frames", compare->comparison.max_frames, "Frames per video (-1: all)")
      ->check(IntegerInOr(-1, 1, 1000000000));
  AddTrackerOptions(vs, compare->tracker_options);
  AddFaceSearchOptions(vs, compare->search_options);
  AddInitLandmarksOption(vs, compare->init_landmarks);
  vs->add_flag("--init-from-annotations", compare->init_from_annotations,
               "(Re-)initialise the trackers from each video's annot/NNNNNN.pts instead of the face detector, so the "
               "errors measure the tracker alone (dlib keeps its Haar box)");
  vs->add_option("--off-threshold", compare->comparison.off_threshold,
                 "Error (eye distances) above which a frame is truly off, for the lost flag's precision and recall")
      ->capture_default_str()
      ->check(PositiveUpTo(10));
  vs->add_option("--off-face-threshold", compare->comparison.off_face_threshold,
                 "Error above which a frame reported tracked counts as off the face")
      ->capture_default_str()
      ->check(PositiveUpTo(10));
  AddSmoothingOptions(vs, compare->smooth, compare->smoothing)
      ->description(
          "Also score each tracker's results smoothed (column <tracker>+smoothed: the One Euro filter of "
          "gombf track --smooth on the same run's results; the tracker never sees it)");
  vs->add_option(
        "--smooth-variant", compare->smoothing_variants,
        "Also score each tracker smoothed with these parameters (repeatable; column <tracker>+SPEC): "
        "GROUP=MIN_CUTOFF,BETA[,D_CUTOFF[,PREDICT]][;GROUP=...], groups "
        "expression|rotation|translation|landmarks|face_motion, PREDICT 0|1, the others as the --smooth-* flags")
      ->check(SmoothingVariantSpec());
  vs->add_option("--opencv-threads", compare->comparison.opencv_threads,
                 "OpenCV's threads (the face searches' and dlib's Haar passes, resizes): 1 puts every column on one "
                 "core, as the ms/frame ratios claim; 0: OpenCV's default, every core")
      ->capture_default_str()
      ->check(IntegerIn(0, kMaxThreads));
  vs->add_flag("--no-dlib", compare->no_dlib, "No column for the shipped dlib model (--dlib-predictor columns stay)");
  vs->add_option(
      "--dlib-predictor", compare->dlib_predictors,
      "More dlib shape predictors (.dat, e.g. from gombf train-dlib), each its own per-frame column named by "
      "its file stem, on the same frames with the same Haar-box procedure: A.dat,B.dat or repeated (the "
      "trackers' initialiser keeps the shipped model)");
  vs->callback([compare] {
    compare->tracker_options.Validate();
    compare->search_options.Validate();
    compare->comparison.run_dlib = !compare->no_dlib;
    compare->comparison.detector = compare->search_options.detector;  // dlib's Haar boxes as the trackers find faces
    if (compare->smooth) compare->comparison.smoothing.push_back({"smoothed", compare->smoothing});
    for (const std::string& spec : compare->smoothing_variants) {
      std::string name = spec;
      std::replace(name.begin(), name.end(), ',', ':');
      compare->comparison.smoothing.push_back({name, ParseSmoothingVariant(spec, compare->smoothing)});
    }
    compare->comparison.Validate();
    const OutputFolderLayout layout{
        {"comparison.md", "comparison.json", "pooled.csv", "errors.csv", "ced.png", "per_video.png", "*.partial.*"}};
    const auto inputs = InputPaths({compare->videos, {compare->model}, compare->trackers, compare->dlib_predictors});
    CheckOutputFolder(compare->out, "--out", compare->overwrite, layout, inputs);
    std::vector<std::string> tracker_paths;
    for (const auto& item : compare->trackers)
      for (const auto& path : SplitCommaList(item)) tracker_paths.push_back(path);
    GOMBF_CHECK(!tracker_paths.empty(), "track-vs-dlib: give --tracker FILE.gmbf");
    // The extra dlib predictors load first: a missing or wrong file fails before the trackers load.
    std::vector<std::string> predictor_paths;
    for (const auto& item : compare->dlib_predictors)
      for (const auto& path : SplitCommaList(item)) predictor_paths.push_back(path);
    std::vector<std::unique_ptr<LandmarkDetector>> predictors;
    std::vector<DlibPredictorUnderTest> extra_dlib;
    for (const auto& path : predictor_paths) {
      GOMBF_CHECK(std::filesystem::is_regular_file(path), "track-vs-dlib: --dlib-predictor {}: file not found", path);
      predictors.push_back(std::make_unique<LandmarkDetector>(path, LandmarkDetector::Implementation::kDlibObject));
      extra_dlib.push_back({std::filesystem::path(path).stem().string(), predictors.back().get()});
    }
    std::vector<std::filesystem::path> folders;
    for (const auto& root : compare->videos)
      for (const VideoFolder& folder : ListVideoFolders(root)) folders.push_back(folder.root);
    GOMBF_CHECK(!folders.empty(), "track-vs-dlib: no video folders in {}", fmt::join(compare->videos, ", "));
    // One set of resources per tracker file; names are the file stems (made unique).
    std::vector<std::unique_ptr<TrackerResources>> resources;
    std::vector<TrackerUnderTest> trackers;
    for (const auto& path : tracker_paths) {
      resources.push_back(std::make_unique<TrackerResources>(
          compare->model, path, TrackingLoadOptions{.shape_predictor = compare->init_landmarks}));
      std::string name = std::filesystem::path(path).stem().string();
      for (const auto& other : trackers)
        if (other.name == name) name += fmt::format("-{}", trackers.size() + 1);
      const TrackerResources& r = *resources.back();
      const TrackerOptions options = compare->tracker_options;
      const FaceSearchOptions search_options = compare->search_options;
      const bool from_annotations = compare->init_from_annotations;
      trackers.push_back({name, [&r, options, search_options, from_annotations](const std::filesystem::path& root) {
                            return r.MakeTracker(
                                options, search_options,
                                from_annotations ? LandmarkFolder(OpenVideoFolder(root)) : std::filesystem::path());
                          }});
    }
    // Column names are unique over trackers, "dlib" and the predictors.
    for (size_t i = 0; i < extra_dlib.size(); ++i) {
      auto taken = [&](const std::string& name) {
        if (name == "dlib" && compare->comparison.run_dlib) return true;
        for (const auto& t : trackers)
          if (t.name == name) return true;
        for (size_t j = 0; j < i; ++j)
          if (extra_dlib[j].name == name) return true;
        return false;
      };
      const std::string stem = extra_dlib[i].name;
      for (int k = 2; taken(extra_dlib[i].name); ++k) extra_dlib[i].name = fmt::format("{}-{}", stem, k);
    }
    // The "dlib" column runs dlib's own predictor object (the baseline), not the trackers' in-place
    // run of the same predictor (same landmarks, 1.5x faster).
    std::optional<LandmarkDetector> dlib_reference;
    if (compare->comparison.run_dlib)
      dlib_reference.emplace(compare->init_landmarks, LandmarkDetector::Implementation::kDlibObject);
    const auto results =
        CompareWithDlib(folders, trackers, dlib_reference ? *dlib_reference : *resources.front()->landmark_detector,
                        compare->comparison, extra_dlib);
    const std::string table = FormatDlibComparison(results, compare->comparison);
    const std::filesystem::path out = compare->out;
    PrepareOutputFolder(out, "--out", compare->overwrite, layout, inputs);
    int frames = 0;
    for (const auto& v : results) frames += v.frames;
    // Which predictor each dlib column uses, and which one the trackers' initializer uses.
    std::vector<std::string> dlib_columns;
    if (compare->comparison.run_dlib)
      dlib_columns.push_back(
          fmt::format("\"dlib\" = the shipped model {} (trained by dlib's author on iBUG 300-W, "
                      "whose training part holds all of AFW and HELEN-train)",
                      DefaultShapePredictorPath().string()));
    for (size_t i = 0; i < extra_dlib.size(); ++i)
      dlib_columns.push_back(fmt::format("\"{}\" = {}", extra_dlib[i].name, predictor_paths[i]));
    const std::string setup = fmt::format(
        "trackers {}; {} videos, {} frames; L = {}, confidence threshold {}; trackers initialised from {}; dlib per "
        "frame from the Haar box (else its previous landmarks' box){}{}. Error = mean point-to-point distance / "
        "outer-eye distance (66 points without the inner mouth corners 61 and 65, and all 68); median over all frames "
        "(no result = ∞); failure = error > {} or no result; AUC of the CED up to {}, normalised to [0, 1].",
        fmt::join(tracker_paths, ", "), results.size(), frames, compare->tracker_options.starts,
        compare->tracker_options.confidence_threshold,
        compare->init_from_annotations ? "the annotations (annot/NNNNNN.pts)"
                                       : fmt::format("the face detector (Haar + dlib with the shipped model {} + fit)",
                                                     DefaultShapePredictorPath().string()),
        dlib_columns.empty() ? "" : ": ", fmt::join(dlib_columns, "; "), compare->comparison.failure_threshold,
        compare->comparison.failure_threshold);
    WriteTextFileAtomically(out / "comparison.md",
                            fmt::format("# gombf trackers vs dlib per frame\n\n{}\n\n{}", setup, table));
    nlohmann::json json = DlibComparisonJson(results, compare->comparison);
    json["trackers"] = tracker_paths;
    json["dlib_predictors"] = nlohmann::json::array();
    if (compare->comparison.run_dlib)
      json["dlib_predictors"].push_back({{"name", "dlib"}, {"file", DefaultShapePredictorPath().string()}});
    for (size_t i = 0; i < extra_dlib.size(); ++i)
      json["dlib_predictors"].push_back({{"name", extra_dlib[i].name}, {"file", predictor_paths[i]}});
    json["init_from_annotations"] = compare->init_from_annotations;
    json["starts"] = compare->tracker_options.starts;
    json["confidence_threshold"] = compare->tracker_options.confidence_threshold;
    WriteTextFileAtomically(out / "comparison.json", json.dump(2) + "\n");
    WriteTextFileAtomically(out / "pooled.csv", PooledComparisonCsv(results, compare->comparison));
    WriteDlibComparisonCsv(out / "errors.csv", results);
    WriteComparisonPlots(out, results);
    std::fputs(table.c_str(), stdout);
  });
});

}  // namespace

}  // namespace gombf::cli
