#include "gombf/render/face_renderer.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

#include "gombf/geometry/rotation.h"
#include "gombf/render/overlay.h"
#include "gombf/render/scene_spec.h"
#include "model_fixture.h"

namespace gombf {
namespace {

struct Scene {
  PinholeCamera camera = PinholeCamera::Default(450, 450);
  FaceRenderRequest request;
  EulerAngles rotation;
};

Scene MakeScene(const FaceModel& model, double yaw_degrees, double pitch_degrees = 0) {
  Scene scene;
  scene.rotation = {Radians(yaw_degrees), Radians(pitch_degrees), 0.0};
  scene.request.identity = Eigen::VectorXf::Zero(model.num_identities());
  scene.request.identity[0] = 1.0f;
  scene.request.identity[2] = -0.8f;
  scene.request.expression = Eigen::VectorXf::Zero(model.num_expressions());
  scene.request.R_cam_from_model = CameraFromModelRotation(scene.rotation);
  scene.request.translation_cm =
      TranslationForDistance(model, scene.request.R_cam_from_model, DistanceForFaceSpan(model, scene.camera, 0.5));
  return scene;
}

Lighting TestLight() {
  PhongLight light;
  light.direction_to_light = Eigen::Vector3f(0.3f, -0.4f, -1.0f).normalized();
  return Lighting::Phong(light);
}

// Does triangle t use vertex v?
bool Uses(const FaceModel& model, int t, int v) {
  return t >= 0 && (model.triangles(0, t) == v || model.triangles(1, t) == v || model.triangles(2, t) == v);
}

TEST(FaceRenderer, LandmarkVerticesAreDrawnWhereTheCameraProjectsThem) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis* basis = testing::TestLandmarkBasis();
  for (double yaw : {0.0, 25.0}) {
    Scene scene = MakeScene(model, yaw);
    FaceRenderer renderer(model);
    RenderTarget target;
    renderer.Render(scene.request, TestLight(), scene.camera, target);
    LandmarkSelection selection;
    const Landmarks2D landmarks =
        ExactLandmarks(*basis, scene.request.identity.cast<double>(), scene.request.expression.cast<double>(),
                       scene.rotation, scene.request.translation_cm, scene.camera, &selection);
    int checked = 0, incident_count = 0;
    for (int i = 0; i < kNumLandmarks; ++i) {
      const int vertex = basis->vertex_ids()[selection[i]];
      const Eigen::Vector3f p = renderer.mesh().positions_in_cam.col(vertex);
      // The renderer's posed vertex and the projection layer's landmark agree to well under a pixel.
      const Eigen::Vector2d projected = scene.camera.Project(Eigen::Vector3d(p.cast<double>()));
      EXPECT_LT((projected - landmarks.col(i)).norm(), 0.02) << "landmark " << i + 1;
      // Jaw points may sit on the silhouette and inner-lip points inside the mouth's crease: check the
      // others, which are visible surface points: a pixel next to the projection shows a triangle of that
      // vertex, at that vertex's depth.
      if (i < kNumJawLandmarks || i >= 60) continue;
      if (yaw > 0 && basis->landmark_side()[i] > 0) continue;  // the far side, partly behind brow and nose
      const int x0 = static_cast<int>(std::floor(projected.x())), y0 = static_cast<int>(std::floor(projected.y()));
      bool incident = false, at_depth = false;
      for (int dy = 0; dy <= 1; ++dy)
        for (int dx = 0; dx <= 1; ++dx) {
          incident |= Uses(model, target.TriangleAt(x0 + dx, y0 + dy), vertex);
          at_depth |= std::abs(target.depth_cm.at<float>(y0 + dy, x0 + dx) - p.z()) < 0.3f;
        }
      // Eyelid-margin points touch the eyeball, which may cover them by a hair: depth decides for those.
      EXPECT_TRUE(at_depth) << "landmark " << i + 1 << " (vertex " << vertex << ") at yaw " << yaw;
      incident_count += incident;
      ++checked;
    }
    EXPECT_GE(checked, 25);
    EXPECT_GE(incident_count, checked - 6) << "yaw " << yaw;
  }
}

// Landmarks (the frontal landmark vertices, no contour re-selection) that lie more than 0.5 cm behind
// the rendered surface at their projection.
std::vector<int> HiddenLandmarks(const FaceModel& model, const RenderMesh& mesh, const RenderTarget& target,
                                 const PinholeCamera& camera) {
  std::vector<int> hidden;
  for (int i = 0; i < kNumLandmarks; ++i) {
    const Eigen::Vector3f p = mesh.positions_in_cam.col(model.landmark_vertex_ids[i]);
    const Eigen::Vector2d pixel = camera.Project(Eigen::Vector3d(p.cast<double>()));
    const int x = static_cast<int>(std::lround(pixel.x())), y = static_cast<int>(std::lround(pixel.y()));
    if (x < 0 || y < 0 || x >= camera.width || y >= camera.height) continue;
    if (p.z() > target.depth_cm.at<float>(y, x) + 0.5f) hidden.push_back(i);
  }
  return hidden;
}

TEST(FaceRenderer, ZBufferHidesTheFarSideAtLargeYaw) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const LandmarkBasis* basis = testing::TestLandmarkBasis();
  FaceRenderer renderer(model);
  RenderTarget target;
  Scene frontal = MakeScene(model, 0.0);
  renderer.Render(frontal.request, TestLight(), frontal.camera, target);
  // Frontal, only jaw points can hide (the frontal jaw vertices sit behind the cheek's silhouette in a
  // perspective view: what the contour re-selection is for).
  for (const int i : HiddenLandmarks(model, renderer.mesh(), target, frontal.camera))
    EXPECT_LT(i, kNumJawLandmarks) << "landmark " << i + 1 << " hidden in the frontal view";
  Scene turned = MakeScene(model, 60.0);
  renderer.Render(turned.request, TestLight(), turned.camera, target);
  const std::vector<int> hidden = HiddenLandmarks(model, renderer.mesh(), target, turned.camera);
  // Positive yaw turns the nose toward the image's right, the model's +x side (the subject's left) away:
  // its frontal jaw line and eye corners go behind the cheek and the nose.
  int hidden_inner = 0;
  for (const int i : hidden) {
    EXPECT_EQ(basis->landmark_side()[i], +1) << "landmark " << i + 1 << " hidden";
    hidden_inner += i >= kNumJawLandmarks;
  }
  EXPECT_GE(hidden_inner, 2);
  EXPECT_EQ(std::count(hidden.begin(), hidden.end(), kNoseTip), 0);
}

