#include "gombf/evaluation/experiments.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/evaluation/metrics.h"
#include "gombf/evaluation/pipeline_steps.h"
#include "gombf/evaluation/plots.h"
#include "gombf/fitting/labeling.h"
#include "gombf/io/plot.h"
#include "gombf/io/training_set.h"
#include "gombf/io/video_folder.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "gombf/synthesis/image_synthesis.h"
#include "gombf/synthesis/video_synthesis.h"
#include "gombf/synthesis/warp_video.h"

namespace gombf {

namespace fs = std::filesystem;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Sizes {
  std::string name;
  int train_images = 0, validation_images = 0;
  int stages = 0, ferns_per_modality = 0, depth = 0, features = 0;
  int expression_starts = 0, rotation_starts = 0, translation_starts = 0;
  int pseudo_videos = 0, pseudo_frames = 0;
  int synth_videos = 0, synth_frames = 0, video_width = 640, video_height = 480;
  int syn_images = 0, syn_size = 300, supersampling = 2;
  int tracker_starts = 20;
  bool label_all = false;  // label the whole face folders (else only what the size uses)
};

Sizes SizesFor(ExperimentSize size, const ExperimentOptions& overrides) {
  Sizes s;
  switch (size) {
    case ExperimentSize::kTiny:
      s = {.name = "tiny", .train_images = 16, .validation_images = 8, .stages = 1, .ferns_per_modality = 3,
           .depth = 3, .features = 30, .expression_starts = 2, .rotation_starts = 1, .translation_starts = 1,
           .pseudo_videos = 1, .pseudo_frames = 5, .synth_videos = 1, .synth_frames = 5, .video_width = 320,
           .video_height = 240, .syn_images = 12, .syn_size = 200, .supersampling = 1, .tracker_starts = 2};
      break;
    case ExperimentSize::kQuick:
      s = {.name = "quick", .train_images = 80, .validation_images = 40, .stages = 3, .ferns_per_modality = 10,
           .depth = 4, .features = 150, .expression_starts = 8, .rotation_starts = 3, .translation_starts = 3,
           .pseudo_videos = 3, .pseudo_frames = 30, .synth_videos = 1, .synth_frames = 30, .syn_images = 80,
           .tracker_starts = 5};
      break;
    case ExperimentSize::kDefault:
      // The paper's T, F and L; fewer images, starts, ferns and features than the paper's (6,461 images,
      // 46 starts, K = 4 × 80, M = 600) so that each experiment fits well under an hour on 2 busy cores.
      s = {.name = "default", .train_images = 200, .validation_images = 100, .stages = 10, .ferns_per_modality = 40,
           .depth = 5, .features = 200, .expression_starts = 10, .rotation_starts = 4, .translation_starts = 4,
           .pseudo_videos = 8, .pseudo_frames = 60, .synth_videos = 2, .synth_frames = 100, .syn_images = 200,
           .tracker_starts = 20, .label_all = true};
      break;
  }
  if (overrides.train_images > 0) s.train_images = overrides.train_images;
  if (overrides.stages > 0) s.stages = overrides.stages;
  if (overrides.ferns_per_modality > 0) s.ferns_per_modality = overrides.ferns_per_modality;
  if (overrides.features > 0) s.features = overrides.features;
  return s;
}

// What every experiment shares: the model, the sizes, the shared data and the test videos.
struct Context {
  ExperimentOptions options;
  Sizes sizes;
  FaceModel model;
  LandmarkBasis basis;
  StageCache shared;  // the cache folder
  StageCache local;   // OUT
  fs::path real_labels, validation_labels;
  std::vector<fs::path> test_videos;  // afw pseudo-videos, then synthetic ones
  std::unique_ptr<TrackingResources> resources;

