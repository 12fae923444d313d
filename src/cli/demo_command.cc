// gombf demo: the end-to-end showcase. Each stage is one function that reads and extends a DemoContext
// and writes its outputs under --out; stages run in order and report where their outputs are.
// Stage 1 (here): the face model rendered in a few expressions and poses, plus a contact sheet.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>

#include "cli/command_registry.h"
#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/geometry/rotation.h"
#include "gombf/io/image_io.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "gombf/render/face_renderer.h"
#include "gombf/render/overlay.h"
#include "gombf/render/scene_spec.h"

namespace gombf::cli {
namespace {

struct DemoArgs {
  std::string model;
  std::string out = "out";
};

// What the stages share. Stages add their results here for the ones after them.
struct DemoContext {
  DemoArgs args;
  std::filesystem::path out_dir;  // <out>/demo
  std::optional<FaceModel> model;
  std::optional<LandmarkBasis> landmark_basis;
  std::vector<std::filesystem::path> written;  // every output, for the final summary
};

std::filesystem::path DefaultModelPath() {
  if (const char* env = std::getenv("GOMBF_MODEL")) return env;
  if (const char* home = std::getenv("HOME")) return std::filesystem::path(home) / ".cache/gombf/ict-face-model.gfm";
  return {};
}

void StageLoadModel(DemoContext& context) {
  std::filesystem::path file = context.args.model.empty() ? DefaultModelPath() : std::filesystem::path(context.args.model);
  GOMBF_CHECK(!file.empty() && std::filesystem::exists(file),
              "demo: face model '{}' not found (give --model, or import one with `gombf model import-ict`)",
              file.string());
  context.model = ReadFaceModel(file);
  context.landmark_basis.emplace(*context.model);
  spdlog::info("demo: face model {} ({} vertices, {} expressions)", file.string(), context.model->num_vertices(),
               context.model->num_expressions());
}

struct GalleryShot {
  std::string name;
  std::string expression;  // ParseExpressionSpec syntax
  double yaw_degrees = 0, pitch_degrees = 0;
};

void StageRenderGallery(DemoContext& context) {
  const FaceModel& model = *context.model;
  const std::vector<GalleryShot> shots = {
      {"neutral", "", 0, 0},
      {"jaw-open", "jawOpen=0.8", 0, 0},
      {"smile", "mouthSmile_L=0.9,mouthSmile_R=0.9,cheekSquint_L=0.4,cheekSquint_R=0.4", 0, 0},
      {"blink", "eyeBlink_L=1,eyeBlink_R=1", 0, 0},
      {"yaw-plus-30", "", 30, 0},
      {"yaw-minus-30", "", -30, 0},
      {"pitch-down-20", "", 0, 20},
      {"pitch-up-20", "", 0, -20},
      {"surprise-yaw-20", "jawOpen=0.5,browInnerUp_L=1,browInnerUp_R=1,browOuterUp_L=0.8,browOuterUp_R=0.8,eyeWide_L=0.6,eyeWide_R=0.6", 20, -5},
  };
  const PinholeCamera camera = PinholeCamera::Default(450, 450);
  RenderOptions options;
  options.supersampling = 3;
  options.background_rgb = Eigen::Vector3f::Constant(0.04f);
  FaceRenderer renderer(model, options);
  const Lighting lighting = ParseLightSpec("phong");
  const FaceWireframe wireframe = FaceWireframe::Build(model);
  std::vector<cv::Mat> sheet_images;
  std::vector<std::string> captions;
  const auto start = std::chrono::steady_clock::now();
  for (const GalleryShot& shot : shots) {
    const EulerAngles rotation{Radians(shot.yaw_degrees), Radians(shot.pitch_degrees), 0.0};
    FaceRenderRequest request;
    request.identity = Eigen::VectorXf::Zero(model.num_identities());
    request.expression = ParseExpressionSpec(shot.expression, model);
    request.R_cam_from_model = CameraFromModelRotation(rotation);
    request.translation_cm =
        TranslationForDistance(model, request.R_cam_from_model, DistanceForFaceSpan(model, camera, 0.5));
    RenderTarget target;
    renderer.Render(request, lighting, camera, target);
    const std::filesystem::path file = context.out_dir / (shot.name + ".png");
    WriteImage(file, target.color);
    context.written.push_back(file);
    // The overlay version: visible wireframe and the exact landmarks (contour re-selected).
    cv::Mat overlay = target.color.clone();
    WireframeStyle wire_style;
    wire_style.depth = &target;
    wire_style.color = cv::Scalar(220, 170, 40);
    wireframe.Draw(overlay, renderer.mesh().positions_in_cam, camera, wire_style);
    const Landmarks2D landmarks = ExactLandmarks(*context.landmark_basis, request.identity.cast<double>(),
                                                 request.expression.cast<double>(), rotation,
                                                 request.translation_cm, camera);
    DrawLandmarks(overlay, landmarks);
    const std::filesystem::path overlay_file = context.out_dir / (shot.name + "-overlay.png");
    WriteImage(overlay_file, overlay);
    context.written.push_back(overlay_file);
    sheet_images.push_back(target.color);
    captions.push_back(shot.name);
    sheet_images.push_back(overlay);
    captions.push_back(shot.name + " + landmarks");
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::filesystem::path sheet = context.out_dir / "contact-sheet.png";
  WriteImage(sheet, ContactSheet(sheet_images, captions, 6, 225, 225));
  context.written.push_back(sheet);
  spdlog::info("demo: rendered {} views (with overlays) in {:.2f} s; contact sheet {}", shots.size(), seconds,
               sheet.string());
}

using Stage = std::function<void(DemoContext&)>;

void RunDemo(const DemoArgs& args) {
  DemoContext context;
  context.args = args;
  context.out_dir = std::filesystem::path(args.out) / "demo";
  std::filesystem::create_directories(context.out_dir);
  const std::vector<std::pair<std::string, Stage>> stages = {
      {"load model", StageLoadModel},
      {"render gallery", StageRenderGallery},
  };
  for (const auto& [name, stage] : stages) {
    if (InterruptRequested()) break;
    spdlog::info("demo: stage '{}'", name);
    stage(context);
  }
  std::printf("demo outputs (%zu files) in %s:\n", context.written.size(), context.out_dir.string().c_str());
  for (const auto& file : context.written) std::printf("  %s\n", file.string().c_str());
}

const CommandRegistration kRegistration(90, [](CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* demo = app.add_subcommand("demo", "End-to-end demo: renders the face model in several expressions and poses");
  demo->add_option("--model", args->model, "Face model (.gfm); default $GOMBF_MODEL or ~/.cache/gombf/ict-face-model.gfm");
  demo->add_option("--out", args->out, "Output root; files go to OUT/demo/");
  demo->callback([args] { RunDemo(*args); });
});

}  // namespace
}  // namespace gombf::cli
