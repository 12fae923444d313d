// gombf demo: the end-to-end showcase (evaluation/demo_pipeline.h): render the model, synthesise training
// data, train a small GoMBF-Cascade, synthesise a held-out video, track it and report the errors.
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "cli/cascade_options.h"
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

// The flags write straight into `options`. --tiny replaces them with the tiny preset as soon as it is
// parsed (trigger_on_parse), and CLI11 stores every other option after parsing, so a flag given with
// --tiny overrides the preset wherever it stands on the command line.
struct DemoArgs {
  DemoOptions options;
  CascadeFlags cascade_flags;  // --ferns
};

void Run(const DemoArgs& args) {
  DemoOptions options = args.options;
  if (options.model.empty()) options.model = DefaultModelPath();
  args.cascade_flags.Apply(options.cascade, "demo");
  const DemoResult result = RunDemo(options);
  fmt::print(
      "\ndemo finished: held-out video {} frames, {} tracked; landmark error {:.4f} (66 points / eye "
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
      "synthetic video and report the errors (re-runs skip finished steps)");
  DemoOptions& options = args->options;
  demo->add_option("--model", options.model,
                   "Face model (.gfm); default $GOMBF_MODEL or ~/.cache/gombf/ict-face-model.gfm");
  demo->add_option("--out", options.out,
                   "Output folder: new, empty, or an earlier demo's (continued: finished steps are kept)")
      ->capture_default_str();
  AddOverwriteFlag(demo, options.overwrite)
      ->description(
          "Use a folder that holds other files: first delete what the demo writes there (files of other "
          "programs are kept) and run every stage again");
  demo->add_flag("--fresh", options.fresh, "Redo every stage (ignore the outputs of earlier runs)");
  demo->add_flag_callback(
          "--tiny", [args] { args->options = DemoOptions::Tiny(); }, "Tiny sizes that run in seconds (a smoke test)")
      ->trigger_on_parse();
  demo->add_option("--faces", options.faces, "A 300-W style folder of annotated faces: label and train on real data");
  demo->add_option("--video", options.videos, "Real clips to track (with --faces)");
  AddThreadsOption(demo, options.threads);
  demo->add_option("--phong", options.phong_images, "SynData1 (phong) training images")->check(IntegerIn(0, 100000));
  demo->add_option("--ibl", options.ibl_images, "SynData2 (ibl) training images")->check(IntegerIn(0, 100000));
  AddCascadeSizeOptions(demo, options.cascade, args->cascade_flags, false);
  demo->add_option("--frames", options.video_frames, "Frames of the held-out test video (or pseudo-videos)")
      ->check(IntegerIn(1, 100000));
  demo->add_option("--max-faces", options.max_real_images, "With --faces: label at most N faces (0: all)")
      ->check(IntegerIn(0, 1000000));
  demo->callback([args] { Run(*args); });
});

}  // namespace
}  // namespace gombf::cli