  Context(const ExperimentOptions& o, const fs::path& cache_dir)
      : options(o),
        sizes(SizesFor(o.size, o)),
        model(ReadFaceModel(o.model)),
        basis(model),
        shared(cache_dir, o.fresh),
        local(o.out, o.fresh) {}
};

fs::path LabelFaces(Context& ctx, const std::string& folder, int limit) {
  const fs::path faces = ctx.options.faces_root / folder;
  const fs::path gds = ctx.shared.root() / "labels" / fmt::format("{}-{}.gds", folder, limit > 0 ? std::to_string(limit) : "all");
  ctx.shared.Run(fmt::format("label {} {}", folder, limit),
                 fmt::format("{} {} {:016x}", fs::absolute(faces).string(), limit, ctx.model.Fingerprint()), {gds}, [&] {
                   GOMBF_CHECK(fs::is_directory(faces),
                               "experiment: {} is missing (give --faces-root, or the labels with --real-labels / "
                               "--validation-labels)",
                               faces.string());
                   LabelOptions label;
                   label.source = LabelSource::kPts;
                   label.threads = ctx.options.threads;
                   label.limit = limit;
                   const LabelReport report = LabelImages(ctx.model, ctx.basis, faces, label);
                   fmt::print("    labelled {} of {} faces in {}\n", report.set.samples.size(),
                              report.images_considered, faces.string());
                   fs::create_directories(gds.parent_path());
                   WriteTrainingSet(gds, report.set);
                 });
  return gds;
}

void PrepareSharedData(Context& ctx) {
  const Sizes& s = ctx.sizes;
  fmt::print("experiment {}: shared data in {}\n", ctx.options.name, ctx.shared.root().string());
  ctx.real_labels = !ctx.options.real_labels.empty() ? ctx.options.real_labels
                                                     : LabelFaces(ctx, "helen-train", s.label_all ? 0 : s.train_images);
  ctx.validation_labels = !ctx.options.validation_labels.empty()
                              ? ctx.options.validation_labels
                              : LabelFaces(ctx, "afw", s.label_all ? 0 : s.validation_images);
  // afw pseudo-videos (exact landmarks by construction).
  const fs::path afw = ctx.options.faces_root / "afw";
  const fs::path pseudo_root = ctx.shared.root() / "test" / fmt::format("afw-pseudo-{}x{}", s.pseudo_videos, s.pseudo_frames);
  WarpVideoOptions warp = WarpVideoOptions::CropScale();  // the videos the documented figures used
  warp.frames = s.pseudo_frames;
  warp.width = s.video_width;
  warp.height = s.video_height;
  warp.seed = 7;
  ctx.shared.Run(fmt::format("afw pseudo-videos {}x{}", s.pseudo_videos, s.pseudo_frames),
                 fmt::format("{} {} {} {}x{} {}", fs::absolute(afw).string(), s.pseudo_videos, warp.frames, warp.width,
                             warp.height, warp.seed),
                 {pseudo_root}, [&] {
                   GOMBF_CHECK(fs::is_directory(afw), "experiment: {} is missing (give --faces-root)", afw.string());
                   WriteWarpVideos(afw, pseudo_root, s.pseudo_videos, warp);
                 });
  for (const VideoFolder& video : ListVideoFolders(pseudo_root)) ctx.test_videos.push_back(video.root);
  // Synthetic ground-truth videos of held-out identities.
  for (int k = 0; k < s.synth_videos; ++k) {
    VideoSynthesisOptions video;
    video.style = k % 2 == 0 ? SynthStyle::kPhong : SynthStyle::kIbl;
    video.width = s.video_width;
    video.height = s.video_height;
    video.frames = s.synth_frames;
    video.seed = 300 + k;
    video.identity_seed = 9001 + k;
    video.threads = ctx.options.threads;
    video.supersampling = s.supersampling;
    video.write_preview = false;
    video.out_dir = ctx.shared.root() / "test" / fmt::format("synth-{}f", s.synth_frames) /
                    fmt::format("synth-{}-{}", SynthStyleName(video.style), k + 1);
    ctx.shared.Run("synthetic video " + video.out_dir.filename().string() + fmt::format(" {}f", s.synth_frames),
                   fmt::format("{} {}x{} {} {} {} {:016x}", SynthStyleName(video.style), video.width, video.height,
                               video.frames, video.seed, video.identity_seed, ctx.model.Fingerprint()),
                   {video.out_dir / "ground_truth.csv", video.out_dir / "annot"},
                   [&] { SynthesizeVideo(ctx.model, video); });
    ctx.test_videos.push_back(video.out_dir);
  }
  GOMBF_CHECK(!ctx.test_videos.empty(), "experiment: no test videos");
  ctx.resources = std::make_unique<TrackingResources>(ctx.model, ctx.basis);
}

fs::path SyntheticSet(Context& ctx, SynthStyle style) {
  const Sizes& s = ctx.sizes;
  ImageSynthesisOptions synth;
  synth.style = style;
  synth.count = s.syn_images;
  synth.size = s.syn_size;
  synth.seed = 11 + static_cast<int>(style);
  synth.threads = ctx.options.threads;
  synth.supersampling = s.supersampling;
  if (style == SynthStyle::kTransfer) synth.source = ctx.real_labels;
  synth.out_dir = ctx.shared.root() / "sets" / fmt::format("syn-{}-{}", SynthStyleName(style), s.syn_images);
  const fs::path gds = synth.out_dir / "train.gds";
  ctx.shared.Run(fmt::format("synth {} {}", SynthStyleName(style), s.syn_images),
                 fmt::format("{} {} {} {} {} {} {:016x}", SynthStyleName(style), synth.count, synth.size, synth.seed,
                             synth.supersampling, synth.source.string(), ctx.model.Fingerprint()),
                 {gds}, [&] { SynthesizeImages(ctx.model, synth); });
  return gds;
}

CascadeOptions BaseCascade(const Context& ctx, RegressorKind kind) {
  const Sizes& s = ctx.sizes;
  CascadeOptions cascade;
  cascade.stage.kind = kind;
  cascade.stage.ferns_per_modality = s.ferns_per_modality;
  cascade.stage.ferns = 4 * s.ferns_per_modality;  // the same number of ferns in total
  cascade.stage.depth = s.depth;
  cascade.stage.threads = ctx.options.threads;
  cascade.stages = s.stages;
  cascade.num_features = s.features;
  cascade.random_expression_starts = s.expression_starts;
  cascade.random_rotation_starts = s.rotation_starts;
  cascade.random_translation_starts = s.translation_starts;
  cascade.seed = 1;
  cascade.threads = ctx.options.threads;
  return cascade;
}

TrainingRun Train(Context& ctx, const std::string& name, const std::vector<fs::path>& sets, const CascadeOptions& options,
                  int max_images) {
  TrainRequest request;
  request.name = name;
  request.training_sets = sets;
  request.validation_set = ctx.validation_labels;
  request.max_images = max_images;
  request.max_validation_images = ctx.sizes.validation_images;
  request.options = options;
  request.options.Validate();
  request.out = ctx.options.out / "models" / (name + ".gmbf");
  return TrainTrackerStep(ctx.model, request, ctx.local);
}

// Tracking results of one model on the test videos.
struct VideoScore {
  std::string video;
  std::vector<double> errors;  // 66-point, +inf untracked
  ErrorStatistics stats;
  double rotation_mean_deg = kNan, expression_mae = kNan;  // synthetic videos only
};
struct ModelScore {
  std::string name;
  std::vector<VideoScore> videos;
  std::vector<double> all_errors;
  ErrorStatistics stats;
  double rotation_mean_deg = kNan, expression_mae = kNan;
  double ms_per_frame = kNan;  // the per-frame regression (L cascades, mean, confidence)
  double validation_error = kNan;  // the training log's last validation error, when known
  double training_seconds = kNan;
};

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Tracks every test video with `tracker` (identified by `id` for the stamps) and scores it.
ModelScore Evaluate(Context& ctx, const std::string& name, const Tracker& tracker, const std::string& id,
                    int tracker_starts) {
  ModelScore score;
  score.name = name;
  double ms_sum = 0;
  int ms_videos = 0;
  double rotation_sum = 0, expression_sum = 0;
  int synthetic_frames = 0;
  for (const fs::path& video : ctx.test_videos) {
    const std::string video_name = video.filename().string();
    std::string folder = name;  // a file-safe form of the display name
    for (char& c : folder)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '-';
    const fs::path dir = ctx.options.out / "tracks" / folder / video_name;
    ctx.local.Run("track " + name + " " + video_name, fmt::format("{} {} {}", id, tracker_starts, video.string()),
                  {dir / "tracking.csv", dir / "ms_per_frame.txt"}, [&] {
                    TrackVideoRequest request;
                    request.input = video;
                    request.out = dir;
                    request.initializer = InitializerKind::kAnnotation;
                    request.tracker.starts = tracker_starts;
                    request.tracker.threads = ctx.options.threads;
                    const TrackVideoResult result = TrackVideoStep(*ctx.resources, tracker, request);
                    WriteTextFileAtomically(dir / "ms_per_frame.txt",
                                            fmt::format("{}\n", result.summary.regression.ms_per_frame()));
                  });
    VideoScore v;
    v.video = video_name;
    if (fs::exists(video / "ground_truth.csv")) {
      const GroundTruthComparison comparison = CompareWithGroundTruth(dir, video);
      for (const FrameErrors& frame : comparison.frames) {
        v.errors.push_back(frame.tracked ? frame.landmark_error : kInf);
        if (frame.tracked) {
          rotation_sum += frame.rotation_deg;
          expression_sum += frame.expression_mae;
          ++synthetic_frames;
        }
      }
      v.rotation_mean_deg = comparison.summary.tracked ? comparison.summary.rotation_mean_deg : kNan;
      v.expression_mae = comparison.summary.tracked ? comparison.summary.expression_mae_mean : kNan;
    } else {
      v.errors = LandmarkErrorsAgainstAnnotation(video, dir);
    }
    v.stats = SummariseErrors(v.errors);
    score.all_errors.insert(score.all_errors.end(), v.errors.begin(), v.errors.end());
    const double ms = std::stod(ReadText(dir / "ms_per_frame.txt"));
    if (ms > 0) ms_sum += ms, ++ms_videos;
    score.videos.push_back(std::move(v));
  }
  score.stats = SummariseErrors(score.all_errors);
  score.ms_per_frame = ms_videos ? ms_sum / ms_videos : kNan;
  if (synthetic_frames) {
    score.rotation_mean_deg = rotation_sum / synthetic_frames;
    score.expression_mae = expression_sum / synthetic_frames;
  }
  return score;
}

std::string TrackerId(const fs::path& file) {
  return fmt::format("{} {} {}", file.string(), fs::file_size(file), fs::last_write_time(file).time_since_epoch().count());
}

ModelScore EvaluateRun(Context& ctx, const TrainingRun& run, const std::string& name, int tracker_starts) {
  ModelScore score =
      Evaluate(ctx, name, run.tracker, TrackerId(ctx.options.out / "models" / (run.name + ".gmbf")), tracker_starts);
  if (!run.logs.empty() && run.logs.back().validation) score.validation_error = run.logs.back().validation->landmark_error_mean;
  score.training_seconds = run.seconds;
  return score;
}

std::string ScoresTable(const std::vector<ModelScore>& scores, bool with_validation) {
  std::vector<std::string> header = {"model", "frames", "tracked", "mean error", "median", "AUC@0.08", "failure share",
                                     "rotation err (°, synth)", "expression MAE (synth)", "ms / frame"};
  if (with_validation) header.insert(header.begin() + 1, "validation error (afw stills)");
  std::vector<std::vector<std::string>> rows;
  for (const ModelScore& s : scores) {
    std::vector<std::string> row = {s.name,
                                    std::to_string(s.stats.frames),
                                    FormatValue(1.0 - static_cast<double>(s.stats.missing) / std::max<size_t>(1, s.stats.frames), 3),
                                    FormatValue(s.stats.mean),
                                    FormatValue(s.stats.median),
                                    FormatValue(s.stats.auc, 3),
                                    FormatValue(s.stats.failure_share, 3),
                                    FormatValue(s.rotation_mean_deg, 2),
                                    FormatValue(s.expression_mae, 4),
                                    FormatValue(s.ms_per_frame, 2)};
    if (with_validation) row.insert(row.begin() + 1, FormatValue(s.validation_error));
    rows.push_back(row);
  }
  return MarkdownTable(header, rows);
}

std::string PerVideoTable(const std::vector<ModelScore>& scores) {
  std::vector<std::string> header = {"video"};
  for (const ModelScore& s : scores) header.push_back(s.name);
  std::vector<std::vector<std::string>> rows;
  for (size_t v = 0; v < scores.front().videos.size(); ++v) {
    std::vector<std::string> row = {scores.front().videos[v].video};
    for (const ModelScore& s : scores)
      row.push_back(FormatValue(s.videos[v].stats.mean) + (s.videos[v].stats.missing ? fmt::format(" ({} lost)", s.videos[v].stats.missing) : ""));
    rows.push_back(row);
  }
  return MarkdownTable(header, rows);
}

// CED and per-video bars of every model; returns the Markdown that shows them.
std::string ScorePlots(const fs::path& out, const std::vector<ModelScore>& scores, const std::string& title) {
  std::vector<MethodErrors> ced;
  for (const ModelScore& s : scores) ced.push_back({s.name, s.all_errors});
  PlotCed(out / "ced.png", ced, "CED: " + title);
  std::vector<std::string> videos, methods;
  for (const VideoScore& v : scores.front().videos) videos.push_back(v.video);
  std::vector<std::vector<double>> values;
  for (const ModelScore& s : scores) {
    methods.push_back(s.name);
    std::vector<double> row;
    for (const VideoScore& v : s.videos) row.push_back(v.stats.mean);
    values.push_back(row);
  }
  bool any = false;
  for (const auto& row : values)
    for (double v : row) any |= std::isfinite(v);
  if (!any) return "![CED](ced.png)\n\nNo video had a tracked frame, so there is no per-video plot.\n\n";
  PlotPerVideo(out / "per_video.png", videos, methods, values, "mean landmark error per video: " + title,
               "mean error / outer-eye distance");
  return "![CED](ced.png)\n\n![per-video error](per_video.png)\n\n";
}

std::string SetupText(const Context& ctx) {
  const Sizes& s = ctx.sizes;
  return fmt::format(
      "Size `{}`: training {} real images (spread over the labels) or {} per synthetic set; validation {} afw stills; "
      "T = {}, F = {}, M = {}, starts per image {} + {} + {} (expression, rotation, translation); tracking L = {}. "
      "Test videos: {} afw pseudo-videos × {} frames (`gombf synth warp-video`, exact landmarks) and {} synthetic "
      "ground-truth videos × {} frames (`gombf synth video`, held-out identities), {}×{}. Each video is initialised "
      "from its first frame's annotation (an oracle detector, so the comparison is between regressors); the tracker's "
      "failure detection stays on (a lost face is re-initialised from the annotation at most every 5 frames, and the "
      "frames in between count as failures). Error: mean distance over 66 points / outer-eye distance; failure: > "
      "0.08 or not tracked.\n\n",
      s.name, s.train_images, s.syn_images, s.validation_images, s.stages, s.depth, s.features, s.expression_starts,
      s.rotation_starts, s.translation_starts, s.tracker_starts, s.pseudo_videos, s.pseudo_frames, s.synth_videos,
      s.synth_frames, s.video_width, s.video_height);
}

std::string Header(const Context& ctx, const std::string& title) {
  return fmt::format("# Experiment `{}`: {}\n\nCommand: `gombf experiment {} --size {}`. Labels: `{}` (training), `{}` "
                     "(validation). Shared data: `{}`.\n\n",
                     ctx.options.name, title, ctx.options.name, ctx.sizes.name, ctx.real_labels.string(),
                     ctx.validation_labels.string(), ctx.shared.root().string()) +
         SetupText(ctx);
}

// ---------------------------------------------------------------------------------------------
// gombf-vs-esr

fs::path RunGombfVsEsr(Context& ctx) {
  const Sizes& s = ctx.sizes;
  const CascadeOptions gombf_options = BaseCascade(ctx, RegressorKind::kGombf);
  const CascadeOptions esr_options = BaseCascade(ctx, RegressorKind::kEsr);
  fmt::print("experiment gombf-vs-esr: training GoMBF (4 × {} ferns) and ESR ({} ferns)\n", s.ferns_per_modality,
             4 * s.ferns_per_modality);
  const TrainingRun gombf = Train(ctx, "gombf", {ctx.real_labels}, gombf_options, s.train_images);
  const TrainingRun esr = Train(ctx, "esr", {ctx.real_labels}, esr_options, s.train_images);
  fmt::print("experiment gombf-vs-esr: tracking {} test videos\n", ctx.test_videos.size());
  std::vector<ModelScore> scores = {EvaluateRun(ctx, gombf, fmt::format("GoMBF 4x{}", s.ferns_per_modality), s.tracker_starts),
                                    EvaluateRun(ctx, esr, fmt::format("ESR {}", 4 * s.ferns_per_modality), s.tracker_starts)};
  const fs::path out = ctx.options.out;
  std::string report = Header(ctx, "GoMBF-Cascade vs ESR (paper Figs. 4–5, training time)");

  // Convergence.
  std::vector<PlotSeries> series;
  for (const TrainingRun* run : {&gombf, &esr}) {
    PlotSeries train{run->name + " training", {}, {}}, validation{run->name + " validation", {}, {}};
    for (const StageLog& log : run->logs) {
      train.x.push_back(log.stage);
      train.y.push_back(log.training.landmark_error_mean);
      if (log.validation) {
        validation.x.push_back(log.stage);
        validation.y.push_back(log.validation->landmark_error_mean);
      }
    }
    series.push_back(train);
    if (!validation.x.empty()) series.push_back(validation);
  }
  PlotConvergence(out / "convergence.png", series, "training convergence (paper Fig. 5)",
                  "landmark error (mean, / outer-eye distance)");
  report += "## Convergence per stage (paper Fig. 5)\n\n";
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < gombf.logs.size() && i < esr.logs.size(); ++i) {
    const StageLog& g = gombf.logs[i];
    const StageLog& e = esr.logs[i];
    rows.push_back({std::to_string(g.stage), FormatValue(g.training.landmark_error_mean),
                    FormatValue(e.training.landmark_error_mean),
                    g.validation ? FormatValue(g.validation->landmark_error_mean) : "–",
                    e.validation ? FormatValue(e.validation->landmark_error_mean) : "–",
                    FormatValue(g.training.rmse[1], 2), FormatValue(e.training.rmse[1], 2),
                    g.seconds_regressor > 0 ? FormatValue(g.seconds_regressor, 1) : "–",
                    e.seconds_regressor > 0 ? FormatValue(e.seconds_regressor, 1) : "–"});
  }
  report += MarkdownTable({"stage", "GoMBF train", "ESR train", "GoMBF validation", "ESR validation",
                           "GoMBF θ RMSE (°)", "ESR θ RMSE (°)", "GoMBF regressor s", "ESR regressor s"},
                          rows);
  report += "\n![convergence](convergence.png)\n\n";

