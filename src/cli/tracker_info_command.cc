// `gombf tracker-info`: what a .gmbf tracker holds — the configuration it was trained with, the ridge λ
// of every stage, the training data — as text, or as JSON for scripts.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "cli/output_options.h"
#include "gombf/core/binary_file.h"
#include "gombf/regression/tracker_file.h"

namespace gombf::cli {

namespace {

struct TrackerInfoArgs {
  std::string tracker, json;
};

nlohmann::json Describe(const std::filesystem::path& path, const TrainedTracker& tracker) {
  const CascadeOptions& options = tracker.cascade.options();
  const StageOptions& stage = options.stage;
  const bool gombf = stage.kind == RegressorKind::kGombf;
  nlohmann::json json;
  json["file"] = path.string();
  json["bytes"] = std::filesystem::file_size(path);
  json["model_fingerprint"] = fmt::format("{:016x}", tracker.model_fingerprint);
  json["expressions"] = tracker.expression_names.size();
  json["regressor"] = std::string(RegressorKindName(stage.kind));
  json["ferns_per_stage"] = stage.total_ferns();
  if (gombf) json["ferns_per_modality"] = stage.ferns_per_modality;
  json["fern_depth"] = stage.depth;
  json["shrinkage"] = stage.shrinkage;
  json["leaf_precision"] = std::string(LeafPrecisionName(stage.leaf_precision));
  json["global_refit"] = gombf && stage.global_refit;
  if (gombf) {
    json["ridge_lambda"] = stage.ridge_lambda;
    json["ridge_lambda_candidates"] = stage.ridge_lambda_candidates;
    json["ridge_lambda_per_stage"] = tracker.training.stage_ridge_lambdas;
    json["displacement_ridge_lambda"] = stage.displacement_ridge_lambda;
  }
  json["stages_trained"] = tracker.cascade.num_stages();
  json["stages_planned"] = tracker.training.stages_planned;
  json["complete"] = tracker.complete();
  json["features_per_stage"] = options.num_features;
  json["feature_radius"] = options.feature_radius;
  json["starts_per_image"] = {options.random_expression_starts, options.random_rotation_starts,
                              options.random_translation_starts};
  json["rotation_sigma_deg"] = options.rotation_sigma_deg;
  json["translation_sigma_cm"] = options.translation_sigma_cm;
  json["translation_depth_sigma_fraction"] = options.translation_depth_sigma_fraction;
  json["seed"] = options.seed;
  json["training_images"] = tracker.training.training_images;
  json["training_data_fingerprint"] = fmt::format("{:016x}", tracker.training.training_data_fingerprint);
  json["training_data_files"] = tracker.training.data_files;
  json["training_expressions"] = tracker.training_expressions.cols();
  return json;
}

void PrintDescription(const nlohmann::json& d) {
  const bool gombf = d["regressor"] == "gombf";
  fmt::print("file:            {} ({:.1f} MB)\n", d["file"].get<std::string>(), d["bytes"].get<double>() / 1e6);
  fmt::print("face model:      {} ({} expressions)\n", d["model_fingerprint"].get<std::string>(),
             d["expressions"].get<int>());
  if (gombf)
    fmt::print("regressor:       GoMBF, 4 × {} ferns of depth {} per stage, shrinkage {}, {} leaves\n",
               d["ferns_per_modality"].get<int>(), d["fern_depth"].get<int>(), d["shrinkage"].get<double>(),
               d["leaf_precision"].get<std::string>());
  else
    fmt::print("regressor:       ESR, {} ferns of depth {} per stage, shrinkage {}, {} leaves\n",
               d["ferns_per_stage"].get<int>(), d["fern_depth"].get<int>(), d["shrinkage"].get<double>(),
               d["leaf_precision"].get<std::string>());
  fmt::print("stages:          {} of {} planned{}\n", d["stages_trained"].get<int>(), d["stages_planned"].get<int>(),
             d["complete"].get<bool>() ? "" : " (a checkpoint: continue with gombf train --resume)");
  if (gombf && !d["global_refit"].get<bool>()) {
    fmt::print("ridge λ:         none (no global re-fit)\n");
  } else if (gombf) {
    const auto candidates = d["ridge_lambda_candidates"].get<std::vector<double>>();
    const auto per_stage = d["ridge_lambda_per_stage"].get<std::vector<double>>();
    const double lambda_d = d["displacement_ridge_lambda"].get<double>();
    if (candidates.empty())
      fmt::print("ridge λ:         {}{} (relative to N / 2^F)\n", d["ridge_lambda"].get<double>(),
                 lambda_d > 0 ? fmt::format(", D's own {}", lambda_d) : "");
    else
      fmt::print("ridge λ:         chosen per stage on validation data from {}: {}\n", fmt::join(candidates, ", "),
                 fmt::join(per_stage, ", "));
  }
  fmt::print("features:        {} per stage, within {} outer-eye distances of a landmark\n",
             d["features_per_stage"].get<int>(), d["feature_radius"].get<double>());
  const auto starts = d["starts_per_image"].get<std::vector<int>>();
  fmt::print(
      "training pairs:  {} expression + {} rotation + {} translation starts per image; σθ {}°, σt {} cm, "
      "depth σ {}; seed {}\n",
      starts[0], starts[1], starts[2], d["rotation_sigma_deg"].get<double>(), d["translation_sigma_cm"].get<double>(),
      d["translation_depth_sigma_fraction"].get<double>(), d["seed"].get<uint64_t>());
  fmt::print("training data:   {} images (fingerprint {}) from {}\n", d["training_images"].get<int>(),
             d["training_data_fingerprint"].get<std::string>(),
             fmt::join(d["training_data_files"].get<std::vector<std::string>>(), ", "));
  fmt::print("expression set:  {} training expressions (the L-nearest starts)\n", d["training_expressions"].get<int>());
}

const CommandRegistration registration(56, [](CLI::App& app) {
  auto args = std::make_shared<TrackerInfoArgs>();
  CLI::App* info =
      app.add_subcommand("tracker-info", "Print what a .gmbf tracker holds (configuration, λ per stage, data)");
  info->add_option("tracker", args->tracker, "A .gmbf tracker (or checkpoint)")->required();
  info->add_option("--json", args->json, "Also write the description as JSON to this file");
  info->callback([args] {
    if (!args->json.empty()) CheckOutputFile(args->json, "--json", {args->tracker});
    const TrainedTracker tracker = ReadTrackerFile(args->tracker);
    const nlohmann::json description = Describe(args->tracker, tracker);
    PrintDescription(description);
    if (!args->json.empty()) WriteTextFileAtomically(args->json, description.dump(2) + "\n");
  });
});

}  // namespace

}  // namespace gombf::cli
