// `gombf eval`: landmark accuracy of one or more prediction folders against 300VW-layout ground truth.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <set>

#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/output_options.h"
#include "gombf/core/error.h"
#include "gombf/evaluation/video_evaluation.h"

namespace gombf::cli {

namespace {

// Method names: --name in order, else each prediction folder's name; duplicates get a suffix so
// the CSV rows and plot legends stay distinct.
std::vector<std::string> MethodNames(const std::vector<std::string>& predictions,
                                     const std::vector<std::string>& names) {
  GOMBF_CHECK(names.empty() || names.size() == predictions.size(),
              "--name given {} times for {} --pred folders (give one per folder, or none)", names.size(),
              predictions.size());
  std::vector<std::string> result;
  std::set<std::string> used;
  for (size_t i = 0; i < predictions.size(); ++i) {
    std::string name =
        names.empty() ? std::filesystem::path(predictions[i]).lexically_normal().filename().string() : names[i];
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
  auto overwrite = std::make_shared<bool>(false);
  CLI::App* eval = app.add_subcommand(
      "eval", "Landmark error of predictions against 300VW-layout ground truth (per frame, per video, CED, AUC)");
  eval->add_option("--pred", *predictions,
                   "Prediction folder (repeatable): a video folder or a folder of video folders, each with "
                   "landmarks/ or annot/ NNNNNN.pts")
      ->required();
  eval->add_option("--gt", *truth, "Ground truth: a video folder with annot/, or a folder of them")->required();
  eval->add_option("--name", *names, "Method name for each --pred, in order (default: the folder names)");
  eval->add_option("--out", *out,
                   "Write report.md, errors.csv, summary.csv, ced.png, ced_68.png and per_video.png here (empty or "
                   "new, or see --overwrite)");
  AddOverwriteFlag(eval, *overwrite);
  eval->add_option("--threshold", *threshold, "Failure threshold and AUC limit (normalised error)")
      ->check(PositiveUpTo(10));
  eval->callback([=] {
    const auto method_names = MethodNames(*predictions, *names);
    const OutputFolderLayout layout{
        {"report.md", "errors.csv", "summary.csv", "ced.png", "ced_68.png", "per_video.png", "*.partial.*"}};
    const auto inputs = InputPaths({*predictions, {*truth}});
    if (!out->empty()) CheckOutputFolder(*out, "--out", *overwrite, layout, inputs);
    std::vector<MethodEvaluation> methods;
    for (size_t i = 0; i < predictions->size(); ++i)
      methods.push_back(EvaluatePredictions(*truth, (*predictions)[i], method_names[i], *threshold));
    fmt::print("{}", FormatEvaluationSummary(methods));
    std::vector<std::string> unmatched;
    for (const auto& m : methods) {
      fmt::print("{}", DescribeFrameAlignment(m));
      if (m.matched_frames == 0) unmatched.push_back(m.name);
    }
    // A score over no matched frame would only count failures: refuse it rather than report it.
    GOMBF_CHECK(unmatched.empty(),
                "eval: no frame of {} matches the ground truth {} (compare the NNNNNN.pts numbers of both); no "
                "report written",
                fmt::join(unmatched, ", "), *truth);
    if (!out->empty()) {
      PrepareOutputFolder(*out, "--out", *overwrite, layout, inputs);
      WriteEvaluationReport(*out, *truth, methods);
      fmt::print("report: {}\n", (std::filesystem::path(*out) / "report.md").string());
    }
  });
});

}  // namespace

}  // namespace gombf::cli