  // Training time.
  double gombf_stage_seconds = 0, esr_stage_seconds = 0;
  int trained_stages = 0;
  for (const StageLog& log : gombf.logs)
    if (log.stage > 0) gombf_stage_seconds += log.seconds_regressor, ++trained_stages;
  for (const StageLog& log : esr.logs)
    if (log.stage > 0) esr_stage_seconds += log.seconds_regressor;
  const double gombf_per_stage = trained_stages ? gombf_stage_seconds / trained_stages : kNan;
  const double esr_per_stage = trained_stages ? esr_stage_seconds / trained_stages : kNan;
  report += "## Training time\n\n";
  report += MarkdownTable(
      {"model", "regressor s per stage (mean)", "whole training s", "training images"},
      {{"GoMBF", FormatValue(gombf_per_stage, 1), FormatValue(gombf.seconds, 0), std::to_string(gombf.training_images)},
       {"ESR", FormatValue(esr_per_stage, 1), FormatValue(esr.seconds, 0), std::to_string(esr.training_images)}});
  const double saving = 1.0 - gombf_per_stage / esr_per_stage;
  report += fmt::format("\nGoMBF's stage regressor took {:.0f}% {} time than ESR's (the paper: 1,228 s vs 3,532 s per "
                        "stage, 65.2% less, from training the four modules in parallel).\n\n",
                        std::abs(100 * saving), saving >= 0 ? "less" : "more");

