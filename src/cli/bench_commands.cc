// `gombf bench stage`: one cascade stage's training and prediction cost at the paper's scale, on the
// synthetic stage problem of regression/synthetic_fern_problem.h (GoMBF and ESR in the same run, so
// their ratio survives a busy machine).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "cli/cascade_options.h"
#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/list_options.h"
#include "gombf/core/cpu_time.h"
#include "gombf/core/error.h"
#include "gombf/core/stopwatch.h"
#include "gombf/core/thread_count.h"
#include "gombf/regression/stage_regressor.h"
#include "gombf/regression/synthetic_fern_problem.h"

namespace gombf::cli {

namespace {

struct StageBenchOptions {
  int samples = 297000;  // 6,461 images × 46 starts
  int test_samples = 2000;
  int features = 600;
  int num_expressions = 53;
  // The stage trained, once per kind (--depth, --ferns, --ferns-per-modality, --shrinkage, --ridge-lambda).
  StageOptions stage = [] {
    StageOptions options;
    options.leaf_precision = LeafPrecision::kFloat32;
    return options;
  }();
  std::string lambda_candidates;  // GoMBF chooses among these on a validation problem when given
  int repeats = 1;
  int threads = 0;
  // ESR's stage on its own thread count (−1: --threads); 1 is the paper's setting, a sequential ESR
  // against GoMBF's modules in parallel.
  int esr_threads = -1;
  std::string kinds = "gombf,esr";
  int predict_rounds = 20;
};

// Per-modality RMSE / RMS(target) on a sample set, and the plain RMSE over all outputs.
struct HeldOutError {
  std::array<double, 4> relative{};
  double rmse = 0;
};
HeldOutError Evaluate(const Eigen::MatrixXf& predictions, const SyntheticFernProblem& problem) {
  HeldOutError error;
  const Eigen::MatrixXd residual = (problem.targets - predictions).cast<double>();
  error.rmse = std::sqrt(residual.squaredNorm() / residual.size());
  for (Modality m : kAllModalities) {
    const int first = problem.layout.offset(m), count = problem.layout.length(m);
    error.relative[static_cast<int>(m)] =
        std::sqrt(residual.middleCols(first, count).squaredNorm() /
                  problem.targets.middleCols(first, count).cast<double>().squaredNorm());
  }
  return error;
}

// Median single-thread time of one PredictAdd (wall and thread CPU µs), over `rounds` passes over the
// held-out samples.
std::pair<double, double> MicrosecondsPerPrediction(const StageRegressor& stage, const FeatureMatrix& pixels,
                                                    int rounds) {
  std::vector<float> delta(stage.output_size());
  std::vector<double> wall, cpu;
  float sink = 0;
  for (int r = 0; r < rounds; ++r) {
    const Stopwatch clock;
    const double cpu_start = ThreadCpuSeconds();
    for (int n = 0; n < pixels.num_samples; ++n) {
      std::fill(delta.begin(), delta.end(), 0.f);
      stage.PredictAdd(pixels.row(n), delta.data());
      sink += delta[n % delta.size()];
    }
    cpu.push_back((ThreadCpuSeconds() - cpu_start) * 1e6 / pixels.num_samples);
    wall.push_back(clock.WallSeconds() * 1e6 / pixels.num_samples);
  }
  if (!std::isfinite(sink)) fmt::print("(non-finite prediction)\n");
  std::sort(wall.begin(), wall.end());
  std::sort(cpu.begin(), cpu.end());
  return {wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

void RunStageBench(const StageBenchOptions& o) {
  GOMBF_CHECK(o.repeats >= 1 && o.predict_rounds >= 1, "bench stage: --repeats and --predict-rounds must be >= 1");
  std::vector<RegressorKind> kinds;
  for (const std::string& kind : SplitCommaList(o.kinds)) kinds.push_back(ParseRegressorKind(kind));
  GOMBF_CHECK(!kinds.empty(), "bench stage: --kinds names no regressor (gombf, esr)");
  SyntheticFernProblemOptions problem_options;
  problem_options.samples = o.samples;
  problem_options.features = o.features;
  problem_options.num_expressions = o.num_expressions;
  problem_options.threads = o.threads;
  Stopwatch clock;
  const SyntheticFernProblem train = MakeSyntheticFernProblem(problem_options);
  problem_options.samples = o.test_samples;
  problem_options.sample_seed = 1000;
  const SyntheticFernProblem test = MakeSyntheticFernProblem(problem_options);
  fmt::print("synthetic stage problem: N = {} (+{} held out), M = {}, P = {}, F = {}; generated in {:.1f} s\n",
             o.samples, o.test_samples, o.features, train.layout.size(), o.stage.depth, clock.WallSeconds());
  const std::vector<double> candidates =
      o.lambda_candidates.empty() ? std::vector<double>()
                                  : ParsePositiveNumbers(o.lambda_candidates, "bench stage: --lambda-candidates");
  // The validation problem λ is chosen on: as many samples as the held-out set, another seed.
  SyntheticFernProblem validation;
  if (!candidates.empty()) {
    problem_options.sample_seed = 2000;
    validation = MakeSyntheticFernProblem(problem_options);
  }
  const StageValidation stage_validation{&validation.pixels, &validation.targets};

  std::vector<std::vector<double>> seconds(kinds.size()), cpu_seconds(kinds.size());
  std::vector<StageRegressor> stages(kinds.size());
  for (int r = 0; r < o.repeats; ++r) {
    for (size_t i = 0; i < kinds.size(); ++i) {
      StageOptions options = o.stage;
      options.kind = kinds[i];
      if (kinds[i] == RegressorKind::kGombf) options.ridge_lambda_candidates = candidates;
      options.threads = kinds[i] == RegressorKind::kEsr && o.esr_threads >= 0 ? o.esr_threads : o.threads;
      StageTrainingReport report;
      clock.Restart();
      const double cpu_start = ProcessCpuSeconds();
      stages[i] = StageRegressor::Train(train.pixels, train.targets, train.layout, options, 1, &report,
                                        options.ridge_lambda_candidates.empty() ? nullptr : &stage_validation);
      const double total = clock.WallSeconds();
      const double cpu = ProcessCpuSeconds() - cpu_start;
      cpu_seconds[i].push_back(cpu);
      seconds[i].push_back(total);
      const HeldOutError held_out = Evaluate(stages[i].PredictAll(test.pixels, o.threads), test);
      fmt::print(
          "[{}] {} K = {}, {}: train {:.1f} s wall, {:.1f} s CPU (statistics {:.1f}, ferns {:.1f}, global {:.1f}, "
          "report "
          "{:.1f}); "
          "training RMSE {:.4f} before global, {:.4f} after; held-out RMSE {:.4f}, relative δ {:.3f} θ {:.3f} "
          "t {:.3f} D {:.3f}\n",
          r + 1, RegressorKindName(kinds[i]), options.total_ferns(),
          fmt::format("{} thread(s)", ResolveThreadCount(options.threads)), total, cpu, report.seconds_statistics,
          report.seconds_ferns, report.seconds_global,
          total - report.seconds_statistics - report.seconds_ferns - report.seconds_global,
          report.training_rmse_before_global, report.training_rmse, held_out.rmse, held_out.relative[0],
          held_out.relative[1], held_out.relative[2], held_out.relative[3]);
      if (!options.ridge_lambda_candidates.empty())
        fmt::print("    λ chosen on {} validation samples: {} (validation error per candidate {}: {:.4f})\n",
                   validation.pixels.num_samples, report.ridge_lambda, fmt::join(candidates, ", "),
                   fmt::join(report.validation_error_per_lambda, ", "));
      std::fflush(stdout);
    }
  }
  for (size_t i = 0; i < kinds.size(); ++i) {
    std::vector<double> sorted = seconds[i];
    std::sort(sorted.begin(), sorted.end());
    fmt::print("{} stage training: best {:.1f} s, median {:.1f} s over {} run(s)\n", RegressorKindName(kinds[i]),
               sorted.front(), sorted[sorted.size() / 2], sorted.size());
  }
  if (kinds.size() == 2) {
    for (int r = 0; r < o.repeats; ++r)
      fmt::print("run {}: {}/{} training time ratio {:.3f} wall, {:.3f} CPU{}\n", r + 1, RegressorKindName(kinds[0]),
                 RegressorKindName(kinds[1]), seconds[0][r] / seconds[1][r], cpu_seconds[0][r] / cpu_seconds[1][r],
                 o.esr_threads >= 0 && ResolveThreadCount(o.esr_threads) != ResolveThreadCount(o.threads)
                     ? fmt::format(" (ESR on {} thread(s), --esr-threads)", ResolveThreadCount(o.esr_threads))
                     : std::string());
  }

  // Prediction: one sample, one core, each leaf precision; the accuracy quantisation costs on held-out samples.
  for (size_t i = 0; i < kinds.size(); ++i) {
    const Eigen::MatrixXf reference = stages[i].PredictAll(test.pixels, o.threads);
    for (LeafPrecision precision : {LeafPrecision::kFloat32, LeafPrecision::kInt16, LeafPrecision::kInt8}) {
      const StageRegressor stage = stages[i].WithLeafPrecision(precision);
      const Eigen::MatrixXf predictions = stage.PredictAll(test.pixels, o.threads);
      const double deviation = std::sqrt((predictions - reference).cast<double>().squaredNorm() / predictions.size());
      const HeldOutError held_out = Evaluate(predictions, test);
      const auto [us, cpu_us] = MicrosecondsPerPrediction(stage, test.pixels, o.predict_rounds);
      fmt::print(
          "{} {} leaves: {:.2f} µs wall, {:.2f} µs CPU per prediction (K = {}, P = {}); RMSE vs float32 {:.3g}; "
          "held-out RMSE {:.5f} "
          "(relative δ {:.4f} θ {:.4f} t {:.4f} D {:.4f})\n",
          RegressorKindName(kinds[i]), LeafPrecisionName(precision), us, cpu_us, stage.num_ferns(), stage.output_size(),
          deviation, held_out.rmse, held_out.relative[0], held_out.relative[1], held_out.relative[2],
          held_out.relative[3]);
    }
  }
}

const CommandRegistration registration(90, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "bench", "Benchmarks at the paper's scale");
  auto o = std::make_shared<StageBenchOptions>();
  CLI::App* stage = group->add_subcommand(
      "stage", "Train one GoMBF and one ESR stage on a synthetic problem of the paper's size; time prediction");
  stage->add_option("--samples", o->samples, "Training samples N (paper: 6,461 images × 46 = 297,000)")
      ->check(IntegerIn(1, 10000000));
  stage->add_option("--test-samples", o->test_samples, "Held-out samples for accuracy and prediction timing")
      ->check(IntegerIn(1, 1000000));
  stage->add_option("--features", o->features, "Pixels per sample M")->check(IntegerIn(2, 65535));
  stage->add_option("--expressions", o->num_expressions, "Expressions in P (P = expressions + 142)")
      ->check(IntegerIn(0, 1000));
  AddStageOptions(stage, o->stage);
  stage->add_option("--ferns", o->stage.ferns, "ESR ferns K")->check(IntegerIn(1, 10000));
  stage->add_option("--ferns-per-modality", o->stage.ferns_per_modality, "GoMBF ferns per modality")
      ->check(IntegerIn(1, 10000));
  stage->add_option("--ridge-lambda", o->stage.ridge_lambda, "GoMBF λ relative to N / 2^F")->check(PositiveUpTo(1e9));
  stage
      ->add_option("--lambda-candidates", o->lambda_candidates,
                   "GoMBF: choose λ among these (comma-separated) on a validation problem of --test-samples")
      ->check(NumberListIn(0, 1e9, true));
  stage->add_option("--kinds", o->kinds, "Comma-separated kinds to train: gombf, esr");
  stage->add_option("--repeats", o->repeats, "Training runs per kind (alternating)")->check(IntegerIn(1, 1000));
  stage->add_option("--predict-rounds", o->predict_rounds, "Timing passes over the held-out samples")
      ->check(IntegerIn(1, 100000));
  AddThreadsOption(stage, o->threads);
  stage
      ->add_option("--esr-threads", o->esr_threads,
                   "Threads for ESR's stage only (default: --threads; 1: the paper's sequential ESR)")
      ->check(IntegerIn(0, 256));
  stage->callback([o] { RunStageBench(*o); });
});

}  // namespace

}  // namespace gombf::cli
