#include "gombf/evaluation/experiments.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "gombf/core/binary_file.h"
#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"
#include "gombf/core/stopwatch.h"
#include "gombf/evaluation/detail/experiment_preparation.h"

namespace gombf {

namespace fs = std::filesystem;

namespace {

// Every experiment: its name, what it compares (for --help and the unknown-name message), its run.
struct Experiment {
  std::string name, description;
  std::string (*run)(detail::ExperimentContext&);
};

const std::vector<Experiment>& Experiments() {
  static const std::vector<Experiment> experiments = {
      {"gombf-vs-esr", "paper Figs. 4-5, training time", detail::RunGombfVsEsr},
      {"training-data", "Figs. 12-13: real, SynData1-3, unions, mixed", detail::RunTrainingData},
      {"ablations", "L, T, K, M, lambda, global re-fit, leaf precision", detail::RunAblations},
  };
  return experiments;
}

const Experiment* FindExperiment(const std::string& name) {
  for (const Experiment& experiment : Experiments())
    if (experiment.name == name) return &experiment;
  return nullptr;
}

}  // namespace

namespace {
constexpr std::array<EnumName<ExperimentSize>, 3> kExperimentSizeNames{
    {{ExperimentSize::kTiny, "tiny"}, {ExperimentSize::kQuick, "quick"}, {ExperimentSize::kDefault, "default"}}};
}  // namespace

ExperimentSize ParseExperimentSize(const std::string& name) {
  return ValueNamed(kExperimentSizeNames, name, "experiment size");
}

const std::vector<std::string>& ExperimentNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> list;
    for (const Experiment& experiment : Experiments()) list.push_back(experiment.name);
    return list;
  }();
  return names;
}

std::string DescribeExperiments() {
  std::string text;
  for (const Experiment& experiment : Experiments())
    text += fmt::format("{}{} ({})", text.empty() ? "" : ", ", experiment.name, experiment.description);
  return text;
}

void ExperimentOptions::Validate() const {
  GOMBF_CHECK(FindExperiment(name) != nullptr, "experiment '{}' is unknown; the experiments are {}", name,
              DescribeExperiments());
  GOMBF_CHECK(!model.empty() && fs::exists(model), "experiment: face model '{}' not found", model.string());
  GOMBF_CHECK(!faces_root.empty(), "experiment: give the face folders' root (--faces-root: helen-train/ and afw/)");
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
  PreparePipelineFolder(
      options.out, "--out", options.overwrite, layout,
      {options.model, options.faces_root, options.real_labels, options.validation_labels, options.cache});
  const fs::path cache = !options.cache.empty()
                             ? options.cache
                             : (options.out.has_parent_path() ? options.out.parent_path() : fs::path("."));
  const fs::path cache_dir = options.cache.empty() ? cache / "cache" : cache;
  const Stopwatch clock;
  detail::ExperimentContext ctx(options, cache_dir);
  detail::PrepareSharedData(ctx);
  const std::string report = FindExperiment(options.name)->run(ctx);
  const double seconds = clock.WallSeconds();
  const fs::path file = options.out / "report.md";
  WriteTextFileAtomically(file, report + fmt::format("\n_This run took {:.0f} s (steps finished in earlier runs were "
                                                     "kept)._\n",
                                                     seconds));
  spdlog::info("experiment {} finished in {:.0f} s: {}", options.name, seconds, file.string());
  return file;
}

}  // namespace gombf