  // Tracking.
  report += "## Tracking (paper Fig. 4)\n\n" + ScoresTable(scores, true) + "\n" + PerVideoTable(scores) + "\n" +
            ScorePlots(out, scores, "GoMBF vs ESR");

  // Verdict.
  int gombf_better_videos = 0;
  for (size_t v = 0; v < scores[0].videos.size(); ++v)
    if (scores[0].videos[v].stats.auc > scores[1].videos[v].stats.auc) ++gombf_better_videos;
  const double g_val = scores[0].validation_error, e_val = scores[1].validation_error;
  int faster_stages = 0, compared_stages = 0;
  for (size_t i = 1; i < gombf.logs.size() && i < esr.logs.size(); ++i) {
    ++compared_stages;
    if (gombf.logs[i].training.landmark_error_mean < esr.logs[i].training.landmark_error_mean) ++faster_stages;
  }
  report += "## Paper vs this reproduction\n\n";
  report += fmt::format(
      "- Paper: GoMBF-Cascade has a lower 2D landmark error than ESR on most of the 20 300VW videos (Fig. 4). Here: "
      "GoMBF has the higher AUC on {} of {} test videos; overall mean error {} vs {}, AUC {} vs {}, failure share {} vs "
      "{}. **{}**\n",
      gombf_better_videos, scores[0].videos.size(), FormatValue(scores[0].stats.mean), FormatValue(scores[1].stats.mean),
      FormatValue(scores[0].stats.auc, 3), FormatValue(scores[1].stats.auc, 3), FormatValue(scores[0].stats.failure_share, 3),
      FormatValue(scores[1].stats.failure_share, 3),
      2 * gombf_better_videos > static_cast<int>(scores[0].videos.size()) ? "Agrees." : "Does not agree.");
  report += fmt::format(
      "- Paper: GoMBF converges faster in training (Fig. 5, training error). Here: GoMBF's training error is lower "
      "after {} of {} stages; final validation error (afw stills) {} vs {}. **{}**\n",
      faster_stages, compared_stages, FormatValue(g_val), FormatValue(e_val),
      2 * faster_stages > compared_stages
          ? (g_val <= e_val ? "Agrees." : "Agrees on the training error, but GoMBF's validation error is higher: it over-fits.")
          : "Does not agree.");
  report += fmt::format(
      "- Paper: a GoMBF stage trains in 65.2% less time than an ESR stage. Here: {:.0f}% {}. **{}**\n",
      std::abs(100 * saving), saving >= 0 ? "less" : "more",
      saving > 0.3 ? "Agrees." : (saving > 0 ? "Agrees in direction, smaller saving." : "Does not agree."));
  report += fmt::format(
      "- Prediction time per frame (L = {} starts, both trackers): GoMBF {} ms, ESR {} ms (same number of ferns in "
      "total, so the same leaf reads; the paper reports 30 fps for the whole system on a quad-core laptop).\n",
      s.tracker_starts, FormatValue(scores[0].ms_per_frame, 2), FormatValue(scores[1].ms_per_frame, 2));
  const fs::path file = out / "report.md";
  WriteTextFileAtomically(file, report);
  return file;
}

