// The per-frame landmark path against the full mesh: PersonalizedLandmarkBasis::Points + projection
// of the 68 landmarks with contour re-selection, versus FaceModel::Vertices. Needs $GOMBF_MODEL (a
// .gfm file); without it every benchmark here is skipped with a message.
#include <benchmark/benchmark.h>

#include <ctime>
#include <cstdlib>
#include <memory>

#include "gombf/core/cpu_time.h"
#include "gombf/core/random.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/projection/face_projection.h"
#include "bench_model.h"

namespace gombf {
namespace {

struct BasisBench {
  const FaceModel* model = nullptr;
  const LandmarkBasis* basis = nullptr;
  Eigen::VectorXd identity;
  Eigen::VectorXd expression;
};

// Loaded once; nullptr (with the reason in `why`) when $GOMBF_MODEL is unset or unreadable.
const BasisBench* Model(std::string& why) {
  static std::unique_ptr<BasisBench> loaded;
  const testing::BenchModel* shared = testing::SharedBenchModel(why);
  if (!shared) return nullptr;
  if (!loaded) {
    auto bench = std::make_unique<BasisBench>();
    bench->model = shared->model.get();
    bench->basis = shared->basis.get();
    Rng rng(SeedForItem(1, 0));
    bench->identity.resize(bench->model->num_identities());
    for (auto& a : bench->identity) a = StandardNormal(rng);
    bench->expression.resize(bench->model->num_expressions());
    for (auto& d : bench->expression) d = UniformDouble(rng, 0, 0.5);
    loaded = std::move(bench);
  }
  return loaded.get();
}

MotionVector TurnedMotion(const BasisBench& bench) {
  MotionVector motion(bench.model->num_expressions());
  motion.expression() = bench.expression;
  motion.rotation() = Eigen::Vector3d(0.5, 0.1, 0.05);
  motion.translation_cm() = Eigen::Vector3d(1, -2, 60);
  return motion;
}

// Mean CPU time of one FaceModel::Vertices call, measured once, for the ratio counters (CPU time, like
// the rates Google Benchmark derives, so a loaded machine does not skew the ratio).
double FullMeshMicroseconds(const BasisBench& bench) {
  static double microseconds = [&] {
    const Eigen::VectorXf identity = bench.identity.cast<float>(), expression = bench.expression.cast<float>();
    benchmark::DoNotOptimize(bench.model->Vertices(identity, expression));
    constexpr int kRuns = 50;
    const double start = ThreadCpuSeconds();
    for (int i = 0; i < kRuns; ++i) benchmark::DoNotOptimize(bench.model->Vertices(identity, expression));
    return (ThreadCpuSeconds() - start) * 1e6 / kRuns;
  }();
  return microseconds;
}

// Counters: the baseline's time and how many times faster this benchmark's iteration is
// (an iteration-invariant rate of the baseline's seconds is baseline time / iteration time).
void ReportRatio(benchmark::State& state, const BasisBench& bench) {
  const double full_mesh_us = FullMeshMicroseconds(bench);
  state.counters["full_mesh_us"] = full_mesh_us;
  state.counters["speedup_vs_full_mesh"] =
      benchmark::Counter(full_mesh_us * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

// Baseline: the whole mesh for (α, δ), 3V × (m_id + m_exp) multiply-adds.
void BM_FullMeshVertices(benchmark::State& state) {
  std::string why;
  const BasisBench* bench = Model(why);
  if (!bench) return state.SkipWithError(why.c_str());
  const Eigen::VectorXf identity = bench->identity.cast<float>(), expression = bench->expression.cast<float>();
  for (auto _ : state) benchmark::DoNotOptimize(bench->model->Vertices(identity, expression));
  state.counters["vertices"] = bench->model->num_vertices();
}
BENCHMARK(BM_FullMeshVertices)->Unit(benchmark::kMicrosecond);

// The sub-basis points for δ with the identity folded in (no allocation).
void BM_PersonalizedPoints(benchmark::State& state) {
  std::string why;
  const BasisBench* bench = Model(why);
  if (!bench) return state.SkipWithError(why.c_str());
  const PersonalizedLandmarkBasis personal(*bench->basis, bench->identity);
  Eigen::Matrix3Xd points;
  for (auto _ : state) {
    personal.Points(bench->expression, points);
    benchmark::DoNotOptimize(points.data());
  }
  state.counters["points"] = bench->basis->num_points();
  ReportRatio(state, *bench);
}
BENCHMARK(BM_PersonalizedPoints)->Unit(benchmark::kMicrosecond);

// The tracker's per-frame model step: points, rigid transform, contour re-selection, projection.
void BM_ProjectLandmarksWithContour(benchmark::State& state) {
  std::string why;
  const BasisBench* bench = Model(why);
  if (!bench) return state.SkipWithError(why.c_str());
  const PersonalizedLandmarkBasis personal(*bench->basis, bench->identity);
  const MotionVector motion = TurnedMotion(*bench);
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  LandmarkSelection selection = bench->basis->landmark_points();
  ProjectionWorkspace workspace;
  for (auto _ : state) {
    Landmarks2D landmarks = ProjectModelLandmarks(personal, motion, camera, &selection, true, &workspace);
    benchmark::DoNotOptimize(landmarks.data());
  }
  ReportRatio(state, *bench);
}
BENCHMARK(BM_ProjectLandmarksWithContour)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace gombf
