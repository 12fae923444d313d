#include "gombf/evaluation/detail/experiment_preparation.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "gombf/core/error.h"
#include "gombf/fitting/labeling.h"
#include "gombf/io/training_set.h"
#include "gombf/io/video_folder.h"
#include "gombf/model/model_file.h"
#include "gombf/regression/cascade_sizes.h"
#include "gombf/synthesis/video_synthesis.h"
#include "gombf/synthesis/warp_video.h"

namespace gombf::detail {

namespace fs = std::filesystem;

ExperimentSizes SizesFor(ExperimentSize size, const ExperimentOptions& overrides) {
  ExperimentSizes s;
  switch (size) {
    case ExperimentSize::kTiny:
      s = {.name = "tiny",
           .train_images = 16,
           .validation_images = 8,
           .stages = 1,
           .ferns_per_modality = 3,
           .depth = 3,
           .features = 30,
           .expression_starts = 2,
           .rotation_starts = 1,
           .translation_starts = 1,
           .pseudo_videos = 1,
           .pseudo_frames = 5,
           .synth_videos = 1,
           .synth_frames = 5,
           .video_width = 320,
           .video_height = 240,
           .syn_images = 12,
           .syn_size = 200,
           .supersampling = 1,
           .tracker_starts = 2};
      break;
    case ExperimentSize::kQuick:
      s = {.name = "quick",
           .train_images = 80,
           .validation_images = 40,
           .stages = 3,
           .ferns_per_modality = 10,
           .depth = 4,
           .features = 150,
           .expression_starts = 8,
           .rotation_starts = 3,
           .translation_starts = 3,
           .pseudo_videos = 3,
           .pseudo_frames = 30,
           .synth_videos = 1,
           .synth_frames = 30,
           .syn_images = 80,
           .tracker_starts = 5};
      break;
    case ExperimentSize::kDefault:
      // The paper's T, F and L; fewer images, starts, ferns and features than the paper's (6,461 images,
      // 46 starts, K = 4 × 80, M = 600) so that each experiment fits well under an hour on 2 busy cores.
      s = {.name = "default",
           .train_images = 200,
           .validation_images = 100,
           .stages = 10,
           .ferns_per_modality = 40,
           .depth = 5,
           .features = 200,
           .expression_starts = 10,
           .rotation_starts = 4,
           .translation_starts = 4,
           .pseudo_videos = 8,
           .pseudo_frames = 60,
           .synth_videos = 2,
           .synth_frames = 100,
           .syn_images = 200,
           .tracker_starts = 20,
           .label_all = true};
      break;
  }
  if (overrides.train_images > 0) s.train_images = overrides.train_images;
  if (overrides.stages > 0) s.stages = overrides.stages;
  if (overrides.ferns_per_modality > 0) s.ferns_per_modality = overrides.ferns_per_modality;
  if (overrides.features > 0) s.features = overrides.features;
  return s;
}

// What every experiment shares: the model, the sizes, the shared data and the test videos.
ExperimentContext::ExperimentContext(const ExperimentOptions& o, const fs::path& cache_dir)
    : options(o),
      sizes(SizesFor(o.size, o)),
      model(ReadFaceModel(o.model)),
      basis(model),
      shared(cache_dir, o.fresh),
      local(o.out, o.fresh) {}

namespace {

// The labels of FACES_ROOT/FOLDER (its first `limit` faces, 0: all) in the shared cache; returns the .gds.
fs::path LabelFaces(ExperimentContext& ctx, const std::string& folder, int limit) {
  const fs::path faces = ctx.options.faces_root / folder;
  const fs::path gds =
      ctx.shared.root() / "labels" / fmt::format("{}-{}.gds", folder, limit > 0 ? std::to_string(limit) : "all");
  ctx.shared.Run(fmt::format("label {} {}", folder, limit),
                 fmt::format("{} {} {:016x}", fs::absolute(faces).string(), limit, ctx.model.Fingerprint()), {gds},
                 [&] {
                   GOMBF_CHECK(fs::is_directory(faces),
                               "experiment: {} is missing (give --faces-root, or the labels with --real-labels / "
                               "--validation-labels)",
                               faces.string());
                   LabelOptions label;
                   label.source = LabelSource::kPts;
                   label.threads = ctx.options.threads;
                   label.limit = limit;
                   const LabelReport report = LabelImages(ctx.model, ctx.basis, faces, label);
                   spdlog::info("    labelled {} of {} faces in {}", report.set.samples.size(),
                                report.images_considered, faces.string());
                   fs::create_directories(gds.parent_path());
                   WriteTrainingSet(gds, report.set);
                 });
  return gds;
}

}  // namespace

void PrepareSharedData(ExperimentContext& ctx) {
  const ExperimentSizes& s = ctx.sizes;
  spdlog::info("experiment {}: shared data in {}", ctx.options.name, ctx.shared.root().string());
  ctx.real_labels = !ctx.options.real_labels.empty() ? ctx.options.real_labels
                                                     : LabelFaces(ctx, "helen-train", s.label_all ? 0 : s.train_images);
  ctx.validation_labels = !ctx.options.validation_labels.empty()
                              ? ctx.options.validation_labels
                              : LabelFaces(ctx, "afw", s.label_all ? 0 : s.validation_images);
  // afw pseudo-videos (exact landmarks by construction).
  const fs::path afw = ctx.options.faces_root / "afw";
  const fs::path pseudo_root =
      ctx.shared.root() / "test" / fmt::format("afw-pseudo-{}x{}", s.pseudo_videos, s.pseudo_frames);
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

fs::path SyntheticSet(ExperimentContext& ctx, SynthStyle style) {
  const ExperimentSizes& s = ctx.sizes;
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

CascadeOptions BaseCascade(const ExperimentContext& ctx, RegressorKind kind) {
  const ExperimentSizes& s = ctx.sizes;
  CascadeOptions cascade = CascadeWithSizes({.stages = s.stages,
                                             .ferns_per_modality = s.ferns_per_modality,
                                             .ferns = 4 * s.ferns_per_modality,  // the same number of ferns in total
                                             .depth = s.depth,
                                             .features = s.features,
                                             .expression_starts = s.expression_starts,
                                             .rotation_starts = s.rotation_starts,
                                             .translation_starts = s.translation_starts},
                                            kind);
  cascade.stage.threads = ctx.options.threads;
  cascade.seed = 1;
  cascade.threads = ctx.options.threads;
  return cascade;
}

TrainingRun TrainModel(ExperimentContext& ctx, const std::string& name, const std::vector<fs::path>& sets,
                       const CascadeOptions& options, int max_images) {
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

}  // namespace gombf::detail