TEST(FaceRenderer, DeterministicForThreadsAndRepeats) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  Scene scene = MakeScene(model, -20.0, 10.0);
  scene.request.expression[model.ExpressionIndex("jawOpen")] = 0.6f;
  std::vector<cv::Mat> images;
  for (int threads : {1, 2, 2}) {
    RenderOptions options;
    options.threads = threads;
    FaceRenderer renderer(model, options);
    RenderTarget target;
    renderer.Render(scene.request, TestLight(), scene.camera, target);
    images.push_back(target.color.clone());
  }
  for (size_t i = 1; i < images.size(); ++i) {
    cv::Mat difference;
    cv::compare(images[i], images[0], difference, cv::CMP_NE);
    EXPECT_EQ(cv::countNonZero(difference.reshape(1)), 0) << "render " << i;
  }
}

TEST(FaceRenderer, MouthInteriorIsDrawnWhenTheJawOpens) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  Scene scene = MakeScene(model, 0.0);
  scene.request.expression[model.ExpressionIndex("jawOpen")] = 0.8f;
  FaceRenderer renderer(model);
  RenderTarget target;
  renderer.Render(scene.request, TestLight(), scene.camera, target);
  int interior_pixels = 0;
  for (int y = 0; y < target.triangle_id.rows; ++y)
    for (int x = 0; x < target.triangle_id.cols; ++x) {
      const int t = target.TriangleAt(x, y);
      if (t < 0) continue;
      const FacePartKind kind = renderer.vertex_parts()[model.triangles(0, t)];
      if (kind == FacePartKind::kTeeth || kind == FacePartKind::kMouthSocket || kind == FacePartKind::kGumsAndTongue)
        ++interior_pixels;
    }
  EXPECT_GT(interior_pixels, 300);
}

TEST(FaceWireframe, DecimatesTheFaceAreaAndDrawsQuickly) {
  GOMBF_REQUIRE_FACE_MODEL(model);
  const FaceWireframe wireframe = FaceWireframe::Build(model);
  EXPECT_GT(wireframe.vertex_ids().size(), 200u);
  EXPECT_LT(wireframe.vertex_ids().size(), 3000u);
  for (const auto& [a, b] : wireframe.edges()) ASSERT_NE(a, b);
  Scene scene = MakeScene(model, 20.0);
  scene.camera = PinholeCamera::Default(640, 480);
  FaceRenderer renderer(model);
  renderer.Pose(scene.request);
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar::all(0));
  wireframe.Draw(image, renderer.mesh().positions_in_cam, scene.camera);
  EXPECT_GT(cv::countNonZero(image.reshape(1)), 2000);
}

}  // namespace
}  // namespace gombf
