// `gombf experiment gombf-vs-esr` (experiments.h, paper Figs. 4–5 and its training time): GoMBF (4 × K
// ferns) vs ESR (4K ferns) on the same real labels: per-stage training and validation error, training
// time per stage, tracking error on the test videos, prediction time per frame.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>

#include "gombf/core/markdown_table.h"
#include "gombf/evaluation/detail/experiment_preparation.h"
#include "gombf/evaluation/detail/experiment_scores.h"
#include "gombf/evaluation/plots.h"

namespace gombf::detail {

namespace fs = std::filesystem;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

std::string RunGombfVsEsr(ExperimentContext& ctx) {
  const ExperimentSizes& s = ctx.sizes;
  const CascadeOptions gombf_options = BaseCascade(ctx, RegressorKind::kGombf);
  const CascadeOptions esr_options = BaseCascade(ctx, RegressorKind::kEsr);
  spdlog::info("experiment gombf-vs-esr: training GoMBF (4 × {} ferns) and ESR ({} ferns)", s.ferns_per_modality,
               4 * s.ferns_per_modality);
  const TrainingRun gombf = TrainModel(ctx, "gombf", {ctx.real_labels}, gombf_options, s.train_images);
  const TrainingRun esr = TrainModel(ctx, "esr", {ctx.real_labels}, esr_options, s.train_images);
  spdlog::info("experiment gombf-vs-esr: tracking {} test videos", ctx.test_videos.size());
  std::vector<ModelScore> scores = {
      ScoreTrainingRun(ctx, gombf, fmt::format("GoMBF 4x{}", s.ferns_per_modality), s.tracker_starts),
      ScoreTrainingRun(ctx, esr, fmt::format("ESR {}", 4 * s.ferns_per_modality), s.tracker_starts)};
  const fs::path out = ctx.options.out;
  std::string report = ReportHeader(ctx, "GoMBF-Cascade vs ESR (paper Figs. 4–5, training time)");

  // Convergence.
  std::vector<PlotSeries> series;
  for (const TrainingRun* run : {&gombf, &esr}) {
    PlotSeries train{run->name + " training", {}, {}}, validation{run->name + " validation", {}, {}};
    for (const StageLog& log : run->logs) {
      train.x.push_back(log.stage);
      train.y.push_back(log.training.landmark_error_mean);
      if (log.validation) {
        validation.x.push_back(log.stage);
        validation.y.push_back(log.validation->landmark_error_mean);
      }
    }
    series.push_back(train);
    if (!validation.x.empty()) series.push_back(validation);
  }
  PlotConvergence(out / "convergence.png", series, "training convergence (paper Fig. 5)",
                  "landmark error (mean, / outer-eye distance)");
  report += "## Convergence per stage (paper Fig. 5)\n\n";
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < gombf.logs.size() && i < esr.logs.size(); ++i) {
    const StageLog& g = gombf.logs[i];
    const StageLog& e = esr.logs[i];
    rows.push_back({std::to_string(g.stage), FormatValue(g.training.landmark_error_mean),
                    FormatValue(e.training.landmark_error_mean),
                    g.validation ? FormatValue(g.validation->landmark_error_mean) : "–",
                    e.validation ? FormatValue(e.validation->landmark_error_mean) : "–",
                    FormatValue(g.training.rmse[1], 2), FormatValue(e.training.rmse[1], 2),
                    g.seconds_regressor > 0 ? FormatValue(g.seconds_regressor, 1) : "–",
                    e.seconds_regressor > 0 ? FormatValue(e.seconds_regressor, 1) : "–"});
  }
  report += MarkdownTable({"stage", "GoMBF train", "ESR train", "GoMBF validation", "ESR validation",
                           "GoMBF θ RMSE (°)", "ESR θ RMSE (°)", "GoMBF regressor s", "ESR regressor s"},
                          rows);
  report += "\n![convergence](convergence.png)\n\n";