// ---------------------------------------------------------------------------------------------
// training-data

fs::path RunTrainingData(Context& ctx) {
  const Sizes& s = ctx.sizes;
  fmt::print("experiment training-data: synthetic sets ({} images each)\n", s.syn_images);
  const fs::path syn1 = SyntheticSet(ctx, SynthStyle::kPhong);
  const fs::path syn2 = SyntheticSet(ctx, SynthStyle::kIbl);
  const fs::path syn3 = SyntheticSet(ctx, SynthStyle::kTransfer);
  struct Variant {
    std::string name;
    std::vector<fs::path> sets;
    bool real;
  };
  // Real labels are sub-sampled to train_images; synthetic sets are used whole.
  const std::vector<Variant> variants = {
      {"RealData", {}, true},
      {"SynData1", {syn1}, false},
      {"SynData2", {syn2}, false},
      {"SynData3", {syn3}, false},
      {"SynData1&2", {syn1, syn2}, false},
      {"SynData1&2&3", {syn1, syn2, syn3}, false},
      {"Real+SynData1", {syn1}, true},
      {"Real+SynData2", {syn2}, true},
      {"Real+SynData3", {syn3}, true},
      {"Real+SynData1&2&3", {syn1, syn2, syn3}, true},
  };
  // A subset of the real labels written once, so that "real" means the same images in every variant.
  const fs::path real_subset = ctx.options.out / "sets" / fmt::format("real-{}.gds", s.train_images);
  ctx.local.Run("real subset", fmt::format("{} {}", ctx.real_labels.string(), s.train_images), {real_subset}, [&] {
    TrainingSet set = ReadTrainingSet(ctx.real_labels);
    const size_t n = set.samples.size();
    if (static_cast<int>(n) > s.train_images) {
      std::vector<TrainingSample> subset;
      for (int i = 0; i < s.train_images; ++i) subset.push_back(set.samples[i * n / s.train_images]);
      set.samples = std::move(subset);
    }
    fs::create_directories(real_subset.parent_path());
    WriteTrainingSet(real_subset, set);
  });
  std::vector<ModelScore> scores;
  const CascadeOptions options = BaseCascade(ctx, RegressorKind::kGombf);
  for (const Variant& variant : variants) {
    std::vector<fs::path> sets = variant.sets;
    if (variant.real) sets.insert(sets.begin(), real_subset);
    std::string file_name = variant.name;
    std::replace(file_name.begin(), file_name.end(), '&', '_');
    std::replace(file_name.begin(), file_name.end(), '+', '-');
    const TrainingRun run = Train(ctx, file_name, sets, options, 0);
    scores.push_back(EvaluateRun(ctx, run, variant.name, s.tracker_starts));
    scores.back().name = fmt::format("{} ({})", variant.name, run.training_images);
  }
  std::string report = Header(ctx, "training data: real, synthetic and mixed (paper Figs. 12–13)");
  report += "Sets: RealData = helen-train labels; SynData1 = `gombf synth images --style phong` (procedural skin, 72 "
            "Phong lights, noise background); SynData2 = `--style ibl` (SH lighting from the lighting prior, procedural "
            "backgrounds: no HDR photos here); SynData3 = `--style transfer` (the helen-train photos' faces moved to a "
            "new pose and expression, background warped). The number of training images is in brackets.\n\n";
  report += "## All models\n\n" + ScoresTable(scores, true) + "\n## Per video (mean error; lost frames in brackets)\n\n" +
            PerVideoTable(scores) + "\n" + ScorePlots(ctx.options.out, scores, "training data");

  // Fig. 12: synthetic alone vs real; Fig. 13: mixed vs real.
  auto auc = [&](size_t i) { return scores[i].stats.auc; };
  int synthetic_worse = 0;
  for (size_t i = 1; i <= 5; ++i) synthetic_worse += auc(i) < auc(0);
  int mixed_better_videos = 0, mixed_all_videos_better = 0;
  const size_t n_videos = scores[0].videos.size();
  for (size_t v = 0; v < n_videos; ++v) {
    bool any = false;
    for (size_t i = 6; i < scores.size(); ++i) any |= scores[i].videos[v].stats.mean < scores[0].videos[v].stats.mean;
    mixed_better_videos += any;
  }
  for (size_t i = 6; i < scores.size(); ++i) {
    bool all = true;
    for (size_t v = 0; v < n_videos; ++v) all &= scores[i].videos[v].stats.mean <= scores[0].videos[v].stats.mean;
    mixed_all_videos_better += all;
  }
  report += "## Paper vs this reproduction\n\n";
  report += fmt::format(
      "- Paper (Fig. 12): models trained on synthetic data alone track much worse than the RealData baseline. Here: {} "
      "of 5 synthetic-only models have a lower AUC than RealData ({}). **{}**\n",
      synthetic_worse, FormatValue(auc(0), 3), synthetic_worse >= 4 ? "Agrees." : "Does not agree.");
  report += fmt::format(
      "- Paper (Fig. 13): for most videos at least one mixed model beats the baseline, but none is as reliable on every "
      "video. Here: on {} of {} videos at least one mixed model has a lower mean error than RealData; {} of {} mixed "
      "models are at least as good on every video. **{}**\n",
      mixed_better_videos, n_videos, mixed_all_videos_better, scores.size() - 6,
      (2 * mixed_better_videos > static_cast<int>(n_videos) && mixed_all_videos_better == 0) ? "Agrees."
                                                                                              : "Does not fully agree.");
  report += "- Note: the test videos here are afw pseudo-videos (real faces, synthetic motion) and synthetic "
            "ground-truth videos of the same renderer as SynData1/2, which favours the synthetic sets on the latter; "
            "the per-video table separates the two kinds.\n";
  const fs::path file = ctx.options.out / "report.md";
  WriteTextFileAtomically(file, report);
  return file;
}

