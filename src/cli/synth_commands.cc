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

struct SynthImagesArgs {
  std::string model, style = "phong", out, poses, backgrounds, env, source, format = "jpg";
  int count = 100, size = 450, threads = 0, supersampling = 2;
  uint64_t seed = 1;
  bool overwrite = false;
};

void RunSynthImages(const SynthImagesArgs& args) {
  const auto inputs = InputPaths({{args.model, args.poses, args.backgrounds, args.env, args.source}});
  CheckOutputFolder(args.out, "--out", args.overwrite, SynthImagesOutputLayout(), inputs);
  const FaceModel model = ReadFaceModel(args.model);
  ImageSynthesisOptions options;
  options.style = ParseSynthStyle(args.style);
  options.count = args.count;
  options.size = args.size;
  options.seed = args.seed;
  options.out_dir = args.out;
  options.poses = args.poses;
  options.backgrounds = args.backgrounds;
  options.environments = args.env;
  options.source = args.source;
  options.threads = args.threads;
  options.supersampling = args.supersampling;
  GOMBF_CHECK(args.format == "jpg" || args.format == "png", "--format '{}' must be jpg or png", args.format);
  options.image_extension = "." + args.format;
  PrepareOutputFolder(args.out, "--out", args.overwrite, SynthImagesOutputLayout(), inputs);
  const ImageSynthesisReport report = SynthesizeImages(model, options);
  spdlog::info("synth {}: {} images in {:.1f} s ({:.1f} images/s) -> {}", args.style, report.images, report.seconds,
               report.images_per_second, report.training_set.string());
}

struct SynthVideoArgs {
  std::string model, style = "phong", out, size = "640x480", backgrounds;
  int frames = 250, threads = 0;
  double fps = 25;
  uint64_t seed = 1, identity_seed = 1000;
  bool overwrite = false;
};

void RunSynthVideo(const SynthVideoArgs& args) {
  const auto inputs = InputPaths({{args.model, args.backgrounds}});
  CheckOutputFolder(args.out, "--out", args.overwrite, SynthVideoOutputLayout(), inputs);
  const FaceModel model = ReadFaceModel(args.model);
  VideoSynthesisOptions options;
  options.style = ParseSynthStyle(args.style);
  GOMBF_CHECK(options.style != SynthStyle::kTransfer, "--style for videos must be phong or ibl");
  const auto x = args.size.find('x');
  GOMBF_CHECK(x != std::string::npos, "--size '{}' must be WIDTHxHEIGHT", args.size);
  try {
    options.width = std::stoi(args.size.substr(0, x));
    options.height = std::stoi(args.size.substr(x + 1));
  } catch (const std::exception&) {
    Fail("--size '{}' must be WIDTHxHEIGHT", args.size);
  }
  options.frames = args.frames;
  options.fps = args.fps;
  options.seed = args.seed;
  options.identity_seed = args.identity_seed;
  options.out_dir = args.out;
  options.backgrounds = args.backgrounds;
  options.threads = args.threads;
  PrepareOutputFolder(args.out, "--out", args.overwrite, SynthVideoOutputLayout(), inputs);
  const VideoSynthesisReport report = SynthesizeVideo(model, options);
  spdlog::info("synth video: {} frames in {:.1f} s ({:.1f} frames/s) -> {}", report.frames, report.seconds,
               report.frames_per_second, args.out);
}

const CommandRegistration kRegistration(40, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "synth", "Synthetic training images and ground-truth videos");

  auto images = std::make_shared<SynthImagesArgs>();
  CLI::App* image_command = group->add_subcommand("images", "Synthetic labelled images (+ DIR/train.gds)");
  image_command->add_option("--model", images->model, "Face model (.gfm)")->required();
  image_command->add_option("--style", images->style, "phong (SynData1) | ibl (SynData2) | transfer (SynData3)");
  image_command->add_option("--count", images->count, "Number of images")->check(IntegerIn(1, 10000000));
  image_command->add_option("--out", images->out, "Output folder (images/ and train.gds; empty or new, or see --overwrite)")
      ->required();
  AddOverwriteFlag(image_command, images->overwrite);
  image_command->add_option("--seed", images->seed, "Random seed (same seed: identical output)")->check(Seed());
  image_command->add_option("--size", images->size, "Image side, px (phong, ibl)")->check(IntegerIn(32, 4096));
  image_command->add_option("--poses", images->poses, "Labelled .gds to draw poses and expressions from");
  image_command->add_option("--backgrounds", images->backgrounds, "ibl: folder of background photos");
  image_command->add_option("--env", images->env, "ibl: folder of equirectangular environment images");
  image_command->add_option("--source", images->source, "transfer: labelled .gds whose samples have images");
  AddThreadsOption(image_command, images->threads);
  image_command->add_option("--supersampling", images->supersampling, "Anti-aliasing samples per pixel side (1-4)")
      ->check(IntegerIn(1, 4));
  image_command->add_option("--format", images->format, "jpg | png");
  image_command->callback([images] { RunSynthImages(*images); });

  auto video = std::make_shared<SynthVideoArgs>();
  CLI::App* video_command = group->add_subcommand("video", "A synthetic talking-head video with ground truth (300VW layout)");
  video_command->add_option("--model", video->model, "Face model (.gfm)")->required();
  video_command->add_option("--out", video->out, "Output video folder (empty or new, or see --overwrite)")->required();
  AddOverwriteFlag(video_command, video->overwrite);
  video_command->add_option("--style", video->style, "phong | ibl");
  video_command->add_option("--frames", video->frames, "Number of frames")->check(IntegerIn(1, 10000000));
  video_command->add_option("--fps", video->fps, "Frames per second")->check(NumberIn(1, 1000));
  video_command->add_option("--size", video->size, "WIDTHxHEIGHT")->check(SizeIn(32, 4096));
  video_command->add_option("--seed", video->seed, "Motion, lighting and background seed")->check(Seed());
  video_command->add_option("--identity-seed", video->identity_seed, "Identity and skin seed (held-out person)")->check(Seed());
  video_command->add_option("--backgrounds", video->backgrounds, "ibl: folder of background photos");
  AddThreadsOption(video_command, video->threads);
  video_command->callback([video] { RunSynthVideo(*video); });
});

}  // namespace
}  // namespace gombf::cli
