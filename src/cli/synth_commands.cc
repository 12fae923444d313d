// gombf synth images | video: synthetic training imagery and ground-truth videos (paper's SynData1–3).
#include <spdlog/spdlog.h>

#include <memory>

#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/output_options.h"
#include "gombf/core/error.h"
#include "gombf/model/model_file.h"
#include "gombf/synthesis/image_synthesis.h"
#include "gombf/synthesis/video_synthesis.h"

namespace gombf::cli {
namespace {

// What both commands hold: their options, which the flags that are one field each write straight into,
// and --model, --style (parsed by ParseSynthStyle, which names a bad value) and --overwrite.
template <typename Options>
struct SynthArgs {
  std::string model, style = "phong";
  bool overwrite = false;
  Options options;
};

struct SynthImagesArgs : SynthArgs<ImageSynthesisOptions> {
  std::string format = "jpg";
};

struct SynthVideoArgs : SynthArgs<VideoSynthesisOptions> {
  std::string size = "640x480";
};

// Both commands' steps: --out checked against the inputs, the model read, --style parsed, then `complete`
// finishes the options from the command's own flags, --out is prepared and `synthesize` runs.
template <typename Options, typename Complete, typename Synthesize>
void RunSynth(const SynthArgs<Options>& args, const OutputFolderLayout& layout,
              const std::vector<std::filesystem::path>& inputs, Complete complete, Synthesize synthesize) {
  Options options = args.options;
  CheckOutputFolder(options.out_dir, "--out", args.overwrite, layout, inputs);
  const FaceModel model = ReadFaceModel(args.model);
  options.style = ParseSynthStyle(args.style);
  complete(options);
  PrepareOutputFolder(options.out_dir, "--out", args.overwrite, layout, inputs);
  synthesize(model, options);
}

void RunSynthImages(const SynthImagesArgs& args) {
  const ImageSynthesisOptions& o = args.options;
  RunSynth(
      args, SynthImagesOutputLayout(),
      InputPaths({{args.model, o.poses.string(), o.backgrounds.string(), o.environments.string(), o.source.string()}}),
      [&](ImageSynthesisOptions& options) {
        GOMBF_CHECK(args.format == "jpg" || args.format == "png", "--format '{}' must be jpg or png", args.format);
        options.image_extension = "." + args.format;
      },
      [&](const FaceModel& model, const ImageSynthesisOptions& options) {
        const ImageSynthesisReport report = SynthesizeImages(model, options);
        spdlog::info("synth {}: {} images in {:.1f} s ({:.1f} images/s) -> {}", args.style, report.images,
                     report.seconds, report.images_per_second, report.training_set.string());
      });
}

void RunSynthVideo(const SynthVideoArgs& args) {
  RunSynth(
      args, SynthVideoOutputLayout(), InputPaths({{args.model, args.options.backgrounds.string()}}),
      [&](VideoSynthesisOptions& options) {
        GOMBF_CHECK(options.style != SynthStyle::kTransfer, "--style for videos must be phong or ibl");
        const auto x = args.size.find('x');
        GOMBF_CHECK(x != std::string::npos, "--size '{}' must be WIDTHxHEIGHT", args.size);
        try {
          options.width = std::stoi(args.size.substr(0, x));
          options.height = std::stoi(args.size.substr(x + 1));
        } catch (const std::exception&) {
          Fail("--size '{}' must be WIDTHxHEIGHT", args.size);
        }
      },
      [](const FaceModel& model, const VideoSynthesisOptions& options) {
        const VideoSynthesisReport report = SynthesizeVideo(model, options);
        spdlog::info("synth video: {} frames in {:.1f} s ({:.1f} frames/s) -> {}", report.frames, report.seconds,
                     report.frames_per_second, options.out_dir.string());
      });
}

const CommandRegistration kRegistration(40, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "synth", "Synthetic training images and ground-truth videos");

  auto images = std::make_shared<SynthImagesArgs>();
  CLI::App* image_command = group->add_subcommand("images", "Synthetic labelled images (+ DIR/train.gds)");
  image_command->add_option("--model", images->model, "Face model (.gfm)")->required();
  image_command->add_option("--style", images->style, "phong (SynData1) | ibl (SynData2) | transfer (SynData3)");
  image_command->add_option("--count", images->options.count, "Number of images")->check(IntegerIn(1, 10000000));
  image_command
      ->add_option("--out", images->options.out_dir,
                   "Output folder (images/ and train.gds; empty or new, or see --overwrite)")
      ->required();
  AddOverwriteFlag(image_command, images->overwrite);
  image_command->add_option("--seed", images->options.seed, "Random seed (same seed: identical output)")->check(Seed());
  image_command->add_option("--size", images->options.size, "Image side, px (phong, ibl)")->check(IntegerIn(32, 4096));
  image_command->add_option("--poses", images->options.poses, "Labelled .gds to draw poses and expressions from");
  image_command->add_option("--backgrounds", images->options.backgrounds, "ibl: folder of background photos");
  image_command->add_option("--env", images->options.environments, "ibl: folder of equirectangular environment images");
  image_command->add_option("--source", images->options.source, "transfer: labelled .gds whose samples have images");
  AddThreadsOption(image_command, images->options.threads);
  image_command
      ->add_option("--supersampling", images->options.supersampling, "Anti-aliasing samples per pixel side (1-4)")
      ->check(IntegerIn(1, 4));
  image_command->add_option("--format", images->format, "jpg | png");
  image_command->callback([images] { RunSynthImages(*images); });

  auto video = std::make_shared<SynthVideoArgs>();
  CLI::App* video_command =
      group->add_subcommand("video", "A synthetic talking-head video with ground truth (300VW layout)");
  video_command->add_option("--model", video->model, "Face model (.gfm)")->required();
  video_command->add_option("--out", video->options.out_dir, "Output video folder (empty or new, or see --overwrite)")
      ->required();
  AddOverwriteFlag(video_command, video->overwrite);
  video_command->add_option("--style", video->style, "phong | ibl");
  video_command->add_option("--frames", video->options.frames, "Number of frames")->check(IntegerIn(1, 10000000));
  video_command->add_option("--fps", video->options.fps, "Frames per second")->check(NumberIn(1, 1000));
  video_command->add_option("--size", video->size, "WIDTHxHEIGHT")->check(SizeIn(32, 4096));
  video_command->add_option("--seed", video->options.seed, "Motion, lighting and background seed")->check(Seed());
  video_command->add_option("--identity-seed", video->options.identity_seed, "Identity and skin seed (held-out person)")
      ->check(Seed());
  video_command->add_option("--backgrounds", video->options.backgrounds, "ibl: folder of background photos");
  AddThreadsOption(video_command, video->options.threads);
  video_command->callback([video] { RunSynthVideo(*video); });
});

}  // namespace
}  // namespace gombf::cli