// ---------------------------------------------------------------------------------------------
// ablations

fs::path RunAblations(Context& ctx) {
  const Sizes& s = ctx.sizes;
  CascadeOptions base = BaseCascade(ctx, RegressorKind::kGombf);
  base.stage.leaf_precision = LeafPrecision::kFloat32;  // quantised variants are made from the exact leaves
  struct Row {
    std::string group, value;
    ModelScore score;
  };
  std::vector<Row> rows;
  fmt::print("experiment ablations: base model\n");
  const TrainingRun base_run = Train(ctx, "base", {ctx.real_labels}, base, s.train_images);
  const std::string base_id = TrackerId(ctx.options.out / "models" / "base.gmbf");
  const std::string base_name = fmt::format("T={} K={} M={} λ={} float32 L={}", s.stages, s.ferns_per_modality,
                                            s.features, base.stage.ridge_lambda, s.tracker_starts);
  const ModelScore base_score = EvaluateRun(ctx, base_run, "base", s.tracker_starts);
  rows.push_back({"base", base_name, base_score});

  // L: tracking only.
  for (int L : {1, 5, 20}) {
    if (L == s.tracker_starts) continue;
    ModelScore score = Evaluate(ctx, fmt::format("L{}", L), base_run.tracker, base_id, L);
    score.validation_error = base_score.validation_error;
    rows.push_back({"L (starts)", std::to_string(L), score});
  }
  // T: the base cascade cut after fewer stages.
  std::vector<int> stage_counts;
  for (int t : {1, s.stages / 3, (2 * s.stages) / 3})
    if (t >= 1 && t < s.stages && std::find(stage_counts.begin(), stage_counts.end(), t) == stage_counts.end())
      stage_counts.push_back(t);
  for (int t : stage_counts) {
    const Tracker truncated = TruncatedTracker(base_run.tracker, t);
    ModelScore score = Evaluate(ctx, fmt::format("T{}", t), truncated, base_id + fmt::format(" T{}", t), s.tracker_starts);
    const auto log = std::find_if(base_run.logs.begin(), base_run.logs.end(), [&](const StageLog& l) { return l.stage == t; });
    if (log != base_run.logs.end() && log->validation) score.validation_error = log->validation->landmark_error_mean;
    rows.push_back({"T (stages)", std::to_string(t), score});
  }
  // Leaf precision: conversions of the exact leaves.
  for (LeafPrecision precision : {LeafPrecision::kInt16, LeafPrecision::kInt8}) {
    const Tracker quantised = TrackerWithLeafPrecision(base_run.tracker, precision);
    const std::string name(LeafPrecisionName(precision));
    ModelScore score = Evaluate(ctx, name, quantised, base_id + " " + name, s.tracker_starts);
    rows.push_back({"leaf precision", name, score});
  }
  // Re-trained variants.
  auto retrain = [&](const std::string& group, const std::string& value, const std::string& name,
                     const std::function<void(CascadeOptions&)>& change) {
    CascadeOptions options = base;
    change(options);
    const TrainingRun run = Train(ctx, name, {ctx.real_labels}, options, s.train_images);
    rows.push_back({group, value, EvaluateRun(ctx, run, name, s.tracker_starts)});
  };
  for (int k : {std::max(1, s.ferns_per_modality / 4), std::max(1, s.ferns_per_modality / 2)})
    if (k != s.ferns_per_modality)
      retrain("K (ferns per modality)", std::to_string(k), fmt::format("K{}", k),
              [k](CascadeOptions& o) { o.stage.ferns_per_modality = k; });
  for (int m : {std::max(20, s.features / 3), (3 * s.features) / 2})
    retrain("M (features)", std::to_string(m), fmt::format("M{}", m), [m](CascadeOptions& o) { o.num_features = m; });
  for (double lambda : {base.stage.ridge_lambda / 10, base.stage.ridge_lambda * 10})
    retrain("λ (ridge)", FormatValue(lambda, 2), fmt::format("lambda{}", lambda),
            [lambda](CascadeOptions& o) { o.stage.ridge_lambda = lambda; });
  retrain("global re-fit (Eq. 8)", "off", "no-refit", [](CascadeOptions& o) { o.stage.global_refit = false; });

  std::string report = Header(ctx, "ablations around the default");
  report += fmt::format("Base: {} (leaves kept in float32 so that the int16/int8 rows are conversions of the same "
                        "ferns). Each row changes one thing; L, T and the leaf precision re-use the base model, the "
                        "others are re-trained with the same seed and data.\n\n",
                        base_name);
  std::vector<std::vector<std::string>> table;
  for (const Row& row : rows)
    table.push_back({row.group, row.value, FormatValue(row.score.validation_error), FormatValue(row.score.stats.mean),
                     FormatValue(row.score.stats.median), FormatValue(row.score.stats.auc, 3),
                     FormatValue(row.score.stats.failure_share, 3), FormatValue(row.score.rotation_mean_deg, 2),
                     FormatValue(row.score.expression_mae, 4), FormatValue(row.score.ms_per_frame, 2),
                     FormatValue(row.score.training_seconds, 0)});
  report += MarkdownTable({"varied", "value", "validation error (afw stills)", "video mean error", "median", "AUC@0.08",
                           "failure share", "rotation err (°)", "expression MAE", "ms / frame", "training s"},
                          table);
  std::vector<ModelScore> scores;
  for (const Row& row : rows) {
    scores.push_back(row.score);
    scores.back().name = row.group == "base" ? "base" : row.group.substr(0, row.group.find(' ')) + "=" + row.value;
  }
  report += "\n" + ScorePlots(ctx.options.out, scores, "ablations");
  // What the paper says.
  auto find = [&](const std::string& group, const std::string& value) -> const ModelScore* {
    for (const Row& row : rows)
      if (row.group == group && row.value == value) return &row.score;
    return nullptr;
  };
  report += "## Paper vs this reproduction\n\n";
  report += "The paper fixes T = 10, F = 5, K = 4 × 80, M = 600, L = 20 without an ablation; what it implies:\n\n";
  if (const ModelScore* l1 = find("L (starts)", "1"))
    report += fmt::format("- Several starts (L = 20) make tracking robust: L = 1 AUC {} vs base {}. **{}**\n",
                          FormatValue(l1->stats.auc, 3), FormatValue(base_score.stats.auc, 3),
                          l1->stats.auc <= base_score.stats.auc ? "Agrees." : "Does not agree.");
  if (const ModelScore* refit = find("global re-fit (Eq. 8)", "off"))
    report += fmt::format("- The global leaf re-fit (Eq. 8) is what makes GoMBF better than modular ferns alone: "
                          "without it validation error {} vs {}, video AUC {} vs {}. **{}**\n",
                          FormatValue(refit->validation_error), FormatValue(base_score.validation_error),
                          FormatValue(refit->stats.auc, 3), FormatValue(base_score.stats.auc, 3),
                          (refit->validation_error >= base_score.validation_error) == (refit->stats.auc <= base_score.stats.auc)
                              ? (refit->stats.auc <= base_score.stats.auc ? "Agrees." : "Does not agree.")
                              : "Partly: the two measures disagree.");
  if (const ModelScore* i8 = find("leaf precision", "int8"))
    report += fmt::format("- Quantised leaves (not in the paper; the speed plan in ../shared/NOTES.md): int8 changes the "
                          "video AUC from {} to {} at {} vs {} ms per frame.\n",
                          FormatValue(base_score.stats.auc, 3), FormatValue(i8->stats.auc, 3),
                          FormatValue(i8->ms_per_frame, 2), FormatValue(base_score.ms_per_frame, 2));
  const fs::path file = ctx.options.out / "report.md";
  WriteTextFileAtomically(file, report);
  return file;
}

}  // namespace

