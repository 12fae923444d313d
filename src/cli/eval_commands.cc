// `gombf eval`: landmark accuracy of one or more prediction folders against 300VW-layout ground truth.
#include <fmt/format.h>

#include <set>

#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "gombf/core/error.h"
#include "gombf/evaluation/video_evaluation.h"

namespace gombf::cli {

namespace {

// Method names: --name in order, else each prediction folder's name; duplicates get a suffix so
// the CSV rows and plot legends stay distinct.
std::vector<std::string> MethodNames(const std::vector<std::string>& predictions, const std::vector<std::string>& names) {
  GOMBF_CHECK(names.empty() || names.size() == predictions.size(),
              "--name given {} times for {} --pred folders (give one per folder, or none)", names.size(),
              predictions.size());
  std::vector<std::string> result;
  std::set<std::string> used;
  for (size_t i = 0; i < predictions.size(); ++i) {
    std::string name = names.empty() ? std::filesystem::path(predictions[i]).lexically_normal().filename().string()
                                     : names[i];
    if (name.empty()) name = std::filesystem::path(predictions[i]).lexically_normal().parent_path().filename().string();
    if (name.empty()) name = "method";
    GOMBF_CHECK(name.find_first_of(",\n") == std::string::npos, "method name '{}' must not contain a comma", name);
    std::string unique = name;
    for (int k = 2; used.count(unique); ++k) unique = fmt::format("{}-{}", name, k);
    used.insert(unique);
    result.push_back(unique);
  }
  return result;
}

const CommandRegistration registration(70, [](CLI::App& app) {
  auto predictions = std::make_shared<std::vector<std::string>>();
  auto names = std::make_shared<std::vector<std::string>>();
  auto truth = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto threshold = std::make_shared<double>(kFailureThreshold);
  CLI::App* eval = app.add_subcommand(
      "eval", "Landmark error of predictions against 300VW-layout ground truth (per frame, per video, CED, AUC)");
  eval->add_option("--pred", *predictions,
                   "Prediction folder (repeatable): a video folder or a folder of video folders, each with "
                   "landmarks/ or annot/ NNNNNN.pts")
      ->required();
  eval->add_option("--gt", *truth, "Ground truth: a video folder with annot/, or a folder of them")->required();
  eval->add_option("--name", *names, "Method name for each --pred, in order (default: the folder names)");
  eval->add_option("--out", *out,
                   "Write report.md, errors.csv, summary.csv, ced.png, ced_68.png and per_video.png here");
  eval->add_option("--threshold", *threshold, "Failure threshold and AUC limit (normalised error)")
      ->check(PositiveUpTo(10));
  eval->callback([=] {
    const auto method_names = MethodNames(*predictions, *names);
    std::vector<MethodEvaluation> methods;
    for (size_t i = 0; i < predictions->size(); ++i)
      methods.push_back(EvaluatePredictions(*truth, (*predictions)[i], method_names[i], *threshold));
    fmt::print("{}", FormatEvaluationSummary(methods));
    for (const auto& m : methods) {
      if (m.overall_66.missing)
        fmt::print("{}: {} of {} ground-truth frames have no prediction (counted as failures){}\n", m.name,
                   m.overall_66.missing, m.overall_66.frames,
                   m.missing_videos ? fmt::format("; {} videos have no prediction folder", m.missing_videos) : "");
      if (m.unmatched_predictions)
        fmt::print("{}: {} predicted frames have no ground truth (ignored)\n", m.name, m.unmatched_predictions);
    }
    if (!out->empty()) {
      WriteEvaluationReport(*out, *truth, methods);
      fmt::print("report: {}\n", (std::filesystem::path(*out) / "report.md").string());
    }
  });
});

}  // namespace

}  // namespace gombf::cli