  // Training time.
  double gombf_stage_seconds = 0, esr_stage_seconds = 0;
  int trained_stages = 0;
  for (const StageLog& log : gombf.logs)
    if (log.stage > 0) gombf_stage_seconds += log.seconds_regressor, ++trained_stages;
  for (const StageLog& log : esr.logs)
    if (log.stage > 0) esr_stage_seconds += log.seconds_regressor;
  const double gombf_per_stage = trained_stages ? gombf_stage_seconds / trained_stages : kNan;
  const double esr_per_stage = trained_stages ? esr_stage_seconds / trained_stages : kNan;
  report += "## Training time\n\n";
  report += MarkdownTable(
      {"model", "regressor s per stage (mean)", "whole training s", "training images"},
      {{"GoMBF", FormatValue(gombf_per_stage, 1), FormatValue(gombf.seconds, 0), std::to_string(gombf.training_images)},
       {"ESR", FormatValue(esr_per_stage, 1), FormatValue(esr.seconds, 0), std::to_string(esr.training_images)}});
  const double saving = 1.0 - gombf_per_stage / esr_per_stage;
  report += fmt::format(
      "\nGoMBF's stage regressor took {:.0f}% {} time than ESR's (the paper: 1,228 s vs 3,532 s per "
      "stage, 65.2% less, from training the four modules in parallel).\n\n",
      std::abs(100 * saving), saving >= 0 ? "less" : "more");

  // Tracking.
  report += "## Tracking (paper Fig. 4)\n\n" + ScoresTable(scores, true) + "\n" + PerVideoTable(scores) + "\n" +
            ScorePlots(out, scores, "GoMBF vs ESR");

  // Verdict.
  int gombf_better_videos = 0;
  for (size_t v = 0; v < scores[0].videos.size(); ++v)
    if (scores[0].videos[v].stats.auc > scores[1].videos[v].stats.auc) ++gombf_better_videos;
  const double g_val = scores[0].validation_error, e_val = scores[1].validation_error;
  int faster_stages = 0, compared_stages = 0;
  for (size_t i = 1; i < gombf.logs.size() && i < esr.logs.size(); ++i) {
    ++compared_stages;
    if (gombf.logs[i].training.landmark_error_mean < esr.logs[i].training.landmark_error_mean) ++faster_stages;
  }
  report += "## Paper vs this reproduction\n\n";
  report += fmt::format(
      "- Paper: GoMBF-Cascade has a lower 2D landmark error than ESR on most of the 20 300VW videos (Fig. 4). Here: "
      "GoMBF has the higher AUC on {} of {} test videos; overall mean error {} vs {}, AUC {} vs {}, failure share {} "
      "vs "
      "{}. **{}**\n",
      gombf_better_videos, scores[0].videos.size(), FormatValue(scores[0].stats.mean),
      FormatValue(scores[1].stats.mean), FormatValue(scores[0].stats.auc, 3), FormatValue(scores[1].stats.auc, 3),
      FormatValue(scores[0].stats.failure_share, 3), FormatValue(scores[1].stats.failure_share, 3),
      2 * gombf_better_videos > static_cast<int>(scores[0].videos.size()) ? "Agrees." : "Does not agree.");
  report += fmt::format(
      "- Paper: GoMBF converges faster in training (Fig. 5, training error). Here: GoMBF's training error is lower "
      "after {} of {} stages; final validation error (afw stills) {} vs {}. **{}**\n",
      faster_stages, compared_stages, FormatValue(g_val), FormatValue(e_val),
      2 * faster_stages > compared_stages
          ? (g_val <= e_val ? "Agrees."
                            : "Agrees on the training error, but GoMBF's validation error is higher: it over-fits.")
          : "Does not agree.");
  report +=
      fmt::format("- Paper: a GoMBF stage trains in 65.2% less time than an ESR stage. Here: {:.0f}% {}. **{}**\n",
                  std::abs(100 * saving), saving >= 0 ? "less" : "more",
                  saving > 0.3 ? "Agrees." : (saving > 0 ? "Agrees in direction, smaller saving." : "Does not agree."));
  report += fmt::format(
      "- Prediction time per frame (L = {} starts, both trackers): GoMBF {} ms, ESR {} ms (same number of ferns in "
      "total, so the same leaf reads; the paper reports 30 fps for the whole system on a quad-core laptop).\n",
      s.tracker_starts, FormatValue(scores[0].ms_per_frame, 2), FormatValue(scores[1].ms_per_frame, 2));
  return report;
}

}  // namespace gombf::detail
