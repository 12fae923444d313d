// `gombf experiment training-data` (experiments.h, paper Figs. 12–13): RealData, SynData1 (phong),
// SynData2 (ibl), SynData3 (transfer from the real labels), their unions, alone and mixed with the real
// data: per-video errors and CED curves on the same videos.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "gombf/core/markdown_table.h"
#include "gombf/evaluation/detail/experiment_preparation.h"
#include "gombf/evaluation/detail/experiment_scores.h"
#include "gombf/io/training_set.h"

namespace gombf::detail {

namespace fs = std::filesystem;

std::string RunTrainingData(ExperimentContext& ctx) {
  const ExperimentSizes& s = ctx.sizes;
  spdlog::info("experiment training-data: synthetic sets ({} images each)", s.syn_images);
  const fs::path syn1 = SyntheticSet(ctx, SynthStyle::kPhong);
  const fs::path syn2 = SyntheticSet(ctx, SynthStyle::kIbl);
  const fs::path syn3 = SyntheticSet(ctx, SynthStyle::kTransfer);
  struct Variant {
    std::string name;
    std::vector<fs::path> sets;
    bool real;
  };
  // Real labels are sub-sampled to train_images; synthetic sets are used whole.
  const std::vector<Variant> variants = {
      {"RealData", {}, true},
      {"SynData1", {syn1}, false},
      {"SynData2", {syn2}, false},
      {"SynData3", {syn3}, false},
      {"SynData1&2", {syn1, syn2}, false},
      {"SynData1&2&3", {syn1, syn2, syn3}, false},
      {"Real+SynData1", {syn1}, true},
      {"Real+SynData2", {syn2}, true},
      {"Real+SynData3", {syn3}, true},
      {"Real+SynData1&2&3", {syn1, syn2, syn3}, true},
  };
  // A subset of the real labels written once, so that "real" means the same images in every variant.
  const fs::path real_subset = ctx.options.out / "sets" / fmt::format("real-{}.gds", s.train_images);
  ctx.local.Run("real subset", fmt::format("{} {}", ctx.real_labels.string(), s.train_images), {real_subset}, [&] {
    TrainingSet set = ReadTrainingSet(ctx.real_labels);
    const size_t n = set.samples.size();
    if (static_cast<int>(n) > s.train_images) {
      std::vector<TrainingSample> subset;
      for (int i = 0; i < s.train_images; ++i) subset.push_back(set.samples[i * n / s.train_images]);
      set.samples = std::move(subset);
    }
    fs::create_directories(real_subset.parent_path());
    WriteTrainingSet(real_subset, set);
  });
  std::vector<ModelScore> scores;
  const CascadeOptions options = BaseCascade(ctx, RegressorKind::kGombf);
  for (const Variant& variant : variants) {
    std::vector<fs::path> sets = variant.sets;
    if (variant.real) sets.insert(sets.begin(), real_subset);
    std::string file_name = variant.name;
    std::replace(file_name.begin(), file_name.end(), '&', '_');
    std::replace(file_name.begin(), file_name.end(), '+', '-');
    const TrainingRun run = TrainModel(ctx, file_name, sets, options, 0);
    scores.push_back(ScoreTrainingRun(ctx, run, variant.name, s.tracker_starts));
    scores.back().name = fmt::format("{} ({})", variant.name, run.training_images);
  }
  std::string report = ReportHeader(ctx, "training data: real, synthetic and mixed (paper Figs. 12–13)");
  report +=
      "Sets: RealData = helen-train labels; SynData1 = `gombf synth images --style phong` (procedural skin, 72 "
      "Phong lights, noise background); SynData2 = `--style ibl` (SH lighting from the lighting prior, procedural "
      "backgrounds: no HDR photos here); SynData3 = `--style transfer` (the helen-train photos' faces moved to a "
      "new pose and expression, background warped). The number of training images is in brackets.\n\n";
  report += "## All models\n\n" + ScoresTable(scores, true) +
            "\n## Per video (mean error; lost frames in brackets)\n\n" + PerVideoTable(scores) + "\n" +
            ScorePlots(ctx.options.out, scores, "training data");

  // Fig. 12: synthetic alone vs real; Fig. 13: mixed vs real.
  auto auc = [&](size_t i) { return scores[i].stats.auc; };
  int synthetic_worse = 0;
  for (size_t i = 1; i <= 5; ++i) synthetic_worse += auc(i) < auc(0);
  int mixed_better_videos = 0, mixed_all_videos_better = 0;
  const size_t n_videos = scores[0].videos.size();
  for (size_t v = 0; v < n_videos; ++v) {
    bool any = false;
    for (size_t i = 6; i < scores.size(); ++i) any |= scores[i].videos[v].stats.mean < scores[0].videos[v].stats.mean;
    mixed_better_videos += any;
  }
  for (size_t i = 6; i < scores.size(); ++i) {
    bool all = true;
    for (size_t v = 0; v < n_videos; ++v) all &= scores[i].videos[v].stats.mean <= scores[0].videos[v].stats.mean;
    mixed_all_videos_better += all;
  }
  report += "## Paper vs this reproduction\n\n";
  report += fmt::format(
      "- Paper (Fig. 12): models trained on synthetic data alone track much worse than the RealData baseline. Here: {} "
      "of 5 synthetic-only models have a lower AUC than RealData ({}). **{}**\n",
      synthetic_worse, FormatValue(auc(0), 3), synthetic_worse >= 4 ? "Agrees." : "Does not agree.");
  report += fmt::format(
      "- Paper (Fig. 13): for most videos at least one mixed model beats the baseline, but none is as reliable on "
      "every "
      "video. Here: on {} of {} videos at least one mixed model has a lower mean error than RealData; {} of {} mixed "
      "models are at least as good on every video. **{}**\n",
      mixed_better_videos, n_videos, mixed_all_videos_better, scores.size() - 6,
      (2 * mixed_better_videos > static_cast<int>(n_videos) && mixed_all_videos_better == 0) ? "Agrees."
                                                                                             : "Does not fully agree.");
  report +=
      "- Note: the test videos here are afw pseudo-videos (real faces, synthetic motion) and synthetic "
      "ground-truth videos of the same renderer as SynData1/2, which favours the synthetic sets on the latter; "
      "the per-video table separates the two kinds.\n";
  return report;
}

}  // namespace gombf::detail
