// `gombf experiment ablations` (experiments.h): L, T, K, M, λ, the global re-fit and the leaf
// quantisation, each varied around the default on the same train/test split.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <functional>

#include "gombf/core/markdown_table.h"
#include "gombf/evaluation/detail/experiment_preparation.h"
#include "gombf/evaluation/detail/experiment_scores.h"

namespace gombf::detail {

namespace fs = std::filesystem;

std::string RunAblations(ExperimentContext& ctx) {
  const ExperimentSizes& s = ctx.sizes;
  CascadeOptions base = BaseCascade(ctx, RegressorKind::kGombf);
  base.stage.leaf_precision = LeafPrecision::kFloat32;  // quantised variants are made from the exact leaves
  struct Row {
    std::string group, value;
    ModelScore score;
  };
  std::vector<Row> rows;
  spdlog::info("experiment ablations: base model");
  const TrainingRun base_run = TrainModel(ctx, "base", {ctx.real_labels}, base, s.train_images);
  const std::string base_id = TrackerId(ctx.options.out / "models" / "base.gmbf");
  const std::string base_name = fmt::format("T={} K={} M={} λ={} float32 L={}", s.stages, s.ferns_per_modality,
                                            s.features, base.stage.ridge_lambda, s.tracker_starts);
  const ModelScore base_score = ScoreTrainingRun(ctx, base_run, "base", s.tracker_starts);
  rows.push_back({"base", base_name, base_score});

  // L: tracking only.
  for (int L : {1, 5, 20}) {
    if (L == s.tracker_starts) continue;
    ModelScore score = ScoreTracker(ctx, fmt::format("L{}", L), base_run.tracker, base_id, L);
    score.validation_error = base_score.validation_error;
    rows.push_back({"L (starts)", std::to_string(L), score});
  }
  // T: the base cascade cut after fewer stages.
  std::vector<int> stage_counts;
  for (int t : {1, s.stages / 3, (2 * s.stages) / 3})
    if (t >= 1 && t < s.stages && std::find(stage_counts.begin(), stage_counts.end(), t) == stage_counts.end())
      stage_counts.push_back(t);
  for (int t : stage_counts) {
    const TrainedTracker truncated = TruncatedTracker(base_run.tracker, t);
    ModelScore score =
        ScoreTracker(ctx, fmt::format("T{}", t), truncated, base_id + fmt::format(" T{}", t), s.tracker_starts);
    const auto log =
        std::find_if(base_run.logs.begin(), base_run.logs.end(), [&](const StageLog& l) { return l.stage == t; });
    if (log != base_run.logs.end() && log->validation) score.validation_error = log->validation->landmark_error_mean;
    rows.push_back({"T (stages)", std::to_string(t), score});
  }
  // Leaf precision: conversions of the exact leaves.
  for (LeafPrecision precision : {LeafPrecision::kInt16, LeafPrecision::kInt8}) {
    const TrainedTracker quantised = TrackerWithLeafPrecision(base_run.tracker, precision);
    const std::string name(LeafPrecisionName(precision));
    ModelScore score = ScoreTracker(ctx, name, quantised, base_id + " " + name, s.tracker_starts);
    rows.push_back({"leaf precision", name, score});
  }
  // Re-trained variants.
  auto retrain = [&](const std::string& group, const std::string& value, const std::string& name,
                     const std::function<void(CascadeOptions&)>& change) {
    CascadeOptions options = base;
    change(options);
    const TrainingRun run = TrainModel(ctx, name, {ctx.real_labels}, options, s.train_images);
    rows.push_back({group, value, ScoreTrainingRun(ctx, run, name, s.tracker_starts)});
  };
  for (int k : {std::max(1, s.ferns_per_modality / 4), std::max(1, s.ferns_per_modality / 2)})
    if (k != s.ferns_per_modality)
      retrain("K (ferns per modality)", std::to_string(k), fmt::format("K{}", k),
              [k](CascadeOptions& o) { o.stage.ferns_per_modality = k; });
  for (int m : {std::max(20, s.features / 3), (3 * s.features) / 2})
    retrain("M (features)", std::to_string(m), fmt::format("M{}", m), [m](CascadeOptions& o) { o.num_features = m; });
  for (double lambda : {base.stage.ridge_lambda / 10, base.stage.ridge_lambda * 10})
    retrain("λ (ridge)", FormatValue(lambda, 2), fmt::format("lambda{}", lambda),
            [lambda](CascadeOptions& o) { o.stage.ridge_lambda = lambda; });
  retrain("global re-fit (Eq. 8)", "off", "no-refit", [](CascadeOptions& o) { o.stage.global_refit = false; });

  std::string report = ReportHeader(ctx, "ablations around the default");
  report += fmt::format(
      "Base: {} (leaves kept in float32 so that the int16/int8 rows are conversions of the same "
      "ferns). Each row changes one thing; L, T and the leaf precision re-use the base model, the "
      "others are re-trained with the same seed and data.\n\n",
      base_name);
  std::vector<std::vector<std::string>> table;
  for (const Row& row : rows)
    table.push_back({row.group, row.value, FormatValue(row.score.validation_error), FormatValue(row.score.stats.mean),
                     FormatValue(row.score.stats.median), FormatValue(row.score.stats.auc, 3),
                     FormatValue(row.score.stats.failure_share, 3), FormatValue(row.score.rotation_mean_deg, 2),
                     FormatValue(row.score.expression_mae, 4), FormatValue(row.score.ms_per_frame, 2),
                     FormatValue(row.score.training_seconds, 0)});
  report += MarkdownTable({"varied", "value", "validation error (afw stills)", "video mean error", "median", "AUC@0.08",
                           "failure share", "rotation err (°)", "expression MAE", "ms / frame", "training s"},
                          table);
  std::vector<ModelScore> scores;
  for (const Row& row : rows) {
    scores.push_back(row.score);
    scores.back().name = row.group == "base" ? "base" : row.group.substr(0, row.group.find(' ')) + "=" + row.value;
  }
  report += "\n" + ScorePlots(ctx.options.out, scores, "ablations");
  // What the paper says.
  auto find = [&](const std::string& group, const std::string& value) -> const ModelScore* {
    for (const Row& row : rows)
      if (row.group == group && row.value == value) return &row.score;
    return nullptr;
  };
  report += "## Paper vs this reproduction\n\n";
  report += "The paper fixes T = 10, F = 5, K = 4 × 80, M = 600, L = 20 without an ablation; what it implies:\n\n";
  if (const ModelScore* l1 = find("L (starts)", "1"))
    report += fmt::format("- Several starts (L = 20) make tracking robust: L = 1 AUC {} vs base {}. **{}**\n",
                          FormatValue(l1->stats.auc, 3), FormatValue(base_score.stats.auc, 3),
                          l1->stats.auc <= base_score.stats.auc ? "Agrees." : "Does not agree.");
  if (const ModelScore* refit = find("global re-fit (Eq. 8)", "off"))
    report += fmt::format(
        "- The global leaf re-fit (Eq. 8) is what makes GoMBF better than modular ferns alone: "
        "without it validation error {} vs {}, video AUC {} vs {}. **{}**\n",
        FormatValue(refit->validation_error), FormatValue(base_score.validation_error),
        FormatValue(refit->stats.auc, 3), FormatValue(base_score.stats.auc, 3),
        (refit->validation_error >= base_score.validation_error) == (refit->stats.auc <= base_score.stats.auc)
            ? (refit->stats.auc <= base_score.stats.auc ? "Agrees." : "Does not agree.")
            : "Partly: the two measures disagree.");
  if (const ModelScore* i8 = find("leaf precision", "int8"))
    report += fmt::format(
        "- Quantised leaves (not in the paper; docs/stage-regressor.md, leaf precision): int8 changes the "
        "video AUC from {} to {} at {} vs {} ms per frame.\n",
        FormatValue(base_score.stats.auc, 3), FormatValue(i8->stats.auc, 3), FormatValue(i8->ms_per_frame, 2),
        FormatValue(base_score.ms_per_frame, 2));
  return report;
}

}  // namespace gombf::detail
