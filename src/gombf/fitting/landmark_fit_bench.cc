// Cost of the Eq. 10 fit (fitting/landmark_fit.h) on one core: a full fit (α, δ, θ, t; 3 rounds) and a
// fit with α fixed (re-initialization of a known person), on a synthetic face turned 30°. Needs
// $GOMBF_MODEL (a .gfm file); without it the benchmarks are skipped with a message.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>

#include "gombf/core/random.h"
#include "gombf/fitting/landmark_fit.h"
#include "bench_model.h"

namespace gombf {
namespace {

struct FitBench {
  const FaceModel* model = nullptr;
  const LandmarkBasis* basis = nullptr;
  std::unique_ptr<LandmarkFitter> fitter;
  Eigen::VectorXd identity;
  Landmarks2D landmarks_px;
  PinholeCamera camera = PinholeCamera::Default(640, 480);
};

const FitBench* Bench(std::string& why) {
  static std::unique_ptr<FitBench> loaded;
  static bool tried = false;
  const testing::BenchModel* shared = testing::SharedBenchModel(why);
  if (!shared) return nullptr;
  if (!tried) {
    tried = true;
    auto bench = std::make_unique<FitBench>();
    bench->model = shared->model.get();
    bench->basis = shared->basis.get();
    bench->fitter = std::make_unique<LandmarkFitter>(*bench->model, *bench->basis);
    Rng rng(SeedForItem(3, 0));
    bench->identity.resize(bench->basis->num_identities());
    for (auto& a : bench->identity) a = 0.3 * StandardNormal(rng);
    MotionVector motion(bench->basis->num_expressions());
    motion.expression()[bench->model->ExpressionIndex("jawOpen") >= 0 ? bench->model->ExpressionIndex("jawOpen") : 0] =
        0.4;
    motion.rotation() << 0.5, 0.1, 0.05;
    motion.translation_cm() << 1, -1, 89;  // about 100 px between the outer eye corners
    const PersonalizedLandmarkBasis personalized(*bench->basis, bench->identity);
    LandmarkSelection selection = bench->basis->landmark_points();
    bench->landmarks_px = ProjectModelLandmarks(personalized, motion, bench->camera, &selection, true);
    loaded = std::move(bench);
  }
  return loaded.get();
}

void BM_LandmarkFit(benchmark::State& state) {
  std::string why;
  const FitBench* bench = Bench(why);
  if (!bench) {
    state.SkipWithError(why.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(bench->fitter->Fit(bench->landmarks_px, bench->camera));
}
BENCHMARK(BM_LandmarkFit)->Unit(benchmark::kMillisecond);

void BM_LandmarkFitWithIdentity(benchmark::State& state) {
  std::string why;
  const FitBench* bench = Bench(why);
  if (!bench) {
    state.SkipWithError(why.c_str());
    return;
  }
  for (auto _ : state)
    benchmark::DoNotOptimize(bench->fitter->FitWithIdentity(bench->landmarks_px, bench->camera, bench->identity));
}
BENCHMARK(BM_LandmarkFitWithIdentity)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gombf
