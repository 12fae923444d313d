// gombf model render: one shaded image of the face model for given coefficients, pose and light.
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/output_options.h"
#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/geometry/rotation.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "gombf/render/face_renderer.h"
#include "gombf/render/overlay.h"
#include "gombf/render/scene_spec.h"

namespace gombf::cli {
namespace {

struct RenderArgs {
  std::string model, out, identity, expression, light = "phong", translation;
  double yaw = 0, pitch = 0, roll = 0, distance = 0, focal = 0;
  int width = 640, height = 480, supersampling = 3;
  bool landmarks = false, indices = false, wireframe = false;
};

void RunRender(const RenderArgs& args) {
  CheckOutputFile(args.out, "--out", {args.model});
  const FaceModel model = ReadFaceModel(args.model);
  PinholeCamera camera = PinholeCamera::Default(args.width, args.height);
  if (args.focal > 0) camera.focal_length_px = args.focal;
  camera.Validate();
  const EulerAngles rotation{Radians(args.yaw), Radians(args.pitch), Radians(args.roll)};
  FaceRenderRequest request;
  request.identity = ParseIdentitySpec(args.identity, model);
  request.expression = ParseExpressionSpec(args.expression, model);
  request.R_cam_from_model = CameraFromModelRotation(rotation);
  GOMBF_CHECK(args.translation.empty() || args.distance == 0, "use --distance or --translation, not both");
  if (!args.translation.empty()) {
    request.translation_cm = ParseVector3(args.translation, "--translation");
  } else {
    const double distance = args.distance > 0 ? args.distance : DistanceForFaceSpan(model, camera, 0.45);
    request.translation_cm = TranslationForDistance(model, request.R_cam_from_model, distance);
  }
  GOMBF_CHECK(request.translation_cm.z() > 0, "--translation: z = {} cm puts the face behind the camera",
              request.translation_cm.z());
  RenderOptions options;
  options.supersampling = args.supersampling;
  options.background_rgb = Eigen::Vector3f::Constant(0.05f);
  FaceRenderer renderer(model, options);
  RenderTarget target;
  renderer.Render(request, ParseLightSpec(args.light), camera, target);
  cv::Mat image = target.color;
  if (args.wireframe) {
    WireframeStyle style;
    style.depth = &target;
    FaceWireframe::Build(model).Draw(image, renderer.mesh().positions_in_cam, camera, style);
  }
  if (args.landmarks) {
    const LandmarkBasis basis(model);
    const Landmarks2D landmarks =
        ExactLandmarks(basis, request.identity.cast<double>(), request.expression.cast<double>(), rotation,
                       request.translation_cm, camera);
    LandmarkStyle style;
    style.radius_px = std::max(1.5, args.width / 320.0);
    style.draw_indices = args.indices;
    DrawLandmarks(image, landmarks, style);
  }
  const std::filesystem::path out(args.out);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  std::vector<uint8_t> bytes;
  GOMBF_CHECK(cv::imencode(out.extension().string().empty() ? ".png" : out.extension().string(), image, bytes),
              "{}: cannot encode the image (use .png or .jpg)", args.out);
  WriteFileAtomically(out, bytes);
  spdlog::info("wrote {} ({}x{}, translation {:.1f},{:.1f},{:.1f} cm)", args.out, args.width, args.height,
               request.translation_cm.x(), request.translation_cm.y(), request.translation_cm.z());
}

const CommandRegistration kRegistration(30, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "model", "Face model: import, inspect, render");
  auto args = std::make_shared<RenderArgs>();
  CLI::App* render = group->add_subcommand("render", "Render the face model to a PNG (shaded, optional landmarks)");
  render->add_option("--model", args->model, "Face model (.gfm)")->required();
  render->add_option("--out", args->out, "Output image (.png or .jpg)")->required();
  render->add_option("--identity", args->identity, "Identity coefficients, e.g. \"0:1.5,3:-1\" (others 0)");
  render->add_option("--expression", args->expression, "Expression weights by name, e.g. jawOpen=0.8,eyeBlink_L=1");
  render->add_option("--yaw", args->yaw, "Yaw in degrees (+: nose toward the image's right)")
      ->check(NumberIn(-180, 180));
  render->add_option("--pitch", args->pitch, "Pitch in degrees (+: nose down)")->check(NumberIn(-180, 180));
  render->add_option("--roll", args->roll, "Roll in degrees (+: counter-clockwise in the image)")
      ->check(NumberIn(-180, 180));
  render
      ->add_option("--distance", args->distance,
                   "Distance of the face centre from the camera, cm (default: the face spans 45% of the width)")
      ->check(NumberIn(1, 100000));
  render->add_option("--translation", args->translation, "Model-origin translation x,y,z in cm (camera frame)")
      ->check(NumberListIn(-100000, 100000, false, 3, 3));
  render->add_option("--width", args->width, "Image width, px")->check(IntegerIn(16, 8192));
  render->add_option("--height", args->height, "Image height, px")->check(IntegerIn(16, 8192));
  render->add_option("--focal", args->focal, "Focal length, px (default: 1000 px at 640 px width, scaled)")
      ->check(NumberIn(1, 100000));
  render->add_option("--light", args->light, "phong | phong:X,Y,Z (direction toward the light) | sh:ENV_IMAGE | unlit");
  render->add_option("--supersampling", args->supersampling, "Anti-aliasing samples per pixel side (1-4)")
      ->check(IntegerIn(1, 4));
  render->add_flag("--landmarks", args->landmarks, "Draw the 68 landmarks (contour re-selected for the pose)");
  render->add_flag("--indices", args->indices, "With --landmarks: number the points");
  render->add_flag("--wireframe", args->wireframe, "Draw the (decimated) face wireframe, visible edges only");
  render->callback([args] { RunRender(*args); });
});

}  // namespace
}  // namespace gombf::cli
