// Per-frame cost of the cascade: feature extraction, landmark projection, one start through T stages,
// and the tracker's frame (L = 20 starts averaged). Uses the face model in $GOMBF_MODEL (e.g. the
// imported ICT model: 53 expressions, P = 195) and otherwise the procedural stand-in (P = 146). The
// tracker is trained at the paper's sizes (T = 10, K = 80 per modality or 320, F = 5, M = 600) on a small
// procedural 640×480 set: its accuracy is irrelevant here, its shape is what costs time. With
// $GOMBF_TRACKER (a .gmbf trained with that model) the real tracker is timed instead, and with
// $GOMBF_ESR_TRACKER a real ESR tracker for the ESR benchmarks (without it they are skipped then).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>

#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "gombf/regression/cascade_sizes.h"
#include "gombf/regression/cascade_trainer.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/training_pairs.h"

namespace gombf {
namespace {

struct BenchSetup {
  FaceModel model;
  std::unique_ptr<LandmarkBasis> basis;
  testing::ProceduralSet data;
  TrainedTracker gombf, esr;
  bool has_esr = true;
};

// One stage trained at the paper's sizes, then used for all T = 10 stages (each with its own feature
// points): the per-frame cost depends on the sizes only, and training ten GoMBF stages (one ridge
// solve over 320 × 32 leaves each) would make the setup take minutes.
TrainedTracker TrainSmall(const BenchSetup& setup, RegressorKind kind) {
  CascadeTrainerOptions trainer;
  // The sizes as one table in two lines.
  // clang-format off
  trainer.cascade = CascadeWithSizes(
      {.stages = 1, .ferns_per_modality = 80, .ferns = 320, .depth = 5, .features = 600,
       .expression_starts = 6, .rotation_starts = 3, .translation_starts = 3}, kind);
  // clang-format on
  const LabelledImages images{&setup.data.set, setup.data.grey};
  TrainedTracker tracker = TrainCascade(setup.model, images, nullptr, trainer);
  CascadeOptions options = tracker.cascade.options();
  options.stages = 10;
  CascadeRegressor cascade(options, tracker.cascade.reference(), tracker.cascade.num_expressions());
  for (int s = 0; s < options.stages; ++s)
    cascade.AddStage(
        {ShapeIndexedFeatures::Sample(cascade.reference(), options.num_features, options.feature_radius, s),
         tracker.cascade.stages()[0].regressor});
  tracker.cascade = std::move(cascade);
  tracker.training.stages_planned = options.stages;
  tracker.training.stage_ridge_lambdas.assign(options.stages, tracker.training.stage_ridge_lambdas.front());
  return tracker;
}

const BenchSetup& Setup() {
  static const std::unique_ptr<BenchSetup> setup = [] {
    auto s = std::make_unique<BenchSetup>();
    const char* env = std::getenv("GOMBF_MODEL");
    s->model = env && *env ? ReadFaceModel(env) : testing::ProceduralFaceModel();
    s->basis = std::make_unique<LandmarkBasis>(s->model);
    s->data = testing::MakeProceduralSet(s->model, 40, 9, 640, 480, "bench");
    const char* tracker = std::getenv("GOMBF_TRACKER");
    if (tracker && *tracker) {
      s->gombf = ReadTrackerFile(tracker, s->model);
      const char* esr = std::getenv("GOMBF_ESR_TRACKER");
      s->has_esr = esr && *esr;
      if (s->has_esr) s->esr = ReadTrackerFile(esr, s->model);
    } else {
      s->gombf = TrainSmall(*s, RegressorKind::kGombf);
      s->esr = TrainSmall(*s, RegressorKind::kEsr);
    }
    return s;
  }();
  return *setup;
}

void BM_FeatureExtraction600(benchmark::State& state) {
  const BenchSetup& s = Setup();
  const auto& features = s.gombf.cascade.stages()[0].features;
  const Landmarks2D& landmarks = s.data.set.samples[0].landmarks_px;
  std::vector<uint8_t> pixels(features.size());
  for (auto _ : state) {
    features.Extract(s.data.grey[0], landmarks, pixels.data());
    benchmark::DoNotOptimize(pixels.data());
  }
  state.counters["points"] = features.size();
}
BENCHMARK(BM_FeatureExtraction600);

void BM_CurrentLandmarks(benchmark::State& state) {
  const BenchSetup& s = Setup();
  const TrainingSample& sample = s.data.set.samples[0];
  const PersonalizedLandmarkBasis personal(*s.basis, sample.identity);
  const PinholeCamera camera = sample.camera;
  const Eigen::VectorXd motion = TruthMotion(sample).flat();
  CascadeRegressor::Workspace workspace;
  for (auto _ : state) {
    Landmarks2D landmarks = s.gombf.cascade.CurrentLandmarks(personal, camera, motion, workspace);
    benchmark::DoNotOptimize(landmarks.data());
  }
  state.counters["basis_points"] = s.basis->num_points();
  state.counters["expressions"] = s.basis->num_expressions();
}
BENCHMARK(BM_CurrentLandmarks);

// One frame as the tracker runs it: L starts (training expressions as in IV.C.2), T stages each.
void PredictFrame(benchmark::State& state, const TrainedTracker& tracker) {
  const BenchSetup& s = Setup();
  const int starts_count = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const TrainingSample& sample = s.data.set.samples[1];
  const PersonalizedLandmarkBasis personal(*s.basis, sample.identity);
  const PinholeCamera camera = sample.camera;
  std::vector<MotionVector> starts;
  for (int k = 0; k < starts_count; ++k) {
    MotionVector start = TruthMotion(sample);
    start.displacement_px().setZero();
    start.expression() = tracker.training_expressions.col(k % tracker.training_expressions.cols());
    starts.push_back(start);
  }
  CascadeRegressor::Workspace workspace;
  LandmarkSelection selection{};
  for (auto _ : state) {
    MotionVector result =
        tracker.cascade.PredictMany(s.data.grey[1], personal, camera, starts, &selection, &workspace, nullptr, threads);
    benchmark::DoNotOptimize(result.flat().data());
  }
  state.counters["P"] = tracker.cascade.layout().size();
  state.counters["stages"] = tracker.cascade.num_stages();
}

void BM_PredictFrameGombf(benchmark::State& state) { PredictFrame(state, Setup().gombf); }
void BM_PredictFrameEsr(benchmark::State& state) {
  if (!Setup().has_esr) {
    state.SkipWithError("GOMBF_TRACKER is set: set GOMBF_ESR_TRACKER to an ESR tracker too");
    return;
  }
  PredictFrame(state, Setup().esr);
}
BENCHMARK(BM_PredictFrameGombf)->Args({1, 1})->Args({20, 1})->Args({20, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PredictFrameEsr)->Args({1, 1})->Args({20, 1})->Args({20, 2})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gombf
