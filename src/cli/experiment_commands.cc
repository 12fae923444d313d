// gombf experiment NAME: the paper's experiments (evaluation/experiments.h), each writing
// OUT/report.md with its tables, plots and a comparison with the paper's findings.
#include <memory>

#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "cli/option_ranges.h"
#include "gombf/evaluation/experiments.h"

namespace gombf::cli {
namespace {

struct ExperimentArgs {
  std::string name, model, out, cache, faces_root, real_labels, validation_labels, size = "default";
  bool quick = false, fresh = false, overwrite = false;
  int threads = 0, train_images = 0, stages = 0, ferns = 0, features = 0;
};

std::string DefaultModel() {
  if (const char* env = std::getenv("GOMBF_MODEL")) return env;
  if (const char* home = std::getenv("HOME")) return std::string(home) + "/.cache/gombf/ict-face-model.gfm";
  return {};
}

const CommandRegistration kRegistration(91, [](CLI::App& app) {
  auto args = std::make_shared<ExperimentArgs>();
  CLI::App* cmd = app.add_subcommand("experiment", "The paper's experiments: " + DescribeExperiments() +
                                                       "; each writes OUT/report.md (re-runs skip finished steps)");
  cmd->add_option("name", args->name, "gombf-vs-esr | training-data | ablations")
      ->required()
      ->check(CLI::IsMember(ExperimentNames()));
  cmd->add_option("--model", args->model,
                  "Face model (.gfm); default $GOMBF_MODEL or ~/.cache/gombf/ict-face-model.gfm");
  cmd->add_option("--out", args->out,
                  "Output folder (default out/experiments/NAME): new, empty, or an earlier run's (continued)");
  AddOverwriteFlag(cmd, args->overwrite)
      ->description(
          "Use a folder that holds other files: first delete what the experiment writes there (files of "
          "other programs and the shared cache are kept) and run every step again");
  cmd->add_option("--cache", args->cache,
                  "Shared data folder (default OUT/../cache): labels, test videos, synthetic sets");
  cmd->add_option("--faces-root", args->faces_root,
                  "Folder with helen-train/ and afw/ (300-W style): the labels (unless given) and the afw test videos")
      ->required();
  cmd->add_option("--real-labels", args->real_labels,
                  "helen-train labels (.gds); default: label FACES_ROOT/helen-train");
  cmd->add_option("--validation-labels", args->validation_labels, "afw labels (.gds); default: label FACES_ROOT/afw");
  cmd->add_flag("--quick", args->quick, "The quick size (a few minutes): same as --size quick");
  cmd->add_option("--size", args->size, "tiny (seconds, for tests) | quick | default")
      ->check(CLI::IsMember({"tiny", "quick", "default"}))
      ->capture_default_str();
  cmd->add_flag("--fresh", args->fresh, "Redo every step (ignore the outputs of earlier runs)");
  AddThreadsOption(cmd, args->threads);
  cmd->add_option("--train-images", args->train_images, "Override: real training images")->check(IntegerIn(1, 100000));
  cmd->add_option("--stages", args->stages, "Override: cascade stages T")->check(IntegerIn(1, 1000));
  cmd->add_option("--ferns", args->ferns, "Override: ferns per modality K (ESR gets 4K)")->check(IntegerIn(1, 10000));
  cmd->add_option("--features", args->features, "Override: shape-indexed features M")->check(IntegerIn(2, 65535));
  cmd->callback([args] {
    ExperimentOptions options;
    options.name = args->name;
    options.model = args->model.empty() ? DefaultModel() : args->model;
    options.out = args->out;
    options.cache = args->cache;
    options.faces_root = args->faces_root;
    options.real_labels = args->real_labels;
    options.validation_labels = args->validation_labels;
    options.size = ParseExperimentSize(args->quick ? "quick" : args->size);
    options.fresh = args->fresh;
    options.overwrite = args->overwrite;
    options.threads = args->threads;
    options.train_images = args->train_images;
    options.stages = args->stages;
    options.ferns_per_modality = args->ferns;
    options.features = args->features;
    RunExperiment(options);
  });
});

}  // namespace
}  // namespace gombf::cli