ExperimentSize ParseExperimentSize(const std::string& name) {
  if (name == "tiny") return ExperimentSize::kTiny;
  if (name == "quick") return ExperimentSize::kQuick;
  if (name == "default") return ExperimentSize::kDefault;
  Fail("experiment size '{}' must be tiny, quick or default", name);
}

const std::vector<std::string>& ExperimentNames() {
  static const std::vector<std::string> names = {"gombf-vs-esr", "training-data", "ablations"};
  return names;
}

std::string DescribeExperiments() {
  return "gombf-vs-esr (paper Figs. 4-5, training time), training-data (Figs. 12-13: real, SynData1-3, unions, "
         "mixed), ablations (L, T, K, M, lambda, global re-fit, leaf precision)";
}

void ExperimentOptions::Validate() const {
  GOMBF_CHECK(std::find(ExperimentNames().begin(), ExperimentNames().end(), name) != ExperimentNames().end(),
              "experiment '{}' is unknown; the experiments are {}", name, DescribeExperiments());
  GOMBF_CHECK(!model.empty() && fs::exists(model), "experiment: face model '{}' not found", model.string());
  GOMBF_CHECK(real_labels.empty() || fs::exists(real_labels), "experiment: --real-labels {} does not exist",
              real_labels.string());
  GOMBF_CHECK(validation_labels.empty() || fs::exists(validation_labels),
              "experiment: --validation-labels {} does not exist", validation_labels.string());
}

