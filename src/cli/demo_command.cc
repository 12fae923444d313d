// gombf demo: the end-to-end showcase (evaluation/demo_pipeline.h): render the model, synthesise training
// data, train a small GoMBF-Cascade, synthesise a held-out video, track it and report the errors.
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "cli/option_ranges.h"
#include "gombf/core/error.h"
#include "gombf/evaluation/demo_pipeline.h"

namespace gombf::cli {
namespace {

std::filesystem::path DefaultModelPath() {
  if (const char* env = std::getenv("GOMBF_MODEL")) return env;
  if (const char* home = std::getenv("HOME")) return std::filesystem::path(home) / ".cache/gombf/ict-face-model.gfm";
  return {};
}

struct DemoArgs {
  std::string model, out = "out/demo", faces;
  std::vector<std::string> videos;
  bool fresh = false, tiny = false, overwrite = false;
  int threads = 0;
  // Size overrides (−1: the preset's value).
  int phong = -1, ibl = -1, stages = -1, ferns = -1, features = -1, frames = -1, max_faces = -1;
};

void Run(const DemoArgs& args) {
  DemoOptions options = args.tiny ? DemoOptions::Tiny() : DemoOptions{};
  options.model = args.model.empty() ? DefaultModelPath() : std::filesystem::path(args.model);
  options.out = args.out;
  options.fresh = args.fresh;
  options.overwrite = args.overwrite;
  options.faces = args.faces;
  options.videos.assign(args.videos.begin(), args.videos.end());
  options.threads = args.threads;
  if (args.phong >= 0) options.phong_images = args.phong;
  if (args.ibl >= 0) options.ibl_images = args.ibl;
  if (args.stages > 0) options.stages = args.stages;
  if (args.ferns > 0) options.ferns_per_modality = args.ferns;
  if (args.features > 0) options.features = args.features;
  if (args.frames > 0) options.video_frames = args.frames;
  if (args.max_faces >= 0) options.max_real_images = args.max_faces;
  const DemoResult result = RunDemo(options);
  fmt::print("\ndemo finished: held-out video {} frames, {} tracked; landmark error {:.4f} (66 points / eye "
             "distance){}\n",
             result.frames, result.tracked, result.landmark_error_mean,
             std::isnan(result.rotation_error_mean_deg)
                 ? std::string()
                 : fmt::format(", rotation error {:.2f}°, expression MAE {:.4f}", result.rotation_error_mean_deg,
                               result.expression_error_mean));
  fmt::print("  report:       {}\n  overlay:      {}\n  tracking.csv: {}\n", result.report.string(),
             result.overlay.string(), result.tracking_csv.string());
  fmt::print("  other outputs:\n");
  for (const auto& file : result.written)
    if (file != result.report && file != result.overlay && file != result.tracking_csv)
      fmt::print("    {}\n", file.string());
}

const CommandRegistration kRegistration(90, [](CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* demo = app.add_subcommand(
      "demo",
      "End-to-end demo: render the model, synthesise training data, train a GoMBF-Cascade, track a held-out "
      "synthetic video and report the errors (re-runs skip finished stages)");
  demo->add_option("--model", args->model, "Face model (.gfm); default $GOMBF_MODEL or ~/.cache/gombf/ict-face-model.gfm");
  demo->add_option("--out", args->out,
                   "Output folder: new, empty, or an earlier demo's (continued: finished stages are kept)")
      ->capture_default_str();
  AddOverwriteFlag(demo, args->overwrite)
      ->description("Use a folder that holds other files: first delete what the demo writes there (files of other "
                    "programs are kept) and run every stage again");
  demo->add_flag("--fresh", args->fresh, "Redo every stage (ignore the outputs of earlier runs)");
  demo->add_flag("--tiny", args->tiny, "Tiny sizes that run in seconds (a smoke test)");
  demo->add_option("--faces", args->faces, "A 300-W style folder of annotated faces: label and train on real data");
  demo->add_option("--video", args->videos, "Real clips to track (with --faces)");
  AddThreadsOption(demo, args->threads);
  demo->add_option("--phong", args->phong, "SynData1 (phong) training images")->check(IntegerIn(0, 100000));
  demo->add_option("--ibl", args->ibl, "SynData2 (ibl) training images")->check(IntegerIn(0, 100000));
  demo->add_option("--stages", args->stages, "Cascade stages T")->check(IntegerIn(1, 1000));
  demo->add_option("--ferns", args->ferns, "Ferns per modality K")->check(IntegerIn(1, 10000));
  demo->add_option("--features", args->features, "Shape-indexed features M")->check(IntegerIn(2, 65535));
  demo->add_option("--frames", args->frames, "Frames of the held-out test video (or pseudo-videos)")
      ->check(IntegerIn(1, 100000));
  demo->add_option("--max-faces", args->max_faces, "With --faces: label at most N faces (0: all)")
      ->check(IntegerIn(0, 1000000));
  demo->callback([args] { Run(*args); });
});

}  // namespace
}  // namespace gombf::cli
