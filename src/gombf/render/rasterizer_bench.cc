// Rendering speed with the ICT model at 450×450 (the synthetic training images' size).
// The model comes from $GOMBF_MODEL or ~/.cache/gombf/ict-face-model.gfm (scripts/common.sh puts it there).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "gombf/geometry/rotation.h"
#include "gombf/model/model_file.h"
#include "gombf/render/face_renderer.h"
#include "gombf/render/overlay.h"
#include "gombf/render/scene_spec.h"

namespace gombf {
namespace {

const FaceModel* BenchModel() {
  static std::unique_ptr<FaceModel> model = []() -> std::unique_ptr<FaceModel> {
    std::filesystem::path file;
    if (const char* env = std::getenv("GOMBF_MODEL"))
      file = env;
    else if (const char* home = std::getenv("HOME"))
      file = std::filesystem::path(home) / ".cache/gombf/ict-face-model.gfm";
    if (file.empty() || !std::filesystem::exists(file)) return nullptr;
    return std::make_unique<FaceModel>(ReadFaceModel(file));
  }();
  return model.get();
}

FaceRenderRequest BenchRequest(const FaceModel& model, const PinholeCamera& camera, int frame) {
  FaceRenderRequest request;
  request.identity = Eigen::VectorXf::Zero(model.num_identities());
  request.identity[0] = 0.7f;
  request.expression = Eigen::VectorXf::Zero(model.num_expressions());
  // A few active blendshapes that change every frame, like a tracked or synthetic face.
  request.expression[model.ExpressionIndex("jawOpen")] = 0.3f + 0.2f * std::sin(0.3 * frame);
  request.expression[model.ExpressionIndex("eyeBlink_L")] = 0.5f + 0.5f * std::sin(0.2 * frame);
  request.expression[model.ExpressionIndex("mouthSmile_R")] = 0.4f;
  const EulerAngles pose{Radians(20.0 * std::sin(0.1 * frame)), Radians(5.0), 0.0};
  request.R_cam_from_model = CameraFromModelRotation(pose);
  request.translation_cm =
      TranslationForDistance(model, request.R_cam_from_model, DistanceForFaceSpan(model, camera, 0.5));
  return request;
}

// Pose (shape for α, δ; transform; normals) + rasterise + shade, per image.
void BM_RenderFace450(benchmark::State& state) {
  const FaceModel* model = BenchModel();
  if (!model) {
    state.SkipWithError("no face model: set GOMBF_MODEL or import to ~/.cache/gombf/ict-face-model.gfm");
    return;
  }
  RenderOptions options;
  options.threads = static_cast<int>(state.range(0));
  options.supersampling = static_cast<int>(state.range(1));
  FaceRenderer renderer(*model, options);
  const PinholeCamera camera = PinholeCamera::Default(450, 450);
  PhongLight light;
  light.direction_to_light = Eigen::Vector3f(0.3f, -0.4f, -1.0f).normalized();
  RenderTarget target;
  int frame = 0;
  for (auto _ : state) {
    renderer.Render(BenchRequest(*model, camera, frame++), Lighting::Phong(light), camera, target);
    benchmark::DoNotOptimize(target.color.data);
  }
  state.counters["images/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFace450)->ArgNames({"threads", "ss"})->Args({1, 2})->Args({2, 2})->Args({2, 3})->UseRealTime();

// Only the rasteriser (mesh already posed).
void BM_RasterizeFace450(benchmark::State& state) {
  const FaceModel* model = BenchModel();
  if (!model) {
    state.SkipWithError("no face model");
    return;
  }
  RenderOptions options;
  options.threads = static_cast<int>(state.range(0));
  FaceRenderer renderer(*model, options);
  Rasterizer rasterizer(options);
  const PinholeCamera camera = PinholeCamera::Default(450, 450);
  const RenderMesh mesh = renderer.Pose(BenchRequest(*model, camera, 3));
  RenderTarget target;
  for (auto _ : state) {
    rasterizer.Render(mesh, Lighting::Phong(PhongLight{}), camera, target);
    benchmark::DoNotOptimize(target.color.data);
  }
  state.counters["images/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RasterizeFace450)->ArgNames({"threads"})->Arg(1)->Arg(2)->UseRealTime();

// The per-frame overlay: decimated wireframe at 640×480.
void BM_WireframeOverlay640(benchmark::State& state) {
  const FaceModel* model = BenchModel();
  if (!model) {
    state.SkipWithError("no face model");
    return;
  }
  const FaceWireframe wireframe = FaceWireframe::Build(*model);
  FaceRenderer renderer(*model);
  const PinholeCamera camera = PinholeCamera::Default(640, 480);
  const RenderMesh mesh = renderer.Pose(BenchRequest(*model, camera, 5));
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar::all(40));
  for (auto _ : state) {
    wireframe.Draw(image, mesh.positions_in_cam, camera);
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_WireframeOverlay640)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace gombf