fs::path RunExperiment(const ExperimentOptions& given) {
  ExperimentOptions options = given;
  options.Validate();
  if (options.out.empty()) options.out = fs::path("out/experiments") / options.name;
  const OutputFolderLayout layout{
      {".stages/", "models/", "tracks/", "sets/", "report.md", "*.png", "*.csv", "*.json", "*.partial.*"}};
  // With overwrite, .stages/ is gone too, so every step of OUT runs again.
  PreparePipelineFolder(options.out, "--out", options.overwrite, layout,
                        {options.model, options.faces_root, options.real_labels, options.validation_labels, options.cache});
  const fs::path cache = !options.cache.empty() ? options.cache
                                                : (options.out.has_parent_path() ? options.out.parent_path() : fs::path("."));
  const fs::path cache_dir = options.cache.empty() ? cache / "cache" : cache;
  const auto start = std::chrono::steady_clock::now();
  Context ctx(options, cache_dir);
  PrepareSharedData(ctx);
  fs::path report;
  if (options.name == "gombf-vs-esr") report = RunGombfVsEsr(ctx);
  else if (options.name == "training-data") report = RunTrainingData(ctx);
  else report = RunAblations(ctx);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  {
    std::ifstream in(report);
    std::stringstream text;
    text << in.rdbuf();
    WriteTextFileAtomically(report, text.str() + fmt::format("\n_This run took {:.0f} s (stages finished in earlier "
                                                             "runs were kept)._\n",
                                                             seconds));
  }
  fmt::print("experiment {} finished in {:.0f} s: {}\n", options.name, seconds, report.string());
  return report;
}

}  // namespace gombf
