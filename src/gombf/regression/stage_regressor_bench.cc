// StageRegressor costs at the tracker's per-stage size (K = 320 ferns, F = 5, P = 195, M = 600):
//  - BM_StagePredictAdd/<precision>: one sample's prediction, with the RMSE each leaf precision costs
//    against float32 on held-out samples (counter rmse_vs_float32, in target units);
//  - BM_StagePredictAddBatch20/<precision>: the tracker's L = 20 starts of one frame at one stage — 20
//    rows differing by a little noise, as starts near one face do — in one PredictAddBatch; counter
//    one_at_a_time_us: the same rows through PredictAdd one by one, timed in the same run;
//  - BM_StageTrain/<kind>: one stage's training on a small synthetic problem (GoMBF 4 × 20 ferns vs ESR
//    80), for the relative cost. The paper-scale training run is `gombf bench stage`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <memory>

#include "gombf/regression/stage_regressor.h"
#include "gombf/regression/synthetic_fern_problem.h"

namespace gombf {
namespace {

struct PredictionFixture {
  SyntheticFernProblem test;
  StageRegressor float_stage;
};

// Trained once per process: ESR with K = 320 has the prediction cost of any K = 320 stage (the leaf
// table has the same shape) without the ridge system's setup time.
const PredictionFixture& Fixture() {
  static const std::unique_ptr<PredictionFixture> fixture = [] {
    auto f = std::make_unique<PredictionFixture>();
    SyntheticFernProblemOptions options;
    options.samples = 6000;
    options.features = 600;
    options.num_expressions = 53;
    const SyntheticFernProblem train = MakeSyntheticFernProblem(options);
    options.samples = 1000;
    options.sample_seed = 77;
    f->test = MakeSyntheticFernProblem(options);
    StageOptions stage_options;
    stage_options.kind = RegressorKind::kEsr;
    stage_options.ferns = 320;
    stage_options.depth = 5;
    stage_options.shrinkage = 50;
    stage_options.leaf_precision = LeafPrecision::kFloat32;
    f->float_stage = StageRegressor::Train(train.pixels, train.targets, train.layout, stage_options, 1);
    return f;
  }();
  return *fixture;
}

void BM_StagePredictAdd(benchmark::State& state) {
  const PredictionFixture& f = Fixture();
  const auto precision = static_cast<LeafPrecision>(state.range(0));
  const StageRegressor stage = f.float_stage.WithLeafPrecision(precision);
  const Eigen::MatrixXf reference = f.float_stage.PredictAll(f.test.pixels, 1);
  const Eigen::MatrixXf predicted = stage.PredictAll(f.test.pixels, 1);
  std::vector<float> delta(stage.output_size());
  int n = 0;
  for (auto _ : state) {
    stage.PredictAdd(f.test.pixels.row(n), delta.data());
    benchmark::DoNotOptimize(delta.data());
    benchmark::ClobberMemory();
    n = (n + 1) % f.test.pixels.num_samples;
  }
  state.SetLabel(std::string(LeafPrecisionName(precision)));
  state.counters["rmse_vs_float32"] =
      std::sqrt((predicted - reference).cast<double>().squaredNorm() / static_cast<double>(reference.size()));
  state.counters["leaf_bytes_per_prediction"] = static_cast<double>(stage.num_ferns()) * stage.output_size() *
                                                (precision == LeafPrecision::kFloat32 ? 4
                                                 : precision == LeafPrecision::kInt16 ? 2
                                                                                      : 1);
}
BENCHMARK(BM_StagePredictAdd)
    ->Arg(static_cast<int>(LeafPrecision::kFloat32))
    ->Arg(static_cast<int>(LeafPrecision::kInt16))
    ->Arg(static_cast<int>(LeafPrecision::kInt8));

void BM_StagePredictAddBatch20(benchmark::State& state) {
  constexpr int kStarts = 20, kBatches = 50;
  const PredictionFixture& f = Fixture();
  const auto precision = static_cast<LeafPrecision>(state.range(0));
  const StageRegressor stage = f.float_stage.WithLeafPrecision(precision);
  const int M = f.test.pixels.num_features, P = stage.output_size();
  std::vector<uint8_t> rows(static_cast<size_t>(kBatches) * kStarts * M);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> noise(-3, 3);
  for (int b = 0; b < kBatches; ++b)
    for (int k = 0; k < kStarts; ++k)
      for (int m = 0; m < M; ++m)
        rows[(static_cast<size_t>(b) * kStarts + k) * M + m] =
            static_cast<uint8_t>(std::clamp(int{f.test.pixels.row(b)[m]} + noise(rng), 0, 255));
  std::vector<float> delta(static_cast<size_t>(kStarts) * P);
  StageRegressor::PredictionScratch scratch;
  int b = 0;
  for (auto _ : state) {
    stage.PredictAddBatch(rows.data() + static_cast<size_t>(b) * kStarts * M, kStarts, delta.data(), scratch);
    benchmark::DoNotOptimize(delta.data());
    benchmark::ClobberMemory();
    b = (b + 1) % kBatches;
  }
  state.SetItemsProcessed(state.iterations() * kStarts);
  // The same rows one at a time, for the ratio.
  const auto start = std::chrono::steady_clock::now();
  constexpr int kRounds = 20;
  for (int round = 0; round < kRounds; ++round)
    for (int r = 0; r < kBatches * kStarts; ++r) {
      stage.PredictAdd(rows.data() + static_cast<size_t>(r) * M, delta.data() + static_cast<size_t>(r % kStarts) * P);
      benchmark::DoNotOptimize(delta.data());
    }
  state.counters["one_at_a_time_us"] =
      1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / (kRounds * kBatches);
  state.SetLabel(std::string(LeafPrecisionName(precision)));
}
BENCHMARK(BM_StagePredictAddBatch20)
    ->Arg(static_cast<int>(LeafPrecision::kFloat32))
    ->Arg(static_cast<int>(LeafPrecision::kInt16))
    ->Arg(static_cast<int>(LeafPrecision::kInt8))
    ->Unit(benchmark::kMicrosecond);

void BM_StageTrain(benchmark::State& state) {
  static const SyntheticFernProblem problem = [] {
    SyntheticFernProblemOptions options;
    options.samples = 20000;
    options.features = 200;
    options.num_expressions = 53;
    return MakeSyntheticFernProblem(options);
  }();
  StageOptions options;
  options.kind = state.range(0) == 0 ? RegressorKind::kGombf : RegressorKind::kEsr;
  options.ferns_per_modality = 20;
  options.ferns = 80;
  options.depth = 5;
  options.shrinkage = 100;
  StageTrainingReport report;
  for (auto _ : state) {
    const StageRegressor stage =
        StageRegressor::Train(problem.pixels, problem.targets, problem.layout, options, 1, &report);
    benchmark::DoNotOptimize(stage.num_ferns());
  }
  state.SetLabel(std::string(RegressorKindName(options.kind)));
  state.counters["training_rmse"] = report.training_rmse;
  state.counters["seconds_global"] = report.seconds_global;
}
BENCHMARK(BM_StageTrain)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace gombf
